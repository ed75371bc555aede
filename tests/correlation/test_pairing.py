"""cu.pair_modes: which analytical mode each measured one is."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import DataError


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
