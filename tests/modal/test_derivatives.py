"""Eigenvalue and eigenvector derivatives (cvxupdate.modal._derivatives) against central differences."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.factorization import factorize
from cvxupdate.modal import _derivatives
from cvxupdate.modal._derivatives import eigen_derivatives, modal_acceleration_derivatives


def _modes(model, theta, m):
    modes = cu.normal_modes(model, theta, n_modes=m)
    return np.array(modes.shapes), np.array(modes.eigenvalues)


@pytest.mark.parametrize("sparse", [False, True])
def test_derivatives_match_central_differences(kabe, monkeypatch, sparse):
    if sparse:  # the SuperLU path of large models, on the same small model
        monkeypatch.setattr(_derivatives, "DENSE_EIGEN_LIMIT", 0)
    model, theta, m = kabe.model, np.array(kabe.exact_theta), 4
    shapes, values = _modes(model, theta, m)
    dofs = np.array([0, 3, 5, 7])
    d_lambda, d_phi = eigen_derivatives(model, theta, shapes, values, dofs)
    assert d_lambda.shape == (m, 6) and d_phi.shape == (m, dofs.size, 6)
    for j in range(6):
        step = 1e-4 * theta[j]
        up, down = theta.copy(), theta.copy()
        up[j] += step
        down[j] -= step
        (s_up, v_up), (s_down, v_down) = _modes(model, up, m), _modes(model, down, m)
        expected = (v_up - v_down) / (2 * step)
        np.testing.assert_allclose(d_lambda[:, j], expected, rtol=1e-6, atol=1e-8 * abs(d_lambda).max())
        # central differences of the mass-normalized shapes (sign fixed by the largest entry)
        expected = (s_up - s_down)[dofs] / (2 * step)
        np.testing.assert_allclose(d_phi[:, :, j].T, expected, rtol=1e-5, atol=1e-7 * abs(d_phi).max())


def test_without_vectors_only_the_eigenvalue_derivatives(kabe):
    shapes, values = _modes(kabe.model, None, 2)
    d_lambda, d_phi = eigen_derivatives(kabe.model, kabe.model.nominal, shapes, values, vectors=False)
    assert d_phi is None
    # lambda is homogeneous of degree one in theta (K = sum theta_j K_j, no fixed part): sum_j theta_j dl/dtheta_j = l
    np.testing.assert_allclose(d_lambda @ np.array(kabe.model.nominal), values, rtol=1e-10)


def _solver(model, theta):
    return factorize(model.stiffness(theta)).solve


def test_modal_acceleration_is_exact_with_every_mode(kabe):
    theta = np.array(kabe.exact_theta)
    shapes, values = _modes(kabe.model, theta, 8)
    partners, dofs = np.array([0, 2, 4]), np.array([1, 3, 6])
    exact_l, exact_v = eigen_derivatives(kabe.model, theta, shapes[:, partners], values[partners], dofs)
    d_l, d_v = modal_acceleration_derivatives(kabe.model, shapes, values, partners, dofs, _solver(kabe.model, theta))
    np.testing.assert_allclose(d_l, exact_l, rtol=1e-10)
    np.testing.assert_allclose(d_v, exact_v, rtol=1e-7, atol=1e-9 * abs(exact_v).max())


def test_modal_acceleration_with_truncated_modes_is_exact_to_its_tolerance():
    """A 300-DOF chain, 30 computed modes, the lowest 4 differentiated: the iterated static correction sums the
    truncated modes' part, so the derivatives match the bordered solve's (two terms alone left 1e-3 of them)."""
    n = 300
    springs = [cu.Spring(("a", "b", "c")[(3 * i) // n], i, i + 1) for i in range(n - 1)] + [cu.Spring("d", 0)]
    model = cu.assemble(springs, np.ones(n), {"a": 1000.0, "b": 1200.0, "c": 900.0, "d": 500.0})
    theta = np.array(model.nominal)
    shapes, values = _modes(model, theta, 30)
    partners, dofs = np.arange(4), np.arange(0, n, 10)
    exact_l, exact_v = eigen_derivatives(model, theta, shapes[:, partners], values[partners], dofs)
    d_l, d_v = modal_acceleration_derivatives(model, shapes, values, partners, dofs, _solver(model, theta))
    np.testing.assert_allclose(d_l, exact_l, rtol=1e-10)
    np.testing.assert_allclose(d_v, exact_v, rtol=0, atol=1e-7 * abs(exact_v).max())
    # Summed to a loose tolerance, the series stops early and the derivatives are correspondingly less exact.
    _, loose = modal_acceleration_derivatives(model, shapes, values, partners, dofs, _solver(model, theta), rtol=0.5)
    assert 1e-7 < np.abs(loose - exact_v).max() / abs(exact_v).max() < 0.5


def test_a_mode_too_close_to_the_truncated_ones_takes_the_bordered_solve():
    """14 computed modes of the 300-DOF chain, the 14th differentiated (its eigenvalue 0.86 of the 15th): the
    series would need hundreds of terms; with theta given, that mode's derivatives come from the bordered solve.
    A repeated eigenvalue among the computed modes is refused, as the bordered solve refuses it."""
    n = 300
    springs = [cu.Spring(("a", "b", "c")[(3 * i) // n], i, i + 1) for i in range(n - 1)] + [cu.Spring("d", 0)]
    model = cu.assemble(springs, np.ones(n), {"a": 1000.0, "b": 1200.0, "c": 900.0, "d": 500.0})
    theta = np.array(model.nominal)
    shapes, values = _modes(model, theta, 14)
    partners, dofs = np.array([0, 1, 13]), np.arange(0, n, 15)
    _, exact_v = eigen_derivatives(model, theta, shapes[:, partners], values[partners], dofs)
    solve = _solver(model, theta)
    _, summed = modal_acceleration_derivatives(model, shapes, values, partners, dofs, solve)
    assert np.abs(summed[2] - exact_v[2]).max() > 1e-4 * abs(exact_v[2]).max()  # 40 terms are not enough
    _, d_v = modal_acceleration_derivatives(model, shapes, values, partners, dofs, solve, theta=theta)
    np.testing.assert_allclose(d_v, exact_v, rtol=0, atol=1e-8 * abs(exact_v).max())
    repeated = values.copy()
    repeated[1] = repeated[0]
    with pytest.raises(cu.ModelError, match="repeated"):
        modal_acceleration_derivatives(model, shapes, repeated, partners, dofs, solve)
