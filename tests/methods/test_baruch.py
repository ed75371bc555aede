"""Baruch / Berman-Nagy closed forms: they reproduce the modes and fill zero coefficients."""

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.errors import DataError


def test_baruch_reproduces_the_modes_and_fills_every_zero(kabe):
    data = kabe.exact_modes(2)
    res = cu.methods.baruch(kabe.model, data)
    stiffness = res.stiffness.toarray()
    phi = np.array(data.shapes)
    mass = kabe.model.mass.toarray()
    assert np.allclose(stiffness @ phi, mass @ phi * data.eigenvalues, atol=1e-9)
    assert np.allclose(stiffness, stiffness.T)
    # Ka has 24 nonzeros of 64: the correction fills all 40 zeros (new load paths).
    zeros = int(np.count_nonzero(kabe.model.stiffness().toarray() == 0))
    assert zeros == 40
    assert res.details["new_nonzeros"] == cu.methods.count_new_nonzeros(kabe.model.stiffness(), stiffness) == 40
    assert not cu.consistency(kabe.model, res.stiffness).consistent
    assert res.theta is None and res.active_bounds.shape == (0,)


def test_baruch_with_every_mode_is_the_exact_stiffness(kabe):
    res = cu.methods.baruch(kabe.model, kabe.exact_modes())
    assert np.abs((res.stiffness - kabe.exact_model.stiffness()).toarray()).max() < 1e-8
    assert res.details["new_nonzeros"] == 0


def test_baruch_orthogonalizes_imperfect_modes_or_refuses_them(kabe):
    res = cu.methods.baruch(kabe.model, kabe.simulated)
    used = res.details["shapes"]
    assert np.allclose(used.T @ kabe.model.mass @ used, np.eye(2), atol=1e-12)
    assert res.residual_norm < 1e-9
    assert res.details["orthogonality"] > 0.01
    with pytest.raises(DataError, match="mass-orthonormal"):
        cu.methods.baruch(kabe.model, kabe.simulated, orthogonalize_modes=False)


def test_berman_nagy_corrects_the_mass_so_the_measured_modes_are_orthonormal(kabe):
    data = kabe.simulated
    res = cu.methods.berman_nagy(kabe.model, data)
    mass = res.details["mass"]
    phi = np.array(data.shapes)
    assert np.allclose(phi.T @ mass @ phi, np.eye(2), atol=1e-10)
    assert np.allclose(res.stiffness.toarray() @ phi, mass @ phi * data.eigenvalues, atol=1e-8)
    assert res.details["new_nonzeros"] > 0


def test_matrix_methods_need_every_dof(tam):
    with pytest.raises(DataError, match="every DOF"):
        cu.methods.baruch(tam.model, tam.exact_modes(2))


def assert_frozen(details):
    """Every array of a result's details is read-only (issue 18, class 3), sparse ones included."""
    arrays = 0
    for value in details.values():
        for array in (value.data, value.indices, value.indptr) if sp.issparse(value) else (value,):
            if isinstance(array, np.ndarray):
                arrays += 1
                with pytest.raises(ValueError, match="read-only"):
                    array.flat[0] = 99.0
    with pytest.raises(TypeError):
        details["shapes"] = None
    return arrays


@pytest.mark.parametrize("method", ["baruch", "berman_nagy"])
def test_matrix_methods_return_frozen_details(kabe, method):
    res = getattr(cu.methods, method)(kabe.model, kabe.simulated.select([0, 1]))
    assert assert_frozen(res.details) >= 1


def test_count_new_nonzeros_checks_its_matrices(kabe):
    reference = kabe.model.stiffness()
    assert cu.methods.count_new_nonzeros(reference, reference) == 0
    assert cu.methods.count_new_nonzeros(reference, np.ones((8, 8))) == 64 - reference.nnz
    assert cu.methods.count_new_nonzeros(reference.toarray(), sp.coo_array(np.ones((8, 8)))) == 64 - reference.nnz
    with pytest.raises(cu.ModelError, match="reference has shape"):
        cu.methods.count_new_nonzeros(reference, np.ones((7, 7)))
    with pytest.raises(cu.ModelError, match="stiffness contains NaN"):
        cu.methods.count_new_nonzeros(reference, np.full((8, 8), np.nan))
