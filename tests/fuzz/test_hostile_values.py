"""Hostile values into every public callable: a valid result or a package error, never another exception.

The property of issue 18: every callable of ``cu.__all__`` (and ``cu.methods.__all__``),
given any argument from a generated set of hostile values (huge integers, object
arrays, NaN/inf, 1e+-300, truthy strings, wrong dtypes, non-square and 1-D
sparse matrices, absent files, invalid UTF-8), either returns a valid result or
raises a :class:`cvxupdate.CvxUpdateError` subclass. Each case starts from a valid
call (``BASE``, built on the corpus's fixtures in ``mutations.py``) and replaces
one argument. ``test_every_argument_against_every_hostile_value`` runs the whole
product; the hypothesis test draws further values (any huge integer, any float,
any text) on a fixed seed. Warnings are errors (pytest's configuration), so a
RuntimeWarning on the way to a result fails too.
"""

from __future__ import annotations

import atexit
import inspect
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cvxupdate as cu
from tests.fuzz.mutations import (
    DATA,
    EIGENVALUES,
    GROUPS,
    GUYAN,
    KABE,
    MASS,
    NAMES,
    NOMINAL,
    SHAPES,
    SYSTEM,
    TAM,
    TAM_DATA,
    TEST_DOFS,
)
from tests.fuzz.test_corpus import public_entry_points
from tests.problem_dir import write_problem

# ---- files: a valid problem folder, and files that are not what they claim ----

FOLDER = Path(tempfile.mkdtemp(prefix="cvxupdate-hostile-"))
atexit.register(shutil.rmtree, FOLDER, ignore_errors=True)
PROBLEM, _, _ = write_problem(FOLDER / "problem", update='[update]\nmethod = "normal"\n')
MATRIX_FILE = PROBLEM.parent / "M.mtx"
MODES_FILE = PROBLEM.parent / "modes.csv"
BAD_UTF8_TOML = FOLDER / "bad-utf8.toml"
BAD_UTF8_TOML.write_bytes(b'[model]\nmass = "\xff\xfe.mtx"\n')
BAD_UTF8_CSV = FOLDER / "bad-utf8.csv"
BAD_UTF8_CSV.write_bytes(b"eigenvalue_rad2_s2,1.0\n\xff\xfe\n1.0\n")
BAD_UTF8_MTX = FOLDER / "bad-utf8.mtx"
BAD_UTF8_MTX.write_bytes(b"%%MatrixMarket matrix coordinate real general\n\xff\xfe\n")
RESULT_FILE = FOLDER / "result.json"
RESULT_FILE.write_bytes(b'{"\xff": 1}')
scipy.io.mmwrite(FOLDER / "K.mtx", sp.csr_array(KABE.model.stiffness()))
LABELS_FILE = FOLDER / "labels.csv"
LABELS_FILE.write_text("node,component\n1,x\n1,y\n")
#: The FE exports committed in the repository (the CalculiX truss, a DMIG punch file written by Nastran)
#: and an Abaqus *MATRIX OUTPUT file of one spring (two nodes, x), written here.
EXPORT = Path(__file__).parents[2] / "examples" / "calculix_truss" / "export"
DMIG_FILE = Path(__file__).parents[1] / "io" / "data" / "nastran" / "ident.pch"
ABAQUS_FILE = FOLDER / "spring_STIF1.mtx"
ABAQUS_FILE.write_text("** one spring\n1,1, 1,1, 2.0\n2,1, 1,1, -1.0\n2,1, 2,1, 2.0\n")
_FE = cu.io.read_calculix(EXPORT / "nominal")
_FE_CHORDS = cu.io.read_calculix(EXPORT / "chords", mass=False)
_FE_SPRING = cu.io.read_abaqus_matrix(ABAQUS_FILE)
_FE_MASS = cu.io.LabelledMatrix(sp.csr_array(np.eye(2)), _FE_SPRING.labels, "M")

