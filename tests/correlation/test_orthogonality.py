"""Mass orthogonality, orthogonalization (Eq. 25) and mass normalization."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import DataError


def test_orthogonality_of_exact_modes_and_of_kabe_simulated_modes(kabe):
    exact = cu.orthogonality(kabe.exact_modes(), kabe.model.mass)
    assert np.allclose(exact.generalized_mass, np.eye(8), atol=1e-10)
    assert exact.max_off_diagonal < 1e-10
    simulated = cu.orthogonality(kabe.simulated, kabe.model.mass)
    # Kabe built the simulated modes to pass the 0.1 orthogonality check.
    assert 0.01 < simulated.max_off_diagonal <= 0.1
    assert simulated.acceptable
    assert not cu.orthogonality(kabe.simulated, kabe.model.mass, limit=0.01).acceptable


@pytest.mark.parametrize("method", ["symmetric", "baruch", "gram-schmidt"])
def test_orthogonalized_modes_are_mass_orthonormal(kabe, method):
    phi = cu.orthogonalize(kabe.simulated, kabe.model.mass, method=method)
    assert np.allclose(phi.T @ kabe.model.mass @ phi, np.eye(2), atol=1e-12)
    assert np.all(np.diag(cu.mac(phi, kabe.simulated.shapes)) > 0.99)


def test_baruch_optimum_is_eq25_and_closer_than_gram_schmidt(kabe):
    """Baruch and Bar-Itzhack's optimal weighted set equals Eq. (25) and beats Gram-Schmidt."""
    mass = kabe.model.mass
    shapes = np.array(kabe.simulated.shapes)
    symmetric = cu.orthogonalize(shapes, mass, "symmetric")
    baruch = cu.orthogonalize(shapes, mass, "baruch")
    schmidt = cu.orthogonalize(shapes, mass, "gram-schmidt")
    assert np.allclose(symmetric, baruch, atol=1e-12)
    root = np.sqrt(mass.diagonal())[:, None]

    def distance(phi):
        return np.linalg.norm(root * (phi - shapes))

    assert distance(baruch) < distance(schmidt)


def test_eq25_does_not_give_kabe_orthogonalized_column(kabe):
    """Table 4's orthogonalized modes were made by another procedure than Eq. (25) (NOTES.md)."""
    phi = cu.orthogonalize(kabe.simulated, kabe.model.mass)
    assert np.abs(phi - kabe.orthogonalized.shapes).max() > 0.01  # (7, mode 1): 0.105 against 0.076


def test_orthogonalize_rejects_dependent_modes_and_unknown_method(kabe):
    shapes = np.array(kabe.simulated.shapes)
    with pytest.raises(DataError, match="linearly dependent"):
        cu.orthogonalize(np.column_stack([shapes[:, 0], 2 * shapes[:, 0]]), kabe.model.mass)
    with pytest.raises(DataError, match="unknown orthogonalization"):
        cu.orthogonalize(shapes, kabe.model.mass, method="qr")
    with pytest.raises(DataError, match="rows"):
        cu.orthogonalize(shapes[:5], kabe.model.mass)


def test_mass_normalize_and_modal_scale_factor(kabe):
    shapes = 3.0 * np.array(kabe.exact_modes(2).shapes)
    unit = cu.mass_normalize(shapes, kabe.model.mass)
    assert np.allclose(np.einsum("ij,ij->j", unit, kabe.model.mass @ unit), 1.0)
    assert np.allclose(unit, kabe.exact_modes(2).shapes)
    assert np.allclose(cu.modal_scale_factor(unit, -2.0 * unit), -0.5)


def test_a_zero_mode_is_named_without_blaming_mac():
    mass = np.eye(3)
    for call in (lambda: cu.mass_normalize(np.zeros((3, 1)), mass), lambda: cu.orthogonality(np.zeros((3, 1)), mass)):
        with pytest.raises(DataError, match="shapes column 0 is all zero") as caught:
            call()
        assert "MAC" not in str(caught.value)
