"""Modal data, normal modes and the Guyan reduction (Eq. 7-13)."""

import numpy as np
import pytest
import scipy.linalg

import cvxupdate as cu


def test_from_hz_and_from_omega():
    shapes = np.ones((3, 2))
    by_hz = cu.ModalData.from_hz(shapes, [1.0, 2.0])
    by_omega = cu.ModalData.from_omega(shapes, 2 * np.pi * np.array([1.0, 2.0]))
    np.testing.assert_allclose(by_hz.eigenvalues, by_omega.eigenvalues)
    np.testing.assert_allclose(by_hz.frequencies_hz, [1.0, 2.0])
    np.testing.assert_allclose(by_hz.omega, 2 * np.pi * np.array([1.0, 2.0]))


def test_select_and_at_dofs(kabe):
    modes = kabe.exact_modes(3)
    picked = modes.select([2, 0])
    np.testing.assert_array_equal(picked.shapes, modes.shapes[:, [2, 0]])
    sub = modes.at_dofs([4, 1])
    np.testing.assert_array_equal(sub.shapes, modes.shapes[[4, 1]])
    np.testing.assert_array_equal(sub.dofs, [4, 1])
    with pytest.raises(cu.DataError, match="not in this data"):
        sub.at_dofs([0])
    with pytest.raises(cu.DataError):
        modes.select([7])


def test_normal_modes_are_mass_normalized_table_4(kabe):
    modes = cu.normal_modes(kabe.exact_model, n_modes=2)
    generalized = modes.shapes.T @ kabe.model.mass @ modes.shapes
    np.testing.assert_allclose(generalized, np.eye(2), atol=1e-12)
    # Table 4, exact model, modes 1 and 2 (sign of mode 2 as printed).
    printed = np.array(
        [
            [0.144, 0.054, 0.360, 0.606, 0.605, 0.362, 0.062, 0.505],
            [2.776, 0.915, 0.127, -0.088, 0.041, -0.124, -0.337, -0.506],
        ]
    ).T
    np.testing.assert_allclose(modes.shapes, printed, atol=0.0005 + 1e-9)


def test_table_4_analytical_modes(kabe):
    modes = cu.normal_modes(kabe.model, n_modes=2)
    printed = np.array(
        [
            [0.002, 0.001, 0.127, 0.696, 0.696, 0.127, 0.002, 0.107],
            [0.007, 0.004, 0.190, -0.681, 0.681, -0.190, -0.004, -0.192],
        ]
    ).T
    signs = np.sign(np.sum(modes.shapes * printed, axis=0))
    np.testing.assert_allclose(modes.shapes * signs, printed, atol=0.0005 + 1e-9)


def test_masses_agree_with_table_4(kabe):
    """NOTES: K phi = omega^2 M phi holds row by row for the exact Table 4 modes."""
    modes = cu.normal_modes(kabe.exact_model, n_modes=2)
    residual = kabe.exact_model.stiffness() @ modes.shapes - kabe.model.mass @ modes.shapes * modes.eigenvalues
    assert np.abs(residual).max() < 1e-9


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


def test_sparse_eigensolution_path_matches_dense():
    """Above DENSE_EIGEN_LIMIT DOFs, normal_modes uses shift-invert eigsh; it must agree with eigh."""
    from cvxupdate._defaults import DENSE_EIGEN_LIMIT
    from cvxupdate.elements import Spring, assemble

    n = DENSE_EIGEN_LIMIT + 100
    springs = [Spring("ground", 0)] + [Spring("chain", i, i + 1) for i in range(n - 1)]
    model = assemble(springs, masses=np.linspace(1.0, 2.0, n), nominal={"ground": 5.0, "chain": 1e4})
    sparse = cu.normal_modes(model, n_modes=3)
    # Reference by LAPACK's tridiagonal eigensolver: with the diagonal mass, M^-1/2 K M^-1/2 of a chain
    # is tridiagonal (the dense generalized eigh of 2100 DOFs took 10-17 s for the same numbers).
    scale = 1.0 / np.sqrt(model.mass.diagonal())
    symmetric = (model.stiffness().toarray() * scale[:, None]) * scale[None, :]
    assert np.count_nonzero(np.triu(symmetric, 2)) == 0  # tridiagonal
    dense_values, vectors = scipy.linalg.eigh_tridiagonal(
        np.diag(symmetric), np.diag(symmetric, 1), select="i", select_range=(0, 2)
    )
    dense_vectors = vectors * scale[:, None]
    np.testing.assert_allclose(sparse.eigenvalues, dense_values, rtol=1e-9)
    np.testing.assert_allclose(np.abs(sparse.shapes.T @ model.mass @ dense_vectors), np.eye(3), atol=1e-8)
    again = cu.normal_modes(model, n_modes=3)
    np.testing.assert_array_equal(sparse.shapes, again.shapes)  # reproducible
