"""The caller's inputs are never modified, and results are bitwise the same run to run."""

from __future__ import annotations

import copy
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble
from tests.helpers import ROOT, SPARSE_FORMATS


def snapshot(value):
    """Everything about an input that a careless callee could change: values, internals, flags."""
    if sp.issparse(value):
        state = {"format": value.format, "shape": value.shape, "dtype": value.dtype}
        for attribute in ("data", "indices", "indptr", "row", "col", "offsets"):
            array = getattr(value, attribute, None)
            if isinstance(array, np.ndarray):
                state[attribute] = (array.copy(), array.flags.writeable)
        if value.format in ("lil", "dok"):
            state["dense"] = value.toarray()
        if value.format in ("csr", "csc", "bsr"):
            state["canonical"] = value.has_canonical_format
        return state
    if isinstance(value, np.ndarray):
        return value.copy(), value.flags.writeable, value.dtype
    return copy.deepcopy(value)


def assert_unchanged(before, value):
    after = snapshot(value)
    if isinstance(before, dict):
        assert before.keys() == after.keys()
        for key in before:
            assert_unchanged_part(before[key], after[key], key)
    else:
        assert_unchanged_part(before, after, "value")


def assert_unchanged_part(before, after, key):
    if isinstance(before, tuple):
        for b, a in zip(before, after, strict=True):
            assert_unchanged_part(b, a, key)
    elif isinstance(before, np.ndarray):
        assert before.dtype == after.dtype and before.shape == after.shape, key
        np.testing.assert_array_equal(before, after, err_msg=key)
    else:
        assert before == after, key


def messy(matrix: np.ndarray, fmt: str):
    """``matrix`` in format ``fmt``, non-canonical where the format allows (duplicates, unsorted, zeros)."""
    if fmt == "coo":
        coo = sp.coo_array(matrix)
        half = coo.data / 2.0
        return sp.coo_array(
            (np.r_[half, half, 0.0], (np.r_[coo.row, coo.row, 0], np.r_[coo.col, coo.col, 0])), shape=matrix.shape
        )
    if fmt in ("csr", "csc"):
        compressed = sp.csr_array(matrix) if fmt == "csr" else sp.csc_array(matrix)
        # Reverse the indices inside every row (column): valid, but unsorted.
        data, indices = compressed.data.copy(), compressed.indices.copy()
        for start, stop in zip(compressed.indptr[:-1], compressed.indptr[1:], strict=True):
            data[start:stop], indices[start:stop] = data[start:stop][::-1], indices[start:stop][::-1]
        cls = sp.csr_array if fmt == "csr" else sp.csc_array
        return cls((data, indices, compressed.indptr.copy()), shape=matrix.shape)
    return sp.csr_array(matrix).asformat(fmt)


@pytest.fixture(scope="module")
def inputs():
    problem = cu.problems.kabe_tam()
    data = problem.exact_modes(3)
    return {
        "mass": problem.model.mass.toarray(),
        "groups": [g.toarray() for g in problem.model.groups],
        "nominal": np.array(problem.model.nominal),
        "shapes": np.array(data.shapes),
        "eigenvalues": np.array(data.eigenvalues),
        "dofs": np.array(problem.test_dofs),
    }


@pytest.mark.parametrize("fmt", ["dense", "list", *SPARSE_FORMATS])
def test_no_input_is_modified_and_no_output_is_nan(inputs, fmt):
    def convert(matrix):
        if fmt == "dense":
            return np.array(matrix)
        if fmt == "list":
            return matrix.tolist()
        return messy(matrix, fmt)

    mass = convert(inputs["mass"])
    groups = [convert(g) for g in inputs["groups"]]
    fixed = convert(0.5 * inputs["groups"][0])
    nominal, shapes = inputs["nominal"].copy(), inputs["shapes"].copy()
    eigenvalues, dofs = inputs["eigenvalues"].copy(), inputs["dofs"].copy()
    lower, upper = np.zeros(nominal.size), np.full(nominal.size, 1e3)
    arguments = [mass, *groups, fixed, nominal, shapes, eigenvalues, dofs, lower, upper]
    before = [snapshot(a) for a in arguments]

    model = cu.ParameterizedModel(mass, groups, nominal, fixed=fixed)
    data = cu.ModalData(shapes, eigenvalues, dofs=dofs)
    reduction = cu.guyan(model, dofs, nominal)
    system = cu.build_system(model, data)
    outputs = [
        model,
        data,
        reduction,
        system,
        cu.ModalData.from_omega(shapes, np.sqrt(eigenvalues), dofs=dofs),
        cu.ModalData.from_hz(shapes, np.sqrt(eigenvalues) / (2 * np.pi), dofs=dofs),
        data.select(np.array([0, 1])),
        data.at_dofs(dofs[::-1].copy()),
        model.stiffness(nominal),
        model.with_nominal(nominal),
        cu.normal_modes(model, nominal),
        reduction.apply(mass),
        reduction.expand(shapes),
        reduction.reduced_model(model),
        system.residual(nominal * 0),
        cu.resolve_bounds((lower, upper), nominal)[0],
        *(cu.solve(system, method) for method in cu.METHODS),
        cu.update(model, data, method="cvxpy", bounds=(lower, upper)),
        cu.irs(model, dofs, nominal),
        cu.serep(model, dofs, nominal),
        cu.expand_guyan(model, data, nominal),
        cu.expand_serep(model, data, nominal),
        cu.expand_dynamic(model, data, nominal),
        cu.identifiability(model, data).singular_values,
        cu.identifiability(model, data, method="dynamic-residual", theta=nominal).singular_values,
        cu.update(model, data, reduction="serep", iterate=True),
        cu.update(model, data, method="dynamic-residual", bounds=(lower, upper)),
        cu.mac(shapes, shapes),
        cu.pair_modes(shapes, shapes).mac,
        cu.compare_frequencies(model, data, theta=nominal).error_percent,
    ]

    for value, state in zip(arguments, before, strict=True):
        assert_unchanged(state, value)
    for output in outputs:  # and no public function returned NaN or inf
        for array in numbers_in(output):
            assert np.all(np.isfinite(array)), output