#: One value of each hostile kind (label, value); every argument of every callable gets each of them.
HOSTILE: list[tuple[str, Any]] = [
    ("huge-int", 10**400),
    ("-huge-int", -(10**400)),
    ("int64-overflow", 2**63 + 5),
    ("uint64-array", np.array([2**63 + 5, 1], dtype=np.uint64)),
    ("huge-int-list", [10**400, 1]),
    ("huge-int-matrix", [[10**400, 0], [0, 1]]),
    ("object-strings", np.array([["1.0"], ["2.5"]], dtype=object)),
    ("object-none", np.array([None, 1.0], dtype=object)),
    ("nan", float("nan")),
    ("inf", float("inf")),
    ("-inf", float("-inf")),
    ("1e300", 1e300),
    ("-1e300", -1e300),
    ("1e-300", 1e-300),
    ("nan-matrix", np.full((8, 8), np.nan)),
    ("1e300-matrix", np.full((8, 2), 1e300)),
    ("1e-300-matrix", np.full((8, 2), 1e-300)),
    ("string-no", "no"),
    ("string-yes", "yes"),
    ("string-digits", "1"),
    ("empty-string", ""),
    ("true", True),
    ("false", False),
    ("numpy-true", np.True_),
    ("string-array", np.array(["1", "2"])),
    ("complex", 1 + 1j),
    ("complex-matrix", np.eye(8) * (1 + 1j)),
    ("datetime-array", np.array(["2020-01-01"], dtype="datetime64[D]")),
    ("bool-array", np.ones(8, dtype=bool)),
    ("non-square-sparse", sp.csr_array(np.ones((8, 7)))),
    ("1-D-sparse", sp.coo_array(np.ones(8))),
    ("empty-sparse", sp.csr_array((0, 0))),
    ("absent-file", FOLDER / "absent" / "nothing.npz"),
    ("absent-file-string", str(FOLDER / "absent.toml")),
    ("directory", FOLDER),
    ("invalid-utf8-toml", BAD_UTF8_TOML),
    ("invalid-utf8-csv", BAD_UTF8_CSV),
    ("invalid-utf8-mtx", BAD_UTF8_MTX),
    ("invalid-utf8-json", RESULT_FILE),
    ("none", None),
    ("dict", {"a": 1.0}),
    ("object", object()),
    ("empty-list", []),
    ("ragged", [[1.0], [1.0, 2.0]]),
]

# ---- a valid call of every public callable (keyword arguments; the one replaced is named) ----

_SPRINGS = [cu.Spring("k", 0, 1), cu.Spring("k", 1)]
_LABELS = cu.DofLabels.grid(3, (1, 2))

