"""Kabe's coefficient adjustment (Table 7's Kabe columns) and the consistency it breaks."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import DataError
from tests.helpers import coefficients
from tests.paper_values import half_unit

LOCATIONS = (
    (1, 1), (1, 2), (2, 2), (2, 3), (3, 3), (3, 5), (4, 4), (4, 5),
    (4, 6), (5, 5), (6, 6), (6, 7), (6, 8), (7, 7), (7, 8), (8, 8),
)  # fmt: skip

# Table 7, Kabe's method with Kabe's orthogonalized modes (Table 4), 1 and 2 modes.
TABLE_7_KABE = {
    1: "1.7 -2.1 1030.4 -10.1 1276.6 -198.6 1235.2 -178.6 -198.5 1239.3 1279.8 -10.0 -4.1 1002.1 -2.0 5.1",
    2: "1.5 -1.4 1010.9 -8.0 1091.0 -88.8 1098.1 -99.6 -99.6 1094.0 1113.5 -11.9 -3.1 1013.6 -2.4 4.4",
}

#: NOTES.md: the plain minimum-norm formulation reproduces Kabe's columns to about 2 %.
KABE_RTOL = 0.02

#: The one cell that does not: with two modes the 16 x 16 constraint system has a
#: singular value 2e-2 (and one zero), which turns the 3-digit rounding of Table 4's
#: shapes into -1.63 where Kabe (with his unrounded modes) printed -1.4.
KABE_DISAGREES = {(2, (1, 2)): (-1.4, -1.63)}


@pytest.mark.parametrize("n_modes", [1, 2])
def test_table_7_kabe_columns(kabe, n_modes):
    res = cu.methods.kabe(kabe.model, kabe.orthogonalized.select(list(range(n_modes))))
    computed = coefficients(res.stiffness, LOCATIONS)
    for location, value, text in zip(LOCATIONS, computed, TABLE_7_KABE[n_modes].split(), strict=True):
        printed = float(text)
        if (n_modes, location) in KABE_DISAGREES:
            paper, ours = KABE_DISAGREES[(n_modes, location)]
            assert printed == paper and abs(value - ours) < 0.01
            continue
        tolerance = max(KABE_RTOL * abs(printed), half_unit(text))
        assert abs(value - printed) <= tolerance, f"{location}: computed {value:.4g}, printed {text}"
    assert res.theta is None and res.s is None and res.model is None
    assert res.active_bounds.shape == (0,)


def test_kabe_keeps_connectivity_reproduces_one_mode_and_breaks_consistency(kabe):
    data = kabe.orthogonalized.select([0])
    res = cu.methods.kabe(kabe.model, data)
    analytical = kabe.model.stiffness().toarray()
    adjusted = res.stiffness.toarray()
    assert np.array_equal(adjusted != 0, analytical != 0)  # no new load path
    assert res.residual_norm < 1e-9  # K phi = lambda M phi holds
    # Table 1's consistency condition K_11 = -K_12 (= k5): Kabe 1.7 against 2.1.
    assert abs(adjusted[0, 0] + adjusted[0, 1]) > 0.3
    assert cu.consistency(kabe.model, res.stiffness).defect > 1e-3
    # The submatrix method keeps every consistency condition with the same data.
    present = cu.update(kabe.model, data).stiffness.toarray()
    assert present[0, 0] == pytest.approx(-present[0, 1], abs=1e-12)
    assert cu.consistency(kabe.model, present).consistent


def test_kabe_with_three_exact_modes_is_exact(kabe):
    """Kabe's method needs three modes to recover the exact stiffness (the paper's text)."""
    res = cu.methods.kabe(kabe.model, kabe.exact_modes(3))
    assert np.abs((res.stiffness - kabe.exact_model.stiffness()).toarray()).max() < 1e-6


def test_kabe_needs_every_dof(tam):
    with pytest.raises(DataError, match="every DOF"):
        cu.methods.kabe(tam.model, tam.exact_modes(2))
    with pytest.raises(DataError, match="ModalData"):
        cu.methods.kabe(tam.model, np.ones((8, 1)))


def test_consistency_check_rejects_a_matrix_of_the_wrong_size(kabe):
    with pytest.raises(cu.ModelError, match="shape"):
        cu.consistency(kabe.model, np.eye(3))


def test_kabe_returns_frozen_details(kabe):
    """Issue 18, class 3: details["gamma"] (sparse) was writable."""
    gamma = cu.methods.kabe(kabe.model, kabe.simulated.select([0])).details["gamma"]
    for array in (gamma.data, gamma.indices, gamma.indptr):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 99
