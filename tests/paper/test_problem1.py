"""Problem 1 (Kabe's 8-DOF system): Tables 1, 2, 6, 7, 8 and 9 to the printed digits.

Every table is checked on both solve paths: the paper's normal equations (Eq. 22)
and the cvxpy/Clarabel path (plus the orthogonal factorization).
"""

import numpy as np
import pytest

import cvxupdate as cu
from tests.helpers import assert_printed, coefficients
from tests.paper_values import (
    TABLE_1_ROWS,
    TABLE_2_ROWS,
    TABLE_6_ROWS,
    TABLE_7_COLUMNS,
    TABLE_7_ROWS,
    TABLE_8_ROWS,
    TABLE_9_ROWS,
    column,
)

METHODS = ["normal", "lstsq", "cvxpy"]
IMPERFECT = ["sim 1", "sim 2", "orth 1", "orth 2"]


def imperfect_data(kabe, label):
    kind, m = label.split()
    data = kabe.simulated if kind == "sim" else kabe.orthogonalized
    return data.select(list(range(int(m))))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n_modes", [1, 2, 3])
def test_tables_1_2_6_exact_modes(kabe, method, n_modes):
    res = cu.update(kabe.model, kabe.exact_modes(n_modes), method=method)
    locations = list(TABLE_1_ROWS)
    assert_printed(coefficients(res.stiffness, locations), column(TABLE_1_ROWS, 1), "Table 1 corrected")
    assert_printed(res.theta, column(TABLE_2_ROWS, 1), "Table 2 corrected")
    assert_printed(res.s, column(TABLE_6_ROWS, 0), "Table 6 present")


def test_tables_1_2_analytical_and_exact_columns(kabe):
    locations = list(TABLE_1_ROWS)
    assert_printed(coefficients(kabe.model.stiffness(), locations), column(TABLE_1_ROWS, 0), "analytical")
    assert_printed(coefficients(kabe.exact_model.stiffness(), locations), column(TABLE_1_ROWS, 2), "exact")
    assert_printed(kabe.model.nominal, column(TABLE_2_ROWS, 0), "Table 2 analytical")
    assert_printed(kabe.exact_theta, column(TABLE_2_ROWS, 2), "Table 2 exact")
    assert_printed(kabe.exact_theta - kabe.model.nominal, column(TABLE_6_ROWS, 1), "Table 6 exact")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("label", IMPERFECT)
def test_tables_7_8_9_imperfect_modes(kabe, method, label):
    res = cu.update(kabe.model, imperfect_data(kabe, label), method=method)
    k = TABLE_7_COLUMNS.index(label)
    assert_printed(coefficients(res.stiffness, list(TABLE_7_ROWS)), column(TABLE_7_ROWS, k), f"Table 7 {label}")
    assert_printed(res.theta, column(TABLE_8_ROWS, k), f"Table 8 {label}")
    assert_printed(res.s, column(TABLE_9_ROWS, IMPERFECT.index(label)), f"Table 9 {label}")


def test_table_7_analytical_and_exact_columns(kabe):
    locations = list(TABLE_7_ROWS)
    assert_printed(coefficients(kabe.model.stiffness(), locations), column(TABLE_7_ROWS, 0), "analytical")
    assert_printed(coefficients(kabe.exact_model.stiffness(), locations), column(TABLE_7_ROWS, 5), "exact")


def test_one_simulated_mode_gives_unrealizable_k6(kabe):
    """Table 8: the one-mode fit with simulated modes makes k6 negative (-2.5)."""
    res = cu.update(kabe.model, kabe.simulated.select([0]))
    assert res.theta[5] < 0
    assert np.all(np.delete(res.theta, 5) > 0)


def test_submatrix_method_keeps_consistency(kabe):
    """Table 1's consistency conditions hold for every corrected matrix, e.g. K11 = -K12 = k5."""
    for label in IMPERFECT:
        res = cu.update(kabe.model, imperfect_data(kabe, label))
        K = res.stiffness.toarray()
        k1, k2, k3, k4, k5, k6 = res.theta
        assert K[0, 0] == pytest.approx(-K[0, 1]) == pytest.approx(k5)
        assert K[1, 1] == pytest.approx(k1 + k2 + k5)
        assert K[3, 3] == pytest.approx(k3 + 2 * k4)
        assert K[7, 7] == pytest.approx(k5 + k6)