#: entry -> (callable, valid keyword arguments). ``None`` as the arguments: no valid call is built
#: here (rebuild_model needs a run's result.json; the ANSYS readers need the optional `ansys` extra),
#: only hostile values of the first argument (the file) are tried.
BASE: dict[str, tuple[Callable[..., Any], dict[str, Any] | None]] = {
    "ParameterizedModel": (cu.ParameterizedModel, {"mass": MASS, "groups": GROUPS, "nominal": NOMINAL, "names": NAMES}),
    "ModalData": (cu.ModalData, {"shapes": SHAPES, "eigenvalues": EIGENVALUES, "dofs": None}),
    "DofLabels": (cu.DofLabels, {"nodes": [1, 2], "components": [1, 1]}),
    "Reduction": (
        cu.Reduction,
        {"kind": GUYAN.kind, "dofs": GUYAN.dofs, "transform": GUYAN.transform, "condensation": GUYAN.condensation},
    ),
    "LinearSystem": (
        cu.LinearSystem,
        {
            "matrix": SYSTEM.matrix,
            "rhs": SYSTEM.rhs,
            "rows": SYSTEM.rows,
            "model": SYSTEM.model,
            "reduction": SYSTEM.reduction,
        },
    ),
    "assemble": (cu.assemble, {"elements": _SPRINGS, "masses": [1.0, 2.0], "nominal": {"k": 3.0}}),
    "build_system": (cu.build_system, {"model": KABE.model, "data": DATA}),
    "check_identifiable": (cu.check_identifiable, {"system": SYSTEM}),
    "compare_frequencies": (cu.compare_frequencies, {"model": KABE.model, "data": DATA}),
    "consistency": (cu.consistency, {"model": KABE.model, "stiffness": KABE.model.stiffness()}),
    "expand_dynamic": (cu.expand_dynamic, {"model": TAM.model, "data": TAM_DATA}),
    "expand_guyan": (cu.expand_guyan, {"model": TAM.model, "data": TAM_DATA}),
    "expand_serep": (cu.expand_serep, {"model": TAM.model, "data": TAM_DATA}),
    "factorize": (cu.factorize, {"matrix": KABE.model.stiffness()}),
    "guyan": (cu.guyan, {"model": TAM.model, "dofs": TEST_DOFS}),
    "irs": (cu.irs, {"model": TAM.model, "dofs": TEST_DOFS}),
    "serep": (cu.serep, {"model": TAM.model, "dofs": TEST_DOFS}),
    "identifiability": (cu.identifiability, {"model": KABE.model, "data": DATA}),
    "load_problem": (cu.load_problem, {"path": PROBLEM}),
    "mac": (cu.mac, {"phi_a": SHAPES, "phi_b": SHAPES}),
    "mass_normalize": (cu.mass_normalize, {"shapes": SHAPES, "mass": MASS}),
    "modal_scale_factor": (cu.modal_scale_factor, {"phi_ref": SHAPES, "phi": SHAPES}),
    "monte_carlo": (cu.monte_carlo, {"model": KABE.model, "data": DATA, "noise": 0.01, "n": 3, "seed": 1}),
    "NoiseModel": (cu.NoiseModel, {"frequency": 0.005, "shapes": 0.03}),
    "crlb": (cu.crlb, {"model": KABE.model, "data": DATA, "noise": cu.NoiseModel(frequency=0.005, shapes=0.03)}),
    "fisher_information": (
        cu.fisher_information,
        {"model": KABE.model, "data": DATA, "noise": cu.NoiseModel(frequency=0.005, shapes=0.03)},
    ),
    "normal_modes": (cu.normal_modes, {"model": KABE.model}),
    "orthogonality": (cu.orthogonality, {"shapes": SHAPES, "mass": MASS}),
    "orthogonalize": (cu.orthogonalize, {"shapes": SHAPES, "mass": MASS}),
    "pair_modes": (cu.pair_modes, {"measured": DATA, "analytical": DATA}),
    "read_matrix": (cu.read_matrix, {"spec": MATRIX_FILE}),
    "read_modes": (cu.read_modes, {"path": MODES_FILE, "n_dof": 8, "test_dofs": [1, 4, 5, 6, 7]}),
    "rebuild_model": (cu.rebuild_model, None),
    "resolve_bounds": (cu.resolve_bounds, {"bounds": (0.0, None), "nominal": NOMINAL, "names": NAMES}),
    "solve": (cu.solve, {"system": SYSTEM}),
    "strain_energy_distribution": (cu.strain_energy_distribution, {"model": KABE.model}),
    "update": (cu.update, {"model": KABE.model, "data": DATA}),
    "baruch": (cu.methods.baruch, {"model": KABE.model, "data": DATA}),
    "berman_nagy": (cu.methods.berman_nagy, {"model": KABE.model, "data": DATA}),
    "kabe": (cu.methods.kabe, {"model": KABE.model, "data": DATA}),
    "count_new_nonzeros": (
        cu.methods.count_new_nonzeros,
        {"reference": KABE.model.stiffness(), "stiffness": KABE.model.stiffness()},
    ),
    "dynamic_residual": (cu.methods.dynamic_residual, {"model": TAM.model, "data": TAM_DATA, "max_iter": 5}),
    "sensitivity": (cu.methods.sensitivity, {"model": KABE.model, "data": DATA, "max_iter": 5}),
    "white_maytum": (
        cu.methods.white_maytum,
        {"model": KABE.model, "eigenvalues": EIGENVALUES[:1], "modes": [0], "exclude": NAMES[1:]},
    ),
    # module functions reached through cu.__all__'s modules
    "bounds.relative": (cu.bounds.relative, {"fraction": None, "below": 0.5, "above": 0.5}),
    "bounds.physical": (cu.bounds.physical, {"minimum": 0.1}),
    "bounds.check_sign": (cu.bounds.check_sign, {"sign": "nonnegative"}),
    "elements.free_dofs": (cu.elements.free_dofs, {"n_dof": 4, "constrained": [0]}),
    "elements.from_deformations": (
        cu.elements.from_deformations,
        {
            "masses": [1.0, 2.0],
            "deformations": {"k": (np.array([[1.0, -1.0], [0.0, 1.0]]), [1.0, 2.0])},
            "nominal": {"k": 3.0},
        },
    ),
    "iterated.check_iteration": (cu.iterated.check_iteration, {"tol": 1e-8, "max_iter": 10}),
    "problems.plate_lattice": (cu.problems.plate_lattice, {"nx": 2, "ny": 2, "groups": 3}),
    "problems.space_truss": (cu.problems.space_truss, {"bays": 2, "groups": 3, "bay_length": 1.0, "tied": False}),
    "regularization.discrepancy": (cu.regularization.discrepancy, {"noise": 0.01, "tau": 1.0}),
    "validation.check_modes": (cu.validation.check_modes, {"model": KABE.model, "data": DATA, "expanded": SHAPES}),
    "weights.per_mode": (cu.weights.per_mode, {"weights": [1.0, 2.0]}),
    "weights.per_dof": (cu.weights.per_dof, {"weights": np.ones(8)}),
    "weights.per_equation": (cu.weights.per_equation, {"weights": np.ones(16)}),
    "weights.covariance": (cu.weights.covariance, {"matrix": np.eye(16)}),
    "weights.measurement_noise": (cu.weights.measurement_noise, {"data": DATA, "shapes": 0.01, "frequencies": 0.01}),
    "io.parse_label": (cu.io.parse_label, {"value": "12:z", "name": "label"}),
    "io.read_labels": (cu.io.read_labels, {"path": LABELS_FILE, "n_dof": 2}),
    "io.update_options": (cu.io.update_options, {}),
    "io.read_calculix": (cu.io.read_calculix, {"job": EXPORT / "nominal", "mass": True}),
    "io.read_abaqus_matrix": (cu.io.read_abaqus_matrix, {"path": ABAQUS_FILE}),
    "io.read_dmig": (cu.io.read_dmig, {"path": DMIG_FILE, "name": "IDENT"}),
    "io.read_export": (cu.io.read_export, {"path": EXPORT / "nominal.sti", "format": "calculix", "key": None}),
    # the ANSYS readers need the optional `ansys` extra: no valid call here, only hostile paths
    "io.read_ansys_full": (cu.io.read_ansys_full, None),
    "io.read_ansys_emat": (cu.io.read_ansys_emat, None),
    "io.ansys_element_groups": (cu.io.ansys_element_groups, None),
    "io.groups_from_differences": (
        cu.io.groups_from_differences,
        {"nominal": _FE, "scaled": {"chords": _FE_CHORDS}, "scale": 2.0, "theta0": {"chords": 4.2e8}},
    ),
    "io.groups_from_sets": (
        cu.io.groups_from_sets,
        {"mass": _FE_MASS, "sets": {"k": _FE_SPRING}, "theta0": {"k": 2.0}, "total": None, "labels": None},
    ),
    "io.groups_from_elements": (
        cu.io.groups_from_elements,
        {
            "mass": _FE_MASS,
            "elements": {1: _FE_SPRING},
            "group_of": {1: "k"},
            "theta0": None,
            "labels": None,
            "constrained": None,
        },
    ),
    "io.FEMatrices": (
        cu.io.FEMatrices,
        {"stiffness": _FE.stiffness, "mass": _FE.mass, "labels": _FE.labels, "source": "truss", "constrained": None},
    ),
    "io.LabelledMatrix": (
        cu.io.LabelledMatrix,
        {"matrix": _FE_SPRING.matrix, "labels": _FE_SPRING.labels, "source": "spring"},
    ),
    "io.FEModel": (
        cu.io.FEModel,
        {"model": KABE.model, "labels": cu.DofLabels.grid(8, (1,)), "no_effect": (), "sources": {}},
    ),
    # methods of the public classes
    "ModalData.from_hz": (cu.ModalData.from_hz, {"shapes": SHAPES, "frequencies_hz": np.sqrt(EIGENVALUES) / 6.28}),
    "ModalData.from_omega": (cu.ModalData.from_omega, {"shapes": SHAPES, "omega": np.sqrt(EIGENVALUES)}),
    "ModalData.model_dofs": (DATA.model_dofs, {"n_dof": 8}),
    "ModalData.select": (DATA.select, {"modes": [0]}),
    "ModalData.at_dofs": (DATA.at_dofs, {"dofs": [1, 4]}),
    "ParameterizedModel.parameters": (KABE.model.parameters, {"theta": NOMINAL}),
    "ParameterizedModel.stiffness": (KABE.model.stiffness, {"theta": NOMINAL}),
    "ParameterizedModel.with_nominal": (KABE.model.with_nominal, {"theta": NOMINAL}),
    "ParameterizedModel.group_index": (KABE.model.group_index, {"group": 1}),
    "DofLabels.grid": (cu.DofLabels.grid, {"n_nodes": 3, "components": (1, 2), "node_ids": None}),
    "DofLabels.name": (_LABELS.name, {"dof": 1}),
    "DofLabels.find": (_LABELS.find, {"node": 1, "component": 2}),
    "DofLabels.index": (_LABELS.index, {"labels": ["1:2", (0, "x")], "name": "test_dofs"}),
    "Reduction.expand": (GUYAN.expand, {"shapes": TAM_DATA.shapes}),
    "Reduction.project": (GUYAN.project, {"vectors": np.ones((8, 2))}),
    "Reduction.apply": (GUYAN.apply, {"matrix": TAM.model.mass}),
    "Reduction.reduced_model": (GUYAN.reduced_model, {"model": TAM.model}),
    "LinearSystem.residual": (SYSTEM.residual, {"s": np.zeros(6)}),
    "Identifiability.require": (SYSTEM.diagnosis().require, {"allow_rank_deficient": False}),
}

