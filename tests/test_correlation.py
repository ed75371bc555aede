"""Correlation tools: MAC, pairing, orthogonality, orthogonalization, frequency table."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import cvxupdate as cu
from cvxupdate.errors import DataError

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(settings.get_profile("pinned"), max_examples=40)
@given(arrays(np.float64, (6, 3), elements=finite), st.floats(-1e3, 1e3).filter(lambda c: abs(c) > 1e-3))
def test_mac_in_unit_interval_and_one_for_a_scaled_copy(phi, factor):
    phi = phi + np.eye(6, 3)  # no zero column
    values = cu.mac(phi, factor * phi)
    assert values.shape == (3, 3)
    assert np.all((values >= 0) & (values <= 1))
    assert np.allclose(np.diag(values), 1.0)


def test_mac_complex_modes_use_the_modulus():
    rng = np.random.default_rng(1)
    phi = rng.standard_normal((5, 2)) + 1j * rng.standard_normal((5, 2))
    values = cu.mac(phi, (2 - 3j) * phi)
    assert np.allclose(np.diag(values), 1.0)
    assert np.all(values <= 1)


def test_mac_is_two_dimensional_for_vectors_and_orthogonal_modes_give_zero():
    assert cu.mac([1.0, 0.0], [0.0, 2.0]).shape == (1, 1)
    assert cu.mac([1.0, 0.0], [0.0, 2.0])[0, 0] == 0.0


def test_mac_rejects_mismatched_rows_and_zero_modes():
    with pytest.raises(DataError, match="rows"):
        cu.mac(np.ones((3, 1)), np.ones((4, 1)))
    with pytest.raises(DataError, match="all zero"):
        cu.mac(np.zeros((3, 1)), np.ones((3, 1)))
    with pytest.raises(DataError, match="NaN"):
        cu.mac([np.nan, 1.0], [1.0, 1.0])


def test_mac_does_not_modify_its_inputs():
    phi = np.array([[1.0, 2.0], [3.0, 4.0]])
    before = phi.copy()
    cu.mac(phi, phi)
    assert np.array_equal(phi, before)


def test_pairing_recovers_a_shuffled_order(kabe):
    exact = kabe.exact_modes()
    order = [5, 2, 7, 0, 3, 1, 6, 4]
    pairing = cu.pair_modes(exact.select(order), exact)
    assert pairing.analytical.tolist() == order
    assert np.allclose(pairing.mac, 1.0)
    assert np.allclose(pairing.frequency_error, 0.0, atol=1e-8)
    assert pairing.warnings == ()


def test_pairing_at_test_dofs_against_a_model(tam):
    measured = tam.exact_modes(3)  # at the five test DOFs
    pairing = cu.pair_modes(measured, tam.exact_model)
    assert pairing.pairs.tolist() == [[0, 0], [1, 1], [2, 2]]
    assert np.allclose(pairing.mac, 1.0)


def test_pairing_reports_unpaired_and_doubly_claimed_modes(kabe):
    measured = cu.normal_modes(kabe.exact_model)
    analytical = cu.normal_modes(kabe.model)
    pairing = cu.pair_modes(measured, analytical)
    assert pairing.unpaired_measured  # the analytical model is far from the exact one
    assert any("no analytical partner" in text for text in pairing.warnings)
    assert any("ambiguous" in text for text in pairing.warnings)
    assert np.all(pairing.mac >= 0.7)
    with pytest.raises(DataError, match="threshold"):
        cu.pair_modes(measured, analytical, threshold=1.5)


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


def test_frequency_comparison_of_the_corrected_model(kabe):
    data = kabe.exact_modes(3)
    corrected = cu.update(kabe.model, data)
    table = cu.compare_frequencies(corrected.model, data)
    assert np.abs(table.error_percent).max() < 1e-8
    before = cu.compare_frequencies(kabe.model, data)
    assert np.abs(before.error_percent).max() > 10
    assert "error %" in table.format() and len(table.rows()) == 3


def test_a_zero_mode_is_named_without_blaming_mac():
    mass = np.eye(3)
    for call in (lambda: cu.mass_normalize(np.zeros((3, 1)), mass), lambda: cu.orthogonality(np.zeros((3, 1)), mass)):
        with pytest.raises(DataError, match="shapes column 0 is all zero") as caught:
            call()
        assert "MAC" not in str(caught.value)
