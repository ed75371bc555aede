"""The Guyan reduction (Eq. 7-13): static condensation, the TAM, and its forms in build_system and update."""

import numpy as np
import pytest
import scipy.linalg

import cvxupdate as cu


def test_guyan_transform_is_static_condensation(tam):
    reduction = cu.guyan(tam.model, tam.test_dofs)
    K = tam.model.stiffness().toarray()
    a = tam.test_dofs
    d = np.setdiff1d(np.arange(8), a)
    T = reduction.transform
    np.testing.assert_array_equal(T[a], np.eye(5))
    np.testing.assert_allclose(T[d], -np.linalg.solve(K[np.ix_(d, d)], K[np.ix_(d, a)]))
    # Static condensation: K_R = K_aa - K_ad K_dd^-1 K_da.
    condensed = K[np.ix_(a, a)] - K[np.ix_(a, d)] @ np.linalg.solve(K[np.ix_(d, d)], K[np.ix_(d, a)])
    np.testing.assert_allclose(reduction.apply(tam.model.stiffness()), condensed, rtol=1e-12)
    # The TAM's lowest frequency is above the full model's (Rayleigh-Ritz).
    omega_tam = np.sqrt(scipy.linalg.eigvalsh(condensed, reduction.apply(tam.model.mass)))
    assert np.all(omega_tam >= cu.normal_modes(tam.model).omega[:5] - 1e-12)


def test_all_dofs_means_no_reduction(kabe):
    data = kabe.exact_modes(1)
    permuted = data.at_dofs([7, 6, 5, 4, 3, 2, 1, 0])
    a = cu.update(kabe.model, data)
    b = cu.update(kabe.model, permuted, reduction=None)
    assert b.system.reduction.kind == "none"
    np.testing.assert_allclose(a.theta, b.theta, rtol=1e-10)


def test_system_with_guyan_equals_explicit_reduced_submatrices(tam):
    """L_j = K_jR Phi_m with K_jR = T^T K_j T (Eq. 13, 15), whatever order it is computed in."""
    data = tam.exact_modes(2)
    system = cu.build_system(tam.model, data)
    reduction = system.reduction
    for j, group in enumerate(tam.model.groups):
        expected = (reduction.apply(group) @ data.shapes).ravel(order="F")
        np.testing.assert_allclose(system.matrix[:, j], expected, atol=1e-12)


def test_precomputed_reduction_and_callable(tam):
    data = tam.exact_modes(2)
    reduction = cu.guyan(tam.model, tam.test_dofs)
    a = cu.update(tam.model, data, reduction=reduction)
    b = cu.update(tam.model, data, reduction=lambda model, dofs: cu.guyan(model, dofs))
    c = cu.update(tam.model, data)
    np.testing.assert_array_equal(a.theta, c.theta)
    np.testing.assert_array_equal(b.theta, c.theta)
    other = cu.guyan(tam.model, [1, 4, 5, 6])
    with pytest.raises(cu.DataError, match="other test DOFs"):
        cu.update(tam.model, data, reduction=other)


def test_reduced_model_is_the_tam(tam):
    """Eq. (12)-(13): K_nR = K_aR + sum s_j K_jR, so the TAM is a ParameterizedModel on the test DOFs."""
    reduction = cu.guyan(tam.model, tam.test_dofs)
    tam_model = reduction.reduced_model(tam.model)
    assert tam_model.n_dof == 5 and tam_model.names == tam.model.names
    theta = np.array([45.0, 41.0, 55.0, 21.0, 33.0, 12.0])
    np.testing.assert_allclose(
        tam_model.stiffness(theta).toarray(), reduction.apply(tam.model.stiffness(theta)), atol=1e-12
    )
    np.testing.assert_allclose(tam_model.mass.toarray(), reduction.apply(tam.model.mass), atol=1e-15)
    # Fitting the TAM directly with modes on all of its DOFs is the same problem as fitting through the reduction.
    measured = tam.exact_modes(2)
    on_tam = cu.ModalData(measured.shapes, measured.eigenvalues)
    np.testing.assert_allclose(cu.update(tam_model, on_tam).theta, cu.update(tam.model, measured).theta, rtol=1e-10)
    with pytest.raises(cu.DataError, match="8 DOFs"):
        reduction.reduced_model(tam_model)