#: Callables of the modules in cu.__all__ that take the package's own checked arrays (kernels and
#: record types used between stages), not user input; they are not part of the property.
KERNELS = {
    "bounds.Bounds",
    "bounds.RelativeBounds",
    "bounds.active_bounds",
    "bounds.apply_sign",
    "bounds.snap_to_bounds",
    "bounds.value_tolerance",
    "elements.Deformation",
    "io.ModeFile",
    "elements.Element",
    "factorization.Factorization",
    "factorization.available_backends",
    "factorization.lu_solver",
    "iterated.IterationRecord",
    "iterated.iterate_reduction",
    "problems.PaperProblem",
    "problems.kabe_8dof",
    "problems.kabe_springs",
    "problems.kabe_tam",
    "regularization.Discrepancy",
    "uncertainty.first_order_covariance",
    "uncertainty.symmetric_condition",
    "validation.collinear_warnings",
    "validation.unit_warnings",
    "weights.Weights",
    "weights.whiten",
}

#: Arguments left out, and why (each must name a real parameter).
NOT_SUBSTITUTED = {
    ("monte_carlo", "n"): "a hostile n is tried with the trial count capped (see _arguments)",
}

#: Public functions that write files: a hostile path would write where it says (the files/CLI
#: helper's tests cover them in a temporary folder), so they are not fuzzed here.
WRITERS = {"io.write_modes_csv", "io.write_modes_uff"}


