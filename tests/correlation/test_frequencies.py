"""cu.compare_frequencies: the frequency table of a model against measured modes."""

import numpy as np

import cvxupdate as cu


def test_frequency_comparison_of_the_corrected_model(kabe):
    data = kabe.exact_modes(3)
    corrected = cu.update(kabe.model, data)
    table = cu.compare_frequencies(corrected.model, data)
    assert np.abs(table.error_percent).max() < 1e-8
    before = cu.compare_frequencies(kabe.model, data)
    assert np.abs(before.error_percent).max() > 10
    assert "error %" in table.format() and len(table.rows()) == 3
