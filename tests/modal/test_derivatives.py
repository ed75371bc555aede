"""Eigenvalue and eigenvector derivatives (cvxupdate.modal._derivatives) against central differences."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.modal import _derivatives
from cvxupdate.modal._derivatives import eigen_derivatives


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
