"""Problem 2 (the Guyan test-analysis model): Tables 10 and 11.

NOTES on the paper: recomputing from the stated inputs (masses, exact and
analytical springs, test DOFs 2, 5, 6, 7, 8, Guyan from the analytical
stiffness) reproduces the exact and corrupted full-model frequencies and the
exact Guyan frequencies of Table 11 to every printed digit. It does not
reproduce the paper's "corrupted, Guyan" column (7.593 printed, 7.580
recomputed for mode 2), and with it the adjusted columns of Tables 10 and 11
differ by up to about 3 % (coefficients) and 1 % (frequencies). The paper must
have used slightly different inputs or rounding; we hold those tolerances and do
not tune anything to hit the printed digits.
"""

import numpy as np
import pytest
import scipy.linalg

import cvxupdate as cu
from tests.helpers import assert_printed, coefficients
from tests.paper_values import TABLE_10_ROWS, TABLE_11_ROWS, column

MODE_SETS = {"modes 1,2": [0, 1], "modes 2,3": [1, 2], "modes 1,2,3": [0, 1, 2]}
TABLE_10_RTOL = 0.03
TABLE_11_RTOL = 0.01


def assert_relative(computed, printed, rtol, label):
    for k, (value, text) in enumerate(zip(computed, printed, strict=True)):
        assert abs(value - float(text)) <= rtol * abs(float(text)), (
            f"{label}[{k}]: computed {value:.5g}, printed {text}, beyond {rtol:.0%}"
        )


def tam_omega(stiffness, reduction, mass):
    return np.sqrt(scipy.linalg.eigvalsh(reduction.apply(stiffness), reduction.apply(mass)))


@pytest.fixture(scope="module")
def fits(tam):
    measured = tam.exact_modes(3)
    return {
        (label, method): cu.update(tam.model, measured.select(modes), method=method)
        for label, modes in MODE_SETS.items()
        for method in ("normal", "cvxpy")
    }


def test_table_10_inputs_to_printed_digits(tam):
    locations = list(TABLE_10_ROWS)
    assert_printed(coefficients(tam.model.stiffness(), locations), column(TABLE_10_ROWS, 0), "analytical")
    assert_printed(coefficients(tam.exact_model.stiffness(), locations), column(TABLE_10_ROWS, 4), "exact")


@pytest.mark.parametrize("method", ["normal", "cvxpy"])
@pytest.mark.parametrize("label", list(MODE_SETS))
def test_table_10_corrected_within_3_percent(tam, fits, label, method):
    res = fits[(label, method)]
    k = list(MODE_SETS).index(label) + 1
    computed = coefficients(res.stiffness, list(TABLE_10_ROWS))
    assert_relative(computed, column(TABLE_10_ROWS, k), TABLE_10_RTOL, f"Table 10 {label}")


def test_table_11_reference_columns_to_printed_digits(tam):
    dofs = tam.test_dofs
    assert_printed(cu.normal_modes(tam.exact_model).omega, column(TABLE_11_ROWS, 0), "exact, full")
    exact_guyan = cu.guyan(tam.exact_model, dofs)
    omega = tam_omega(tam.exact_model.stiffness(), exact_guyan, tam.model.mass)
    assert_printed(omega, column(TABLE_11_ROWS, 1), "exact, Guyan")
    assert_printed(cu.normal_modes(tam.model).omega, column(TABLE_11_ROWS, 2), "corrupted, full")


def test_table_11_corrupted_guyan_disagrees_with_print(tam):
    """The one reference column we cannot reproduce: within 1 %, but not to the printed digits."""
    omega = tam_omega(tam.model.stiffness(), cu.guyan(tam.model, tam.test_dofs), tam.model.mass)
    printed = column(TABLE_11_ROWS, 3)
    assert_relative(omega, printed, TABLE_11_RTOL, "corrupted, Guyan")
    assert abs(omega[1] - 7.593) > 0.01  # recomputed 7.580: the paper's TAM came from other inputs


@pytest.mark.parametrize("method", ["normal", "cvxpy"])
@pytest.mark.parametrize("label", list(MODE_SETS))
def test_table_11_adjusted_within_1_percent(tam, fits, label, method):
    res = fits[(label, method)]
    k = list(MODE_SETS).index(label)
    reduction = cu.guyan(tam.model, tam.test_dofs)
    assert_relative(
        tam_omega(res.stiffness, reduction, tam.model.mass),
        column(TABLE_11_ROWS, 4 + k),
        TABLE_11_RTOL,
        "TAM",
    )
    assert_relative(cu.normal_modes(res.model).omega, column(TABLE_11_ROWS, 7 + k), TABLE_11_RTOL, "FE")


def test_tam_fit_reproduces_measured_modes_on_the_tam(tam, fits):
    """The corrected TAM nearly reproduces the measured eigenvalues it was fitted to (Eq. 12).

    Not exactly: the measured modes are the full model's, which no Guyan TAM of this
    structure reproduces (Table 11 shows TAM errors of up to 0.6 % at modes 1-3),
    so the least-squares fit leaves a residual; 0.5 % holds for the fitted modes.
    """
    res = fits[("modes 1,2", "normal")]
    reduction = cu.guyan(tam.model, tam.test_dofs)
    omega = tam_omega(res.stiffness, reduction, tam.model.mass)
    measured = tam.exact_modes(2).omega
    np.testing.assert_allclose(omega[:2], measured, rtol=5e-3)
