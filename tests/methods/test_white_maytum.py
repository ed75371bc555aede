"""White and Maytum's method and the strain energy distribution that guides it (Tables 5 and 6)."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import DataError, IdentifiabilityError, ModelError
from tests.helpers import assert_printed

# Table 5: fractional modal strain energy (%), analytical modes 1-8, groups K1..K6.
TABLE_5 = (
    "7.87 0.05 70.98 21.09 0.00 0.00",
    "10.93 0.07 41.98 47.01 0.01 0.00",
    "98.16 0.61 0.00 0.03 1.20 0.00",
    "99.20 0.60 0.01 0.06 0.01 0.12",
    "82.93 0.61 0.83 15.44 0.16 0.04",
    "78.67 0.57 1.84 18.77 0.13 0.03",
    "1.20 0.01 0.00 0.00 98.79 0.00",
    "0.29 0.00 0.00 0.04 33.14 66.53",
)

# Table 6, White/Maytum columns: s1..s6 with s2 left out ("-" printed; 0 here).
TABLE_6_WM = {
    (0, 1, 3, 6, 7): "-461.8 463.1 -164.6 -0.5 -2.0",
    (0, 1, 2, 3, 4, 5, 6, 7): "-453.7 372.3 -104.8 -0.5 -2.0",
}


def test_table_5_strain_energy_distribution(kabe):
    energy = cu.strain_energy_distribution(kabe.model)
    assert energy.shape == (8, 6)
    for mode, printed in enumerate(TABLE_5):
        assert_printed(energy[mode], printed.split(), f"Table 5 mode {mode + 1}")
    assert np.allclose(energy.sum(axis=1), 100.0)  # no fixed stiffness: the groups hold all of it


def test_strain_energy_of_another_theta_and_bad_theta(kabe):
    energy = cu.strain_energy_distribution(kabe.model, kabe.exact_theta, n_modes=3)
    assert energy.shape == (3, 6)
    assert np.allclose(energy.sum(axis=1), 100.0)
    with pytest.raises(ModelError, match="theta"):
        cu.strain_energy_distribution(kabe.model, [1.0, 2.0])


@pytest.mark.parametrize("modes", list(TABLE_6_WM))
def test_table_6_white_maytum_columns(kabe, modes):
    exact = kabe.exact_modes()
    modes = list(modes)
    res = cu.methods.white_maytum(kabe.model, exact.eigenvalues[modes], modes, exclude=["k2"])
    assert res.s[1] == 0.0
    assert_printed(np.delete(res.s, 1), TABLE_6_WM[tuple(modes)].split(), "Table 6 White/Maytum")
    assert res.method == "white-maytum" and res.active_bounds.tolist() == [0] * 6
    assert res.details["excluded"] == (1,)
    # The first-order fit is exact for the five-mode square system, not for the true model.
    assert np.abs(res.theta - kabe.exact_theta).max() > 30


def test_white_maytum_with_exact_eigenvalues_of_the_analytical_model_changes_nothing(kabe):
    analytical = cu.normal_modes(kabe.model)
    res = cu.methods.white_maytum(kabe.model, analytical, range(8))
    assert np.allclose(res.s, 0.0, atol=1e-9)


def test_white_maytum_rejects_bad_input(kabe):
    eigenvalues = kabe.exact_modes().eigenvalues
    with pytest.raises(DataError, match="one analytical mode per"):
        cu.methods.white_maytum(kabe.model, eigenvalues[:3], [0, 1])
    with pytest.raises(IdentifiabilityError, match="cannot determine"):
        cu.methods.white_maytum(kabe.model, eigenvalues[:2], [0, 1])
    with pytest.raises(ModelError, match="no group named"):
        cu.methods.white_maytum(kabe.model, eigenvalues, range(8), exclude=["k9"])
    with pytest.raises(DataError, match="out of range"):
        cu.methods.white_maytum(kabe.model, eigenvalues[:1], [8])


def test_white_maytum_returns_frozen_details(kabe):
    """Issue 18, class 3: the arrays of details were writable; the caller's modes are not frozen."""
    modes = np.arange(6)
    res = cu.methods.white_maytum(kabe.model, kabe.exact_modes().eigenvalues[:6], modes)
    for key in ("sensitivity", "analytical_eigenvalues", "modes"):
        with pytest.raises(ValueError, match="read-only"):
            res.details[key].flat[0] = 99
    modes[0] = 0  # still the caller's own, writable array
