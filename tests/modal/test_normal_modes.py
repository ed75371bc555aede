"""Normal modes of the model: mass-normalized (Table 4), on the dense and the sparse eigensolver paths."""

import numpy as np
import scipy.linalg

import cvxupdate as cu
from cvxupdate.modal._normal_modes import _sign_convention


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


def test_a_mode_with_equal_and_opposite_peaks_is_signed_by_the_first_of_them():
    # A symmetric truss's modes have tied peaks; argmax told them apart by round-off alone, so the sign (and a
    # noise realization added to the modes) changed between two CPUs' BLAS kernels.
    truss = cu.problems.space_truss(10, 2, 6)
    modes = cu.normal_modes(truss, n_modes=6)
    magnitude = np.abs(modes.shapes)
    tied = magnitude >= (1 - 1e-6) * magnitude.max(axis=0)
    assert (tied.sum(axis=0) > 1).any()  # the case this convention is for
    first = np.argmax(tied, axis=0)
    assert (modes.shapes[first, np.arange(6)] > 0).all()
    # Round-off in the peaks does not flip a sign: the same modes with their peaks nudged by 1e-12.
    nudged = modes.shapes.copy()
    last = magnitude.shape[0] - 1 - np.argmax(tied[::-1], axis=0)
    nudged[last, np.arange(6)] *= 1 + 1e-12
    np.testing.assert_array_equal(_sign_convention(nudged), np.ones(6))