def numbers_in(value):
    """The numeric arrays a result holds (its matrices, vectors and scalars)."""
    if sp.issparse(value):
        return [value.data]
    if isinstance(value, np.ndarray):
        return [value] if value.dtype.kind in "fc" else []
    if isinstance(value, cu.ParameterizedModel):
        return [value.mass.data, value.fixed.data, value.nominal, *(g.data for g in value.groups)]
    if isinstance(value, cu.ModalData):
        return [value.shapes, value.eigenvalues]
    if isinstance(value, cu.Reduction):
        return numbers_in(value.transform)
    if isinstance(value, cu.LinearSystem):
        return [value.matrix, value.rhs]
    if isinstance(value, cu.UpdateResult):
        return [value.theta, value.s, value.stiffness.data, np.array([value.residual_norm])]
    raise TypeError(type(value))


def test_stored_arrays_are_owned_copies(inputs):
    """Writing to the caller's arrays after the call does not reach into the package's objects."""
    mass, shapes, nominal = inputs["mass"].copy(), inputs["shapes"].copy(), inputs["nominal"].copy()
    model = cu.ParameterizedModel(mass, inputs["groups"], nominal)
    data = cu.ModalData(shapes, inputs["eigenvalues"], dofs=inputs["dofs"])
    result = cu.update(model, data)
    theta = result.theta.copy()
    mass[...] = 0.0
    shapes[...] = 0.0
    nominal[...] = 0.0
    assert model.mass.sum() > 0 and np.abs(data.shapes).sum() > 0 and np.all(model.nominal > 0)
    np.testing.assert_array_equal(cu.update(model, data).theta, theta)


def test_assemble_does_not_modify_its_inputs():
    masses = np.array([1.0, 2.0, 3.0])
    nominal = {"a": 1.0, "b": 2.0}
    springs = [Spring("a", 0), Spring("b", 0, 1), Spring("a", 1, 2)]
    constrained = np.array([2])
    before = [snapshot(x) for x in (masses, nominal, springs, constrained)]
    assemble(springs, masses, nominal, constrained=constrained)
    for value, state in zip((masses, nominal, springs, constrained), before, strict=True):
        assert_unchanged(state, value)


# ---- determinism ------------------------------------------------------------------------------

FINGERPRINT = """
import hashlib
import numpy as np
import cvxupdate as cu

def fingerprint():
    digest = hashlib.sha256()
    def add(*arrays):
        for a in arrays:
            digest.update(np.ascontiguousarray(a).tobytes())
    for problem, modes in ((cu.problems.kabe_8dof(), 2), (cu.problems.kabe_tam(), 3)):
        data = problem.exact_modes(modes) if problem.simulated is None else problem.simulated
        for reduce in (cu.guyan, cu.irs, cu.serep):
            transform = reduce(problem.model, [1, 4, 5, 6, 7]).transform
            add(transform.toarray() if hasattr(transform, "toarray") else transform)
        add(cu.normal_modes(problem.model).shapes, cu.update(problem.model, data, method="dynamic-residual").theta)
        for method, bounds in (("normal", None), ("lstsq", None), ("cvxpy", None), ("cvxpy", (0, None))):
            result = cu.update(problem.model, data, method=method, bounds=bounds)
            add(result.theta, result.stiffness.toarray(), result.system.matrix, result.system.rhs)
            add([result.residual_norm], result.active_bounds)
            digest.update(result.message.encode())
    return digest.hexdigest()

if __name__ == "__main__":
    print(fingerprint())
"""


def fingerprint() -> str:
    namespace: dict = {"__name__": "fingerprint"}
    exec(FINGERPRINT, namespace)
    return namespace["fingerprint"]()


def test_results_are_bitwise_identical_call_to_call():
    assert fingerprint() == fingerprint()


def test_results_are_bitwise_identical_in_a_fresh_interpreter():
    """Another process (another hash seed, another memory layout) computes the very same bits."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONHASHSEED": "12345"}
    done = subprocess.run([sys.executable, "-c", FINGERPRINT], capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == fingerprint()