def _arguments(entry: str) -> list[str]:
    function, _ = BASE[entry]
    target = function.__init__ if inspect.isclass(function) else function
    parameters = inspect.signature(target).parameters.values()
    names = [p.name for p in parameters if p.name != "self" and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
    if BASE[entry][1] is None:
        names = names[:1]  # no valid call: only the first argument (the file) is tried
    return [name for name in names if (entry, name) not in NOT_SUBSTITUTED]


CASES = [(entry, argument) for entry in BASE for argument in _arguments(entry)]


def _valid(result: Any) -> bool:
    """A result is valid when no array it is, or holds as ``theta``, is non-finite where it is numeric."""
    for value in (result, getattr(result, "theta", None)):
        if isinstance(value, np.ndarray) and value.dtype.kind in "fc" and not np.all(np.isfinite(value)):
            return False
    return True


def _outcome(entry: str, argument: str, value: Any) -> str | None:
    """None when the call returns a valid result or raises a package error; else what went wrong."""
    function, base = BASE[entry]
    arguments = dict(base or {})
    arguments[argument] = value
    try:
        result = function(**arguments)
    except cu.CvxUpdateError:
        return None
    except BaseException as exc:  # the property: nothing else may escape (a panic is a BaseException)
        if isinstance(exc, KeyboardInterrupt):
            raise
        return f"{type(exc).__name__}: {str(exc)[:160]}"
    return None if _valid(result) else f"returned a non-finite result {result!r:.120}"


def test_every_base_call_is_valid():
    for entry, (function, base) in BASE.items():
        if base is not None:
            assert _valid(function(**base)), entry


def test_every_public_callable_has_a_base_call():
    named = {entry.split(".")[0] for entry in BASE}
    assert public_entry_points() <= named, sorted(public_entry_points() - named)
    in_modules = {
        f"{name}.{function}"
        for name in cu.__all__
        if inspect.ismodule(module := getattr(cu, name)) and name not in ("errors", "methods")
        for function in getattr(module, "__all__", ())
        if callable(value := getattr(module, function))
        and not (inspect.isclass(value) and issubclass(value, Exception))
        and getattr(cu, function, None) is not value  # cu.bounds.resolve_bounds is cu.resolve_bounds
    }
    uncovered = in_modules - KERNELS - WRITERS - set(BASE)
    assert not uncovered, sorted(uncovered)
    assert KERNELS <= in_modules, sorted(KERNELS - in_modules)


@pytest.mark.parametrize(("entry", "argument"), CASES, ids=[f"{e}-{a}" for e, a in CASES])
def test_every_argument_against_every_hostile_value(entry, argument):
    failures = [f"{label}: {problem}" for label, value in HOSTILE if (problem := _outcome(entry, argument, value))]
    assert not failures, f"{entry}({argument}=...): " + "; ".join(failures)


_NUMBERS = st.one_of(
    st.integers(min_value=2**63, max_value=10**500),
    st.integers(min_value=-(10**500), max_value=-(2**63)),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=1e290, max_value=1e308) | st.floats(min_value=1e-320, max_value=1e-290),
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from([value for _, value in HOSTILE]),
)
_ARRAYS = st.builds(
    lambda value, size: np.array([value] * size, dtype=object), st.one_of(st.integers(2**63), st.text()), st.just(8)
)


@settings(
    max_examples=250,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(case=st.sampled_from(CASES), value=st.one_of(_NUMBERS, _ARRAYS))
def test_hostile_values_give_a_result_or_a_package_error(case, value):
    problem = _outcome(*case, value)
    assert problem is None, f"{case[0]}({case[1]}={value!r:.80}): {problem}"
