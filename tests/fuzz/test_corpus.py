"""A generated corpus of malformed inputs to every public entry point.

Each case replaces one argument of a valid call by something malformed: NaN or
inf at a (seeded) random position, complex, boolean or string values, ragged
nesting, a wrong number of dimensions or a wrong shape, a wrong type, and the
same for every scipy.sparse format. Every case must raise one of the package's
errors (a :class:`cvxupdate.CvxUpdateError`) whose message names the argument:
never a bare numpy/scipy/cvxpy exception, never a RuntimeWarning (pytest turns
warnings into errors), never a silent result.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.elements import Bar, Spring, assemble, free_dofs

RNG_SEED = 20261214
SPARSE_FORMATS = ("csr", "csc", "coo", "lil", "dok", "bsr", "dia")


class Case(NamedTuple):
    entry: str
    argument: str
    label: str
    call: Callable[[], Any]
    names: str  # a word the message must contain (usually the argument's name); "a|b": one of them


# ---- a valid baseline: the paper's Problem 1 (all DOFs) and Problem 2 (Guyan, 5 test DOFs) ----

KABE = cu.problems.kabe_8dof()
TAM = cu.problems.kabe_tam()
MASS = KABE.model.mass.toarray()
GROUPS = [g.toarray() for g in KABE.model.groups]
NOMINAL = np.array(KABE.model.nominal)
NAMES = list(KABE.model.names)
DATA = KABE.exact_modes(2)
SHAPES = np.array(DATA.shapes)
EIGENVALUES = np.array(DATA.eigenvalues)
TAM_DATA = TAM.exact_modes(3)
TEST_DOFS = np.array(TAM.test_dofs)
SYSTEM = cu.build_system(KABE.model, DATA)
GUYAN = cu.guyan(TAM.model, TEST_DOFS)


def _nan_like(value: np.ndarray, fill: float, rng: np.random.Generator) -> np.ndarray:
    bad = np.array(value, dtype=np.float64)
    bad[tuple(rng.integers(0, n) for n in bad.shape)] = fill
    return bad


def array_mutations(value: np.ndarray, rng: np.random.Generator, *, shape: bool = True) -> Iterator[tuple[str, Any]]:
    """Malformed versions of a valid array argument; each one invalid whatever the context."""
    value = np.asarray(value, dtype=np.float64)
    yield "nan", _nan_like(value, np.nan, rng)
    yield "inf", _nan_like(value, np.inf, rng)
    yield "-inf", _nan_like(value, -np.inf, rng)
    complex_value = value.astype(np.complex128)
    complex_value.flat[int(rng.integers(0, value.size))] += 1j
    yield "complex", complex_value
    yield "complex-list", complex_value.tolist()
    yield "bool", value != 0
    yield "number-strings", value.astype(str)
    yield "string", "abc"
    yield "object", object()
    yield "dict", {"a": 1.0}
    yield "ragged", [[1.0], [1.0, 2.0]]
    yield "object-with-none", np.array([*value.ravel()[:-1].tolist(), None], dtype=object)
    yield "4-D", value.reshape((1, 1, *value.shape, 1))[..., None]
    if shape:
        yield "empty", np.empty((0,) * value.ndim)
        yield "one-short", value[tuple(slice(0, n - 1) for n in value.shape)]
        yield "one-long", np.pad(value, [(0, 1)] * value.ndim, constant_values=1.0)


def matrix_mutations(value: np.ndarray, rng: np.random.Generator) -> Iterator[tuple[str, Any]]:
    """Malformed square symmetric matrices: dense and in every sparse format."""
    yield from array_mutations(value, rng)
    yield "scalar", 1.0
    yield "vector", np.diag(value)
    yield "non-square", value[:, :-1]
    asymmetric = np.array(value)
    i, j = 0, value.shape[0] - 1
    asymmetric[i, j] += 1.0 + abs(value).max()
    yield "non-symmetric", asymmetric
    for fmt in SPARSE_FORMATS:
        yield f"{fmt}-nan", sp.csr_array(_nan_like(value + np.eye(value.shape[0]), np.nan, rng)).asformat(fmt)
        yield f"{fmt}-inf", sp.csr_array(_nan_like(value + np.eye(value.shape[0]), np.inf, rng)).asformat(fmt)
        yield f"{fmt}-complex", sp.csr_array(value * (1.0 + 1.0j)).asformat(fmt)
        yield f"{fmt}-non-square", sp.csr_array(value[:, :-1]).asformat(fmt)
        yield f"{fmt}-one-short", sp.csr_array(value[:-1, :-1]).asformat(fmt)
        yield f"{fmt}-non-symmetric", sp.csr_array(asymmetric).asformat(fmt)
        yield f"{fmt}-bool", sp.csr_array(value != 0).asformat(fmt)


def index_mutations(value: np.ndarray, upper: int) -> Iterator[tuple[str, Any]]:
    """Malformed 0-based index vectors below ``upper``."""
    value = np.asarray(value)
    yield "negative", np.r_[value[:-1], -1]
    yield "out-of-range", np.r_[value[:-1], upper]
    yield "far-out-of-range", np.r_[value[:-1], 1e300]
    yield "repeated", np.r_[value[:-1], value[0]]
    yield "fraction", np.r_[value[:-1], 0.5]
    yield "nan", np.r_[value[:-1].astype(float), np.nan]
    yield "inf", np.r_[value[:-1].astype(float), np.inf]
    yield "bool", np.ones(value.size, dtype=bool)
    yield "strings", value.astype(str)
    yield "complex", value + 0j
    yield "2-D", value[:, None]
    yield "ragged", [[0], [1, 2]]
    yield "object", object()
    yield "string", "abc"


TYPE_MUTATIONS = (("none", None), ("string", "abc"), ("object", object()), ("number", 3.0), ("array", np.eye(2)))


class _Custom:
    """An element following the Element protocol whose deformation() returns ``answer``."""

    group, scale = "k1", 1.0

    def __init__(self, answer: Any) -> None:
        self.answer = answer

    def deformation(self, points, n_dof, label):
        return self.answer


def _model(**changes: Any) -> cu.ParameterizedModel:
    arguments = {"mass": MASS, "groups": GROUPS, "nominal": NOMINAL, "fixed": None, "names": NAMES, **changes}
    return cu.ParameterizedModel(**arguments)


def _modal(**changes: Any) -> cu.ModalData:
    return cu.ModalData(**{"shapes": SHAPES, "eigenvalues": EIGENVALUES, "dofs": None, **changes})


def corpus() -> list[Case]:
    rng = np.random.default_rng(RNG_SEED)
    cases: list[Case] = []

    def add(entry: str, argument: str, mutations, call: Callable[[Any], Any], names: str | None = None) -> None:
        for label, value in mutations:
            cases.append(
                Case(entry, argument, label, lambda value=value: call(value), argument if names is None else names)
            )

    # ParameterizedModel and its methods
    add("ParameterizedModel", "mass", matrix_mutations(MASS, rng), lambda v: _model(mass=v))
    add(
        "ParameterizedModel",
        "groups",
        matrix_mutations(GROUPS[2], rng),
        lambda v: _model(groups=[*GROUPS[:2], v, *GROUPS[3:]]),
    )
    add("ParameterizedModel", "groups", TYPE_MUTATIONS[:-1], lambda v: _model(groups=v))
    add(
        "ParameterizedModel",
        "groups",
        [("empty", []), ("all-zero", [np.zeros((8, 8))] * 6)],
        lambda v: _model(groups=v),
    )
    add("ParameterizedModel", "nominal", array_mutations(NOMINAL, rng), lambda v: _model(nominal=v))
    add("ParameterizedModel", "fixed", matrix_mutations(GROUPS[0], rng), lambda v: _model(fixed=v))
    add(
        "ParameterizedModel",
        "names",
        [
            ("string", "k1"),
            ("short", NAMES[:-1]),
            ("repeated", ["k"] * 6),
            ("numbers", list(range(6))),
            ("empty", [""] * 6),
            ("object", object()),
        ],
        lambda v: _model(names=v),
    )
    not_psd = np.array(MASS)
    not_psd[0, 1] = not_psd[1, 0] = 1.0
    add(
        "ParameterizedModel",
        "mass",
        [("negative", -MASS), ("zero", 0 * MASS), ("not-psd", not_psd)],
        lambda v: _model(mass=v),
    )
    add("ParameterizedModel.stiffness", "theta", array_mutations(NOMINAL, rng), KABE.model.stiffness)
    add("ParameterizedModel.stiffness", "theta", [("overflow", np.full(6, 1.7e308))], KABE.model.stiffness, "overflow")
    add("ParameterizedModel.with_nominal", "theta", array_mutations(NOMINAL, rng), KABE.model.with_nominal)
    add(
        "ParameterizedModel.group_index",
        "group",
        [("unknown", "k9"), ("float", 1.0), ("bool", True), ("range", 6), ("none", None)],
        KABE.model.group_index,
    )

    # assemble, elements, free_dofs
    springs = cu.problems.kabe_springs()
    nominal_map = dict(zip(NAMES, NOMINAL, strict=True))
    add(
        "assemble", "masses", array_mutations(np.ones(8), rng, shape=False), lambda v: assemble(springs, v, nominal_map)
    )
    add("assemble", "masses", [("short", np.ones(3))], lambda v: assemble(springs, v, nominal_map), "DOF")
    add(
        "assemble",
        "nominal",
        [
            ("list", NOMINAL),
            ("none", None),
            ("nan", {**nominal_map, "k3": np.nan}),
            ("string", {**nominal_map, "k3": "x"}),
            ("missing", dict(list(nominal_map.items())[:-1])),
        ],
        lambda v: assemble(springs, np.ones(8), v),
        "nominal",
    )
    add(
        "assemble",
        "elements",
        [("none", None), ("number", 3.0), ("objects", [object()]), ("strings", ["spring"])],
        lambda v: assemble(v, np.ones(8), nominal_map),
        "element",
    )
    add(
        "assemble",
        "Spring",
        [
            ("dof-out-of-range", Spring("k1", 8)),
            ("dof-negative", Spring("k1", -1)),
            ("dof-fraction", Spring("k1", 0.5)),
            ("dof-string", Spring("k1", "0")),
            ("self-loop", Spring("k1", 2, 2)),
            ("scale-nan", Spring("k1", 0, scale=np.nan)),
            ("scale-string", Spring("k1", 0, scale="x")),
            ("group-unknown", Spring("k9", 0)),
            ("group-list", Spring(["k1"], 0)),
        ],
        lambda v: assemble([*springs, v], np.ones(8), nominal_map),
        "element",
    )
    add(
        "assemble",
        "Element.deformation",
        [
            ("not-a-triple", None),
            ("dofs-out-of-range", ([0, 8], [[1.0, -1.0]], [1.0])),
            ("B-wrong-width", ([0, 1], [[1.0, -1.0, 0.0]], [1.0])),
            ("B-nan", ([0, 1], [[1.0, np.nan]], [1.0])),
            ("k-wrong-length", ([0, 1], [[1.0, -1.0]], [1.0, 2.0])),
            ("k-complex", ([0, 1], [[1.0, -1.0]], [1.0j])),
        ],
        lambda v: assemble([*springs, _Custom(v)], np.ones(8), nominal_map),
        "element",
    )
    add(
        "assemble",
        "Bar",
        [("no-coordinates", Bar("k1", 0, 1)), ("zero-length", Bar("k1", 0, 2)), ("node-out-of-range", Bar("k1", 0, 9))],
        lambda v: assemble(
            [v], np.ones(4), {"k1": 1.0}, coordinates=None if v.b == 1 else [[0.0], [1.0], [0.0], [2.0]]
        ),
        "element",
    )
    add(
        "assemble",
        "coordinates",
        array_mutations(np.array([[0.0], [1.0], [2.0], [3.0]]), rng, shape=False),
        lambda v: assemble([Bar("k1", 0, 1)], np.ones(4), {"k1": 1.0}, coordinates=v),
    )
    add(
        "assemble",
        "coordinates",
        [("wrong-count", [[0.0], [1.0]])],
        lambda v: assemble([Bar("k1", 0, 1)], np.ones(4), {"k1": 1.0}, coordinates=v),
        "DOF",
    )
    add(
        "assemble",
        "constrained",
        [m for m in index_mutations(np.array([0, 1]), 8) if m[0] != "repeated"],
        lambda v: assemble(springs, np.ones(8), nominal_map, constrained=v),
    )
    add(
        "free_dofs",
        "constrained",
        [m for m in index_mutations(np.array([0, 1]), 8) if m[0] != "repeated"] + [("number", 3.0)],
        lambda v: free_dofs(8, v),
    )

    # ModalData, its constructors and methods
    add("ModalData", "shapes", array_mutations(SHAPES, rng, shape=False), lambda v: _modal(shapes=v))
    add(
        "ModalData",
        "shapes",
        [("zero-mode", np.c_[SHAPES[:, :1], np.zeros(8)]), ("empty", np.empty((8, 0)))],
        lambda v: _modal(shapes=v),
    )
    add("ModalData", "eigenvalues", array_mutations(EIGENVALUES, rng), lambda v: _modal(eigenvalues=v))
    add(
        "ModalData",
        "eigenvalues",
        [("zero", [0.0, EIGENVALUES[1]]), ("negative", -EIGENVALUES)],
        lambda v: _modal(eigenvalues=v),
    )
    ok_for_data = {"out-of-range"}  # ModalData alone does not know the model's size
    dof_cases = [m for m in index_mutations(np.arange(8), 8) if m[0] not in ok_for_data]
    add("ModalData", "dofs", dof_cases, lambda v: _modal(dofs=v))
    add("ModalData", "dofs", [("one-short", np.arange(7))], lambda v: _modal(dofs=v))
    add(
        "ModalData.from_hz",
        "frequencies_hz",
        array_mutations(np.sqrt(EIGENVALUES) / 6.28, rng, shape=False),
        lambda v: cu.ModalData.from_hz(SHAPES, v),
    )
    add(
        "ModalData.from_hz",
        "frequencies_hz",
        [("negative", [-1.0, 2.0]), ("overflow", [1e300, 2.0])],
        lambda v: cu.ModalData.from_hz(SHAPES, v),
    )
    for name, build in (("from_hz", cu.ModalData.from_hz), ("from_omega", cu.ModalData.from_omega)):
        add(
            f"ModalData.{name}",
            "length",
            [("one-short", [1.0]), ("one-long", [1.0, 2.0, 3.0])],
            lambda v, build=build: build(SHAPES, v),
            "entries",
        )
    add(
        "ModalData.from_omega",
        "omega",
        array_mutations(np.sqrt(EIGENVALUES), rng, shape=False),
        lambda v: cu.ModalData.from_omega(SHAPES, v),
    )
    add(
        "ModalData.from_omega",
        "omega",
        [("zero", [0.0, 2.0]), ("overflow", [1e200, 2.0])],
        lambda v: cu.ModalData.from_omega(SHAPES, v),
    )
    add("ModalData.select", "modes", [*index_mutations(np.array([0, 1]), 2), ("empty", [])], DATA.select)
    add("ModalData.at_dofs", "dofs", index_mutations(np.array([1, 4, 5]), 8), DATA.at_dofs)
    add(
        "ModalData.model_dofs",
        "n_dof",
        [("string", "8"), ("array", np.arange(8)), ("float", 8.5), ("bool", True)],
        DATA.model_dofs,
        "n_dof",
    )
    add("ModalData.model_dofs", "n_dof", [("fewer", 7), ("more", 9)], DATA.model_dofs, "DOFs")
    add(
        "ModalData.model_dofs",
        "n_dof",
        [("out-of-range", 4)],
        cu.ModalData(SHAPES[:5], EIGENVALUES, dofs=[0, 1, 2, 3, 6]).model_dofs,
        "dofs",
    )

    # normal_modes
    add("normal_modes", "model", TYPE_MUTATIONS, cu.normal_modes)
    add("normal_modes", "theta", array_mutations(NOMINAL, rng), lambda v: cu.normal_modes(KABE.model, v))
    add(
        "normal_modes",
        "n_modes",
        [("zero", 0), ("too-many", 9), ("fraction", 2.5), ("string", "2"), ("bool", True), ("negative", -1)],
        lambda v: cu.normal_modes(KABE.model, n_modes=v),
    )
    massless = cu.ParameterizedModel(np.diag([1.0, 0.0]), [np.eye(2)], [1.0])
    free_free = cu.ParameterizedModel(np.eye(2), [np.array([[1.0, -1.0], [-1.0, 1.0]])], [1.0])
    add("normal_modes", "model", [("massless", massless)], cu.normal_modes, "mass")
    large = cu.ParameterizedModel(sp.eye_array(2001).tocsr(), [sp.eye_array(2001).tocsr()], [1.0])
    add(
        "normal_modes",
        "n_modes",
        [("all-of-a-large-model", None), ("n", 2001)],
        lambda v: cu.normal_modes(large, n_modes=v),
    )
    add("normal_modes", "model", [("free-free", free_free)], cu.normal_modes, "rigid-body")

    # reductions
    add("guyan", "model", TYPE_MUTATIONS, lambda v: cu.guyan(v, TEST_DOFS))
    add("guyan", "dofs", [*index_mutations(TEST_DOFS, 8), ("empty", [])], lambda v: cu.guyan(TAM.model, v))
    add(
        "guyan", "theta", array_mutations(np.array(TAM.model.nominal), rng), lambda v: cu.guyan(TAM.model, TEST_DOFS, v)
    )
    add(
        "Reduction",
        "kind",
        [("none", None), ("number", 1), ("empty", "")],
        lambda v: cu.Reduction(v, [0, 1], np.eye(8)[:, :2]),
    )
    add(
        "Reduction",
        "dofs",
        [m for m in index_mutations(np.array([0, 1]), 8) if m[0] != "out-of-range"],
        lambda v: cu.Reduction("custom", v, np.eye(8)[:, :2]),
    )
    add("Reduction", "transform", array_mutations(np.eye(8)[:, :2], rng), lambda v: cu.Reduction("custom", [0, 1], v))
    add("Reduction.expand", "shapes", array_mutations(TAM_DATA.shapes, rng), GUYAN.expand)
    add("Reduction.project", "vectors", array_mutations(np.ones((8, 2)), rng), GUYAN.project)
    add("Reduction.apply", "matrix", matrix_mutations(MASS, rng), GUYAN.apply)
    add(
        "Reduction.reduced_model",
        "model",
        [*TYPE_MUTATIONS, ("other-size", cu.ParameterizedModel(np.eye(2), [np.eye(2)], [1.0]))],
        GUYAN.reduced_model,
        "model",
    )

    # the stacked system
    add("build_system", "model", TYPE_MUTATIONS, lambda v: cu.build_system(v, DATA))
    add(
        "build_system",
        "data",
        [
            *TYPE_MUTATIONS,
            ("system", SYSTEM),
            ("rows", cu.ModalData(SHAPES[:7], EIGENVALUES)),
            ("dofs-out-of-range", cu.ModalData(SHAPES[:2], EIGENVALUES, dofs=[0, 8])),
        ],
        lambda v: cu.build_system(KABE.model, v),
        "data|shapes|dofs",
    )
    add(
        "build_system",
        "reduction",
        [
            ("unknown", "gyuan"),
            ("number", 3),
            ("none", None),
            ("wrong-return", lambda model, dofs: None),
            ("other-dofs", cu.guyan(TAM.model, [1, 4, 5])),
        ],
        lambda v: cu.build_system(TAM.model, TAM_DATA, v),
        "reduction",
    )
    add(
        "build_system",
        "check",
        [("string", "no"), ("none", None), ("number", 1)],
        lambda v: cu.build_system(KABE.model, DATA, check=v),
    )
    fields = {"matrix": SYSTEM.matrix, "rhs": SYSTEM.rhs, "rows": SYSTEM.rows}
    for field, value in fields.items():
        add(
            "LinearSystem",
            field,
            array_mutations(value, rng),
            lambda v, field=field: cu.LinearSystem(
                **{**fields, field: v, "model": SYSTEM.model, "reduction": SYSTEM.reduction}
            ),
            "LinearSystem",
        )
    add(
        "LinearSystem",
        "model",
        TYPE_MUTATIONS,
        lambda v: cu.LinearSystem(**fields, model=v, reduction=SYSTEM.reduction),
        "model",
    )
    add(
        "LinearSystem",
        "reduction",
        [*TYPE_MUTATIONS, ("other", GUYAN)],
        lambda v: cu.LinearSystem(**fields, model=SYSTEM.model, reduction=v),
        "reduction",
    )
    add("LinearSystem.residual", "s", array_mutations(np.zeros(6), rng), SYSTEM.residual)
    add("check_identifiable", "system", TYPE_MUTATIONS, cu.check_identifiable)

    # solve, update, bounds
    add("solve", "system", TYPE_MUTATIONS, cu.solve)
    add(
        "solve",
        "method",
        [("unknown", "qr"), ("none", None), ("number", 1), ("array", np.array(["normal"]))],
        lambda v: cu.solve(SYSTEM, v),
    )
    add(
        "solve",
        "solver_options",
        [
            ("list", [1]),
            ("string", "x"),
            ("unknown-key", {"foo": 1}),
            ("bad-type", {"tol_gap_abs": "x"}),
            ("unknown-solver", {"solver": "NOPE"}),
        ],
        lambda v: cu.solve(SYSTEM, "cvxpy", solver_options=v),
        "solver_options|solver",
    )
    add(
        "solve",
        "solver_options",
        [("with-normal", {"tol_gap_abs": 1e-9})],
        lambda v: cu.solve(SYSTEM, "normal", solver_options=v),
    )
    add("update", "model", TYPE_MUTATIONS, lambda v: cu.update(v, DATA))
    add("update", "data", TYPE_MUTATIONS, lambda v: cu.update(KABE.model, v))
    twice = np.column_stack([SHAPES, -2.0 * SHAPES[:, 0]])
    add(
        "update",
        "data",
        [("same-mode-twice", cu.ModalData(twice, [*EIGENVALUES, EIGENVALUES[0]]))],
        lambda v: cu.update(KABE.model, v),
        "collinear",
    )
    add("update", "method", [("unknown", "qr"), ("none", None)], lambda v: cu.update(KABE.model, DATA, method=v))
    add(
        "update",
        "reduction",
        [("unknown", "gyuan"), ("number", 3)],
        lambda v: cu.update(TAM.model, TAM_DATA, reduction=v),
    )
    bound_cases = [
        ("scalar", 5.0),
        ("triple", (0.0, 1.0, 2.0)),
        ("string", "positive"),
        ("inverted", (2000.0, 1000.0)),
        ("lower-inf", (np.inf, None)),
        ("upper-minus-inf", (None, -np.inf)),
        ("too-large", (-1e308, 1e308)),
    ]
    for side in (0, 1):
        for label, value in array_mutations(NOMINAL, rng):
            pair = [None, None]
            pair[side] = value
            free_side = (side, label) in ((0, "-inf"), (1, "inf"))  # an infinite bound on its own side is free
            if not free_side:
                bound_cases.append((f"{('lower', 'upper')[side]}-{label}", tuple(pair)))
    add("update", "bounds", bound_cases, lambda v: cu.update(KABE.model, DATA, method="cvxpy", bounds=v), "bound")
    add("update", "bounds", [("with-normal", (0.0, None))], lambda v: cu.update(KABE.model, DATA, bounds=v), "bounds")
    add("resolve_bounds", "bounds", bound_cases[:6], lambda v: cu.resolve_bounds(v, NOMINAL), "bound")
    add(
        "resolve_bounds",
        "nominal",
        array_mutations(NOMINAL, rng, shape=False),
        lambda v: cu.resolve_bounds(None, v),
        "nominal",
    )
    add(
        "resolve_bounds",
        "names",
        [("number", 3.0), ("short", NAMES[:2]), ("object", object())],
        lambda v: cu.resolve_bounds(None, NOMINAL, v),
        "names",
    )

    # correlation (issue 3)
    def real_or_complex(value):  # complex modes are valid for the MAC and the modal scale factor
        return [m for m in array_mutations(value, rng, shape=False) if not m[0].startswith("complex")]

    for name, first, second in (("mac", "phi_a", "phi_b"), ("modal_scale_factor", "phi_ref", "phi")):
        function = getattr(cu, name)
        add(name, first, real_or_complex(SHAPES), lambda v, f=function: f(v, SHAPES))
        add(name, second, real_or_complex(SHAPES), lambda v, f=function: f(SHAPES, v))
        add(
            name,
            "rows",
            [("one-short", SHAPES[:-1]), ("zero-mode", np.zeros((8, 1)))],
            lambda v, f=function: f(SHAPES, v),
            "rows|zero|shape",
        )
    for name in ("mass_normalize", "orthogonality", "orthogonalize"):
        function = getattr(cu, name)
        add(name, "shapes", array_mutations(SHAPES, rng, shape=False), lambda v, f=function: f(v, MASS), "shapes")
        add(name, "mass", matrix_mutations(MASS, rng), lambda v, f=function: f(SHAPES, v), "mass")
    add(
        "orthogonalize",
        "method",
        [("unknown", "qr"), ("none", None)],
        lambda v: cu.orthogonalize(SHAPES, MASS, v),
        "method",
    )
    add("pair_modes", "measured", real_or_complex(SHAPES), lambda v: cu.pair_modes(v, SHAPES), "measured")
    add(
        "pair_modes",
        "threshold",
        [("nan", np.nan), ("string", "x"), ("above-one", 2.0)],
        lambda v: cu.pair_modes(SHAPES, SHAPES, threshold=v),
        "threshold",
    )
    add("compare_frequencies", "model", TYPE_MUTATIONS, lambda v: cu.compare_frequencies(v, DATA), "model")
    add("compare_frequencies", "data", TYPE_MUTATIONS, lambda v: cu.compare_frequencies(KABE.model, v), "data|modes")
    add(
        "compare_frequencies",
        "theta",
        array_mutations(NOMINAL, rng),
        lambda v: cu.compare_frequencies(KABE.model, DATA, theta=v),
        "theta",
    )

    # reductions, expansions, identifiability, dynamic residual, iterated TAM (issue 4)
    for name in ("irs", "serep"):
        function = getattr(cu, name)
        add(name, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, TEST_DOFS), "model")
        add(
            name, "dofs", [*index_mutations(TEST_DOFS, 8), ("empty", [])], lambda v, f=function: f(TAM.model, v), "dofs"
        )
        add(
            name,
            "theta",
            array_mutations(np.array(TAM.model.nominal), rng),
            lambda v, f=function: f(TAM.model, TEST_DOFS, v),
            "theta",
        )
    add(
        "serep",
        "n_modes",
        [("zero", 0), ("above-r", 6), ("fraction", 2.5), ("string", "2"), ("bool", True)],
        lambda v: cu.serep(TAM.model, TEST_DOFS, n_modes=v),
        "n_modes",
    )
    for name in ("expand_guyan", "expand_serep", "expand_dynamic"):
        function = getattr(cu, name)
        add(name, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, TAM_DATA), "model")
        add(name, "data", TYPE_MUTATIONS, lambda v, f=function: f(TAM.model, v), "data")
        add(
            name,
            "theta",
            array_mutations(np.array(TAM.model.nominal), rng),
            lambda v, f=function: f(TAM.model, TAM_DATA, v),
            "theta",
        )
    reduction_specs = [
        ("unknown", "gyuan"),
        ("pair-no-mapping", ("serep", 3)),
        ("pair-unknown", ("foo", {})),
        ("triple", ("serep", {}, 1)),
        ("sets-theta", ("serep", {"theta": NOMINAL})),
        ("bad-option", ("serep", {"n_modes": 0})),
        ("unknown-option", ("irs", {"foo": 1})),
    ]
    add(
        "update",
        "reduction",
        reduction_specs,
        lambda v: cu.update(TAM.model, TAM_DATA, reduction=v),
        "reduction|n_modes|foo|option",
    )
    add("identifiability", "model", TYPE_MUTATIONS, lambda v: cu.identifiability(v, DATA), "model")
    add("identifiability", "data", TYPE_MUTATIONS, lambda v: cu.identifiability(KABE.model, v), "data")
    add(
        "identifiability",
        "reduction",
        reduction_specs,
        lambda v: cu.identifiability(TAM.model, TAM_DATA, v),
        "reduction|n_modes|foo|option",
    )
    add(
        "identifiability",
        "method",
        [("unknown", "newton"), ("number", 1)],
        lambda v: cu.identifiability(KABE.model, DATA, method=v),
        "method",
    )
    add(
        "identifiability",
        "theta",
        array_mutations(NOMINAL, rng),
        lambda v: cu.identifiability(KABE.model, DATA, method="dynamic-residual", theta=v),
        "theta",
    )
    from cvxupdate.methods import dynamic_residual

    add("dynamic_residual", "model", TYPE_MUTATIONS, lambda v: dynamic_residual(v, TAM_DATA), "model")
    add("dynamic_residual", "data", TYPE_MUTATIONS, lambda v: dynamic_residual(TAM.model, v), "data")
    # (-1e308, 1e308) is legal, if odd: only the cvxpy path, which scales the bounds, must refuse it.
    legal = {"too-large"}
    add(
        "dynamic_residual",
        "bounds",
        [b for b in bound_cases if b[0] not in legal],
        lambda v: dynamic_residual(TAM.model, TAM_DATA, bounds=v),
        "bound",
    )
    iteration = [("nan", np.nan), ("negative", -1.0), ("string", "x"), ("bool", True), ("none", None)]
    add("dynamic_residual", "tol", iteration, lambda v: dynamic_residual(TAM.model, TAM_DATA, tol=v), "tol")
    add(
        "dynamic_residual",
        "max_iter",
        [*iteration, ("zero", 0), ("fraction", 2.5)],
        lambda v: dynamic_residual(TAM.model, TAM_DATA, max_iter=v),
        "max_iter",
    )
    add(
        "update",
        "iterate",
        [("string", "yes"), ("number", 1), ("none", None)],
        lambda v: cu.update(TAM.model, TAM_DATA, iterate=v),
        "iterate",
    )
    add("update", "tol", iteration, lambda v: cu.update(TAM.model, TAM_DATA, iterate=True, tol=v), "tol")
    add(
        "update",
        "max_iter",
        [*iteration, ("zero", 0)],
        lambda v: cu.update(TAM.model, TAM_DATA, iterate=True, max_iter=v),
        "max_iter",
    )
    add(
        "update",
        "dynamic-residual",
        [("iterate", {"iterate": True}), ("solver_options", {"solver_options": {"max_iter": 3}})],
        lambda v: cu.update(TAM.model, TAM_DATA, method="dynamic-residual", **v),
        "iterate|solver_options",
    )

    # peer methods, consistency, strain energy, Monte Carlo (issue 3, issue 5)
    from cvxupdate.methods import baruch, berman_nagy, kabe, sensitivity, white_maytum

    for name, function in (
        ("baruch", baruch),
        ("berman_nagy", berman_nagy),
        ("kabe", kabe),
        ("sensitivity", sensitivity),
    ):
        add(name, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, DATA), "model")
        add(name, "data", TYPE_MUTATIONS, lambda v, f=function: f(KABE.model, v), "data")
    add("sensitivity", "bounds", bound_cases[:6], lambda v: sensitivity(KABE.model, DATA, bounds=v), "bound")
    add(
        "sensitivity",
        "max_iter",
        iteration,  # max_iter=0 is legal here: no step, converged=False
        lambda v: sensitivity(KABE.model, DATA, max_iter=v),
        "max_iter",
    )
    add("sensitivity", "tol", iteration, lambda v: sensitivity(KABE.model, DATA, tol=v), "tol")
    add(
        "sensitivity",
        "derivative",
        [("unknown", "exact"), ("none", None)],
        lambda v: sensitivity(KABE.model, DATA, derivative=v),
        "derivative",
    )
    add(
        "sensitivity",
        "shape_weight",
        [("nan", np.nan), ("negative", -1.0), ("string", "x")],
        lambda v: sensitivity(KABE.model, DATA, shape_weight=v),
        "shape_weight",
    )
    add("white_maytum", "model", TYPE_MUTATIONS, lambda v: white_maytum(v, EIGENVALUES, [0, 1]), "model")
    add(
        "white_maytum",
        "eigenvalues",
        array_mutations(EIGENVALUES, rng),
        lambda v: white_maytum(KABE.model, v, [0, 1]),
        "eigenvalues",
    )
    add(
        "white_maytum",
        "modes",
        index_mutations(np.array([0, 1]), 8),
        lambda v: white_maytum(KABE.model, EIGENVALUES, v),
        "modes",
    )
    add(
        "white_maytum",
        "exclude",
        [("unknown", ["k9"]), ("out-of-range", [6]), ("object", [object()])],
        lambda v: white_maytum(KABE.model, EIGENVALUES, [0, 1], exclude=v),
        "group",
    )
    add("consistency", "model", TYPE_MUTATIONS, lambda v: cu.consistency(v, KABE.model.stiffness()), "model")
    add(
        "consistency",
        "stiffness",
        matrix_mutations(KABE.model.stiffness().toarray(), rng),
        lambda v: cu.consistency(KABE.model, v),
        "stiffness",
    )
    add("strain_energy_distribution", "model", TYPE_MUTATIONS, cu.strain_energy_distribution, "model")
    add(
        "strain_energy_distribution",
        "theta",
        array_mutations(NOMINAL, rng),
        lambda v: cu.strain_energy_distribution(KABE.model, v),
        "theta",
    )
    add(
        "strain_energy_distribution",
        "n_modes",
        [("zero", 0), ("too-many", 9), ("fraction", 1.5)],
        lambda v: cu.strain_energy_distribution(KABE.model, n_modes=v),
        "n_modes",
    )
    add(
        "monte_carlo",
        "noise",
        [("nan", np.nan), ("negative", -0.1), ("string", "x"), ("triple", (0.1, 0.1, 0.1))],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=v, n=2, seed=0),
        "noise",
    )
    add(
        "monte_carlo",
        "n",
        [("zero", 0), ("fraction", 2.5), ("string", "2"), ("bool", True)],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=v, seed=0),
        "n",
    )
    add(
        "monte_carlo",
        "levels",
        [("above-100", [50.0, 150.0]), ("nan", [np.nan]), ("string", "x")],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=2, seed=0, levels=v),
        "levels",
    )
    add(
        "monte_carlo",
        "seed",
        [("string", "x"), ("negative", -1), ("fraction", 0.5)],
        lambda v: cu.monte_carlo(KABE.model, DATA, noise=0.01, n=2, seed=v),
        "seed",
    )

    # convex variants (issue 5): weights, regularization, lam, sign, psd, relative bounds
    add(
        "update",
        "weights",
        [
            ("string", "x"),
            ("short-per-mode", cu.weights.per_mode([1.0])),
            ("short-per-dof", cu.weights.per_dof(np.ones(3))),
            ("array", np.ones(3)),
        ],
        lambda v: cu.update(KABE.model, DATA, weights=v),
        "weight",
    )
    for name in ("per_mode", "per_dof", "per_equation"):
        function = getattr(cu.weights, name)
        add(
            f"weights.{name}", "weights", [m for m in array_mutations(np.ones(2), rng, shape=False)], function, "weight"
        )
    sized = ("one-short", "one-long", "empty")  # any (q, q) size is a covariance until it meets a system
    add(
        "weights.covariance",
        "matrix",
        [m for m in matrix_mutations(np.eye(16), rng) if not m[0].endswith(sized)],
        cu.weights.covariance,
        "covariance",
    )
    add(
        "update",
        "regularization",
        [("unknown", "ridge"), ("number", 1)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", regularization=v, lam=1.0),
        "regularization",
    )
    add(
        "update",
        "lam",
        [("nan", np.nan), ("negative", -1.0), ("unknown-rule", "aic"), ("array", np.ones(2))],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", regularization="tikhonov", lam=v),
        "lam",
    )
    add(
        "update",
        "sign",
        [("unknown", "up"), ("number", 1)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", sign=v),
        "sign",
    )
    add(
        "update",
        "psd",
        [("string", "yes"), ("nan", np.nan), ("negative", -1.0)],
        lambda v: cu.update(KABE.model, DATA, method="cvxpy", psd=v),
        "psd",
    )
    add(
        "bounds.relative",
        "fraction",
        [("nan", np.nan), ("negative", -0.5), ("string", "x")],
        cu.bounds.relative,
        "relative bound",
    )
    add("bounds.physical", "minimum", [("nan", np.nan), ("string", "x")], cu.bounds.physical, "minimum")

    # large models (issue 6): factorization backends, assembly forms, generators, deformation form
    from cvxupdate.elements import from_deformations

    stiffness = KABE.model.stiffness()
    any_size = ("one-short", "one-long")  # an SPD matrix of any size can be factored
    factorizable = [m for m in matrix_mutations(stiffness.toarray(), rng) if not m[0].endswith(any_size)]
    add("factorize", "matrix", factorizable, cu.factorize, "matrix")
    add(
        "factorize",
        "matrix",
        [("singular", KABE.model.groups[0]), ("indefinite", -stiffness)],
        cu.factorize,
        "singular|positive|definite|pivot",
    )
    add(
        "factorize",
        "backend",
        [("unknown", "mumps"), ("none", None), ("number", 1)],
        lambda v: cu.factorize(stiffness, v),
        "backend",
    )
    add(
        "factorize",
        "labels",
        [("short", np.arange(3)), ("object", object())],
        lambda v: cu.factorize(stiffness, labels=v),
        "labels",
    )
    add(
        "update",
        "assembly",
        [("unknown", "rows"), ("number", 1), ("adjoint-with-all-dofs", "adjoint")],
        lambda v: cu.update(KABE.model, DATA, assembly=v),
        "assembly",
    )
    add(
        "update",
        "backend",
        [("unknown", "mumps"), ("number", 1)],
        lambda v: cu.update(TAM.model, TAM_DATA, backend=v),
        "backend",
    )
    add(
        "build_system",
        "assembly",
        [("elements-without-element-data", "elements")],
        lambda v: cu.build_system(_model(), DATA, assembly=v),
        "assembly",
    )
    add(
        "guyan",
        "backend",
        [("unknown", "mumps"), ("none", None)],
        lambda v: cu.guyan(TAM.model, TEST_DOFS, backend=v),
        "backend",
    )
    sizes = [("zero", 0), ("negative", -1), ("fraction", 1.5), ("string", "2"), ("bool", True), ("none", None)]
    add("problems.space_truss", "bays", sizes, cu.problems.space_truss, "bays")
    add("problems.space_truss", "groups", sizes, lambda v: cu.problems.space_truss(2, groups=v), "groups")
    add(
        "problems.space_truss",
        "bay_length",
        [("nan", np.nan), ("negative", -1.0), ("string", "x")],
        lambda v: cu.problems.space_truss(2, bay_length=v),
        "bay_length",
    )
    add("problems.plate_lattice", "nx", sizes, cu.problems.plate_lattice, "nx")
    add("problems.plate_lattice", "groups", sizes, lambda v: cu.problems.plate_lattice(3, groups=v), "groups")
    chain = sp.csr_array(np.array([[1.0, 0.0, 0.0], [-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]]))
    good = {"a": (chain, np.ones(3))}
    add(
        "from_deformations",
        "masses",
        array_mutations(np.ones(3), rng, shape=False),
        lambda v: from_deformations(v, good, {"a": 1.0}),
        "masses",
    )
    add(
        "from_deformations",
        "deformations",
        [
            ("missing", {}),
            ("k-short", {"a": (chain, np.ones(2))}),
            ("k-nan", {"a": (chain, np.array([1.0, np.nan, 1.0]))}),
            ("B-nan", {"a": (sp.csr_array(np.where(chain.toarray() == 1.0, np.nan, 0.0)), np.ones(3))}),
            ("B-wrong-width", {"a": (chain[:, :2], np.ones(3))}),
            ("not-a-pair", {"a": chain}),
            ("string", "a"),
        ],
        lambda v: from_deformations(np.ones(3), v, {"a": 1.0}),
        "deformation|group|B|k",
    )

    # the plausibility checks themselves
    check_modes = cu.validation.check_modes
    add("validation.check_modes", "model", TYPE_MUTATIONS, lambda v: check_modes(v, TAM_DATA, GUYAN), "model")
    add("validation.check_modes", "data", TYPE_MUTATIONS, lambda v: check_modes(TAM.model, v, GUYAN), "data")
    add(
        "validation.check_modes",
        "reduction",
        [*TYPE_MUTATIONS[1:], ("none-and-no-shapes", None)],
        lambda v: check_modes(TAM.model, TAM_DATA, v),
        "reduction",
    )
    add(
        "validation.check_modes",
        "expanded",
        array_mutations(GUYAN.expand(TAM_DATA.shapes), rng),
        lambda v: check_modes(TAM.model, TAM_DATA, expanded=v),
        "expanded",
    )

    # inputs that are well-formed one by one but wrong together (the rest of the list)
    floating = assemble([Spring("k", 0), Spring("k", 0, 1), Spring("c", 2, 3)], np.ones(4), {"k": 1.0, "c": 1.0})
    doubled = cu.ParameterizedModel(MASS, [*GROUPS, GROUPS[0]], [*NOMINAL, 1.0])
    semantic = [
        ("q-below-p", lambda: cu.update(TAM.model, TAM.exact_modes(1)), "Eq. (21)"),
        ("rank-deficient", lambda: cu.update(doubled, DATA), "rank"),
        ("singular-K_dd", lambda: cu.update(floating, cu.ModalData(np.eye(2), [1.0, 2.0], dofs=[0, 1])), "DOFs [2, 3]"),
        (
            "solver-limit",
            lambda: cu.update(
                KABE.model, KABE.simulated, method="cvxpy", bounds=(0, None), solver_options={"max_iter": 1}
            ),
            "status",
        ),
    ]
    cases += [Case("update", "together", label, call, names) for label, call, names in semantic]
    return cases


CORPUS = corpus()


@pytest.mark.parametrize("case", CORPUS, ids=[f"{c.entry}-{c.argument}-{c.label}" for c in CORPUS])
def test_malformed_input_raises_a_package_error(case):
    with pytest.raises(cu.CvxUpdateError) as caught:
        case.call()
    message = str(caught.value).lower()
    assert any(word.lower() in message for word in case.names.split("|")), f"not naming {case.names!r}: {message}"


def test_the_corpus_covers_every_public_entry_point():
    covered = {case.entry.split(".")[0] for case in CORPUS}
    entry_points = {
        "ParameterizedModel",
        "assemble",
        "free_dofs",
        "ModalData",
        "normal_modes",
        "guyan",
        "Reduction",
        "build_system",
        "LinearSystem",
        "check_identifiable",
        "solve",
        "update",
        "resolve_bounds",
        "mac",
        "modal_scale_factor",
        "mass_normalize",
        "orthogonality",
        "orthogonalize",
        "pair_modes",
        "compare_frequencies",
        "irs",
        "serep",
        "expand_guyan",
        "expand_serep",
        "expand_dynamic",
        "identifiability",
        "dynamic_residual",
        "baruch",
        "berman_nagy",
        "kabe",
        "sensitivity",
        "white_maytum",
        "consistency",
        "strain_energy_distribution",
        "monte_carlo",
        "weights",
        "bounds",
        "factorize",
        "problems",
        "from_deformations",
        "validation",
    }
    assert entry_points <= covered
    assert len(CORPUS) > 1900


# ---- malformed files (issue 7): matrices, measured modes, problem files ------------------------------------------

MATRIX_FILES = {
    "missing.mtx": None,
    "empty.mtx": "",
    "garbage.mtx": "this is not a matrix\n1 2 3\n",
    "truncated.mtx": "%%MatrixMarket matrix coordinate real general\n3 3 4\n1 1 1.0\n",
    "nan.mtx": "%%MatrixMarket matrix array real general\n2 2\n1.0\nnan\nnan\n1.0\n",
    "complex.mtx": "%%MatrixMarket matrix coordinate complex general\n2 2 1\n1 1 1.0 2.0\n",
    "unknown.txt": "1 0\n0 1\n",
    "garbage.npz": "not a zip archive",
    "garbage.op4": "not an op4 file\n",
}


def _write_npz(folder):
    np.savez(folder / "two.npz", A=np.eye(2), B=np.eye(3))
    np.savez(folder / "cube.npz", A=np.ones((2, 2, 2)))
    np.savez(folder / "words.npz", A=np.array([["a", "b"], ["c", "d"]]))
    return ["two.npz", "two.npz#C", "cube.npz", "words.npz"]


MODE_FILES = {
    "empty.csv": "",
    "unit.csv": "frequency_khz,1.0\n0.5\n1.0\n",
    "header.csv": "eigenvalue_rad2_s2,one\n0.5\n1.0\n",
    "ragged.csv": "eigenvalue_rad2_s2,1.0,2.0\n0.5,1.0\n1.0\n",
    "nan.csv": "eigenvalue_rad2_s2,1.0\nnan\n1.0\n",
    "negative.csv": "frequency_hz,-1.0\n0.5\n1.0\n",
    "dof-repeated.csv": "eigenvalue_rad2_s2,1.0\n0,0.5\n0,1.0\n",
    "dof-fraction.csv": "eigenvalue_rad2_s2,1.0\n0.5,0.5\n1,1.0\n",
    "number-words.csv": "eigenvalue_rad2_s2,1.0\nhalf\none\n",
    "garbage.uff": "not a universal file\n",
    "unknown.txt": "eigenvalue_rad2_s2,1.0\n0.5\n1.0\n",
}

#: (label, the text in problem.toml to replace, its replacement)
TOML_MUTATIONS = [
    ("not-toml", "[model]", "[model"),
    ("no-mass", 'mass = "M.mtx"\n', ""),
    ("missing-matrix-file", 'mass = "M.mtx"', 'mass = "nothing.mtx"'),
    ("mass-not-a-string", 'mass = "M.mtx"', "mass = 3"),
    ("unknown-key", "[model]\n", "[model]\nstiffnes = 1\n"),
    ("unknown-table", "[data]\n", "[dat]\n"),
    ("nominal-string", "nominal = 40.0", 'nominal = "forty"'),
    ("nominal-nan", "nominal = 40.0", "nominal = nan"),
    ("group-without-name", 'name = "k1"\n', ""),
    ("duplicate-group", 'name = "k2"', 'name = "k1"'),
    ("modes-missing", 'modes = "modes.csv"', 'modes = "none.csv"'),
    ("test-dofs-out-of-range", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6, 70]"),
    ("test-dofs-repeated", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6, 6]"),
    ("test-dofs-short", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6]"),
    ("unknown-method", 'method = "cvxpy"', 'method = "magic"'),
    ("unknown-reduction", 'reduction = "guyan"', 'reduction = "gyuan"'),
    ("bounds-not-a-pair", 'bounds = [0.0, "inf"]', "bounds = [0.0]"),
    ("bounds-inverted", 'bounds = [0.0, "inf"]', "bounds = [100.0, 1.0]"),
    ("bounds-word", 'bounds = [0.0, "inf"]', 'bounds = ["zero", "inf"]'),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("malformed")
    for name, text in {**MATRIX_FILES, **MODE_FILES}.items():
        if text is not None:
            (folder / name).write_text(text)
    return folder


@pytest.mark.parametrize("name", [*MATRIX_FILES, "two.npz", "two.npz#C", "cube.npz", "words.npz", "."])
def test_malformed_matrix_files_raise_a_package_error(files, name):
    _write_npz(files)
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.read_matrix(files / name if name != "." else files)
    assert name.split("#")[0].strip(".") in str(caught.value) or name == ".", str(caught.value)


@pytest.mark.parametrize("name", list(MODE_FILES))
def test_malformed_mode_files_raise_a_package_error(files, name):
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.read_modes(
            files / name, n_dof=8, test_dofs=[0, 1] if name.startswith(("unit", "nan", "neg", "num")) else None
        )
    assert name in str(caught.value), str(caught.value)


@pytest.mark.parametrize("label, old, new", TOML_MUTATIONS, ids=[m[0] for m in TOML_MUTATIONS])
def test_malformed_problem_files_raise_a_package_error(tmp_path, label, old, new):
    from tests.problem_dir import write_problem

    toml, _, _ = write_problem(tmp_path)
    text = toml.read_text()
    assert old in text, f"the mutation {label!r} does not apply"
    toml.write_text(text.replace(old, new, 1))
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.load_problem(toml)
    assert "problem.toml" in str(caught.value), str(caught.value)
