"""cu.mac: the modal assurance criterion, for real and complex modes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import cvxupdate as cu
from cvxupdate.errors import DataError
from tests.strategies import PINNED, finite


@settings(PINNED, max_examples=40)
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


@pytest.mark.parametrize("scale", [1e200, 1e-200, 1e300, 1e-300])
def test_mac_holds_over_the_whole_floating_point_range(scale):
    """Issue 18 class 11: shapes of 1e200 gave NaN (the products overflowed); MAC is scale-free."""
    phi = np.array([[1.0, 1.0], [2.0, -1.0], [0.5, 3.0]])
    expected = cu.mac(phi, phi)
    scaled = cu.mac(phi * scale, phi)
    assert np.all((scaled >= 0) & (scaled <= 1))
    np.testing.assert_allclose(scaled, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(cu.modal_scale_factor(phi * scale, phi), [scale, scale], rtol=1e-12)
