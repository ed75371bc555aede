"""ModalData: its constructors from Hz and rad/s, selecting modes and DOFs."""

import numpy as np
import pytest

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
