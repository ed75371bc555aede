"""The methods comparison behind `cvxupdate compare` and the end of `cvxupdate paper`."""

import numpy as np
import pytest

from cvxupdate.app import main
from cvxupdate.errors import DataError
from cvxupdate.paper.compare import compare_methods, format_comparison


@pytest.fixture(scope="module")
def runs():
    return {(run.data, run.method): run for run in compare_methods("kabe_8dof", repeats=1)}


def test_submatrix_method_is_consistent_and_kabe_baruch_are_not(runs):
    for (data, method), run in runs.items():
        if method.startswith("submatrix"):
            assert run.consistency_defect < 1e-9 and run.new_nonzeros == 0, data
    for data in ("simulated modes 1-2 (Table 4)", "Kabe's orthogonalized modes 1-2 (Table 4)"):
        assert runs[(data, "Kabe")].consistency_defect > 1e-3
        assert runs[(data, "Kabe")].new_nonzeros == 0
        assert runs[(data, "Baruch")].new_nonzeros == 40
        # The group methods are closer to the exact stiffness than the coefficient methods.
        assert runs[(data, "submatrix (Eq. 22)")].stiffness_error < runs[(data, "Kabe")].stiffness_error


def test_exact_modes_rows(runs):
    assert runs[("exact modes 1-2", "submatrix (Eq. 22)")].parameter_error < 1e-9
    assert runs[("exact modes 1-2", "sensitivity (LM)")].parameter_error < 1e-7
    assert runs[("exact modes 1-2", "White-Maytum")].result is None  # 2 eigenvalues, 4 groups
    # Table 6, all eight modes: White/Maytum stays about 6 % off with exact eigenvalues.
    assert 0.05 < runs[("exact modes 1-8", "White-Maytum")].parameter_error < 0.08


def test_format_and_cli(runs, capsys):
    text = format_comparison(tuple(runs.values()))
    assert "Berman-Nagy" in text and "not applicable" in text
    assert main(["compare", "--problem", "kabe_tam", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "kabe_tam" in out and "sensitivity (LM)" in out
    assert main(["compare", "--problem", "nope"]) == 2
    with pytest.raises(DataError, match="repeats"):
        compare_methods(repeats=0)
    assert np.isfinite(runs[("exact modes 1-8", "Kabe")].seconds)
