"""The figures: made without pyplot (Agg), with the data they claim to show."""

import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from cvxupdate.app import plots
from tests.helpers import ROOT

PNG = b"\x89PNG\r\n\x1a\n"


def test_no_matplotlib_at_import_and_no_pyplot_ever():
    code = (
        "import sys, cvxupdate, cvxupdate.app.plots as p\n"
        "print('matplotlib' in sys.modules)\n"
        "p.save(p.plot_frequencies([1.0], [1.1], [1.0]), sys.argv[1])\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    import subprocess

    root = ROOT
    out = subprocess.run([sys.executable, "-c", code, "/dev/null"], capture_output=True, text=True, cwd=root,
                         env={"PYTHONPATH": str(root), "PATH": ""}, check=True)  # fmt: skip
    assert out.stdout.split() == ["False", "False"]


def test_frequency_bars_are_the_errors_in_percent(tmp_path):
    figure = plots.plot_frequencies([10.0, 20.0], [11.0, 19.0], [10.1, 20.0])
    (ax,) = figure.axes
    heights = [round(p.get_height(), 9) for p in ax.patches]
    assert heights == [10.0, -5.0, 1.0, 0.0]
    assert plots.save(figure, tmp_path / "f.png").read_bytes()[:8] == PNG


def test_mac_heat_maps_before_and_after(tmp_path):
    before = np.array([[0.9, 0.2], [0.1, 0.7]])
    after = np.array([[1.0, 0.0], [0.0, 0.99]])
    figure = plots.plot_mac(before, after)
    images = [ax.images[0].get_array() for ax in figure.axes if ax.images]
    assert len(images) == 2 and np.array_equal(images[0], before) and np.array_equal(images[1], after)
    texts = [t.get_text() for t in figure.axes[0].texts]
    assert texts == ["0.90", "0.20", "0.10", "0.70"]
    assert plots.save(figure, tmp_path / "mac.png").read_bytes()[:8] == PNG


def test_parameter_changes_mark_bounds_and_active_groups(tmp_path):
    figure = plots.plot_parameters(["a", "b"], [10.0, 4.0], [12.0, 0.0], lower=[0.0, 0.0], upper=np.inf, active=[0, -1])
    ax = figure.axes[0]
    assert [round(p.get_height(), 9) for p in ax.patches] == [20.0, -100.0]
    assert ax.patches[1].get_facecolor() != ax.patches[0].get_facecolor()  # on its bound: red
    (lower,) = [c for c in ax.collections]
    assert np.allclose(lower.get_offsets()[:, 1], [-100.0, -100.0])
    assert "on a bound" in ax.get_title()
    assert plots.save(figure, tmp_path / "p.png").read_bytes()[:8] == PNG


def test_trials_and_l_curve(tmp_path):
    figure = plots.plot_trials([1, 3, 10], {"normal": [5, 9, 30], "cvxpy": [4, 7, 20]})
    lines = figure.axes[0].get_lines()
    assert [line.get_label() for line in lines] == ["normal", "cvxpy"]
    assert np.array_equal(lines[1].get_ydata(), [4, 7, 20])
    weights = np.logspace(-4, 1, 12)
    curve = plots.plot_regularization(weights, 1 + weights, 1 / (1 + weights), chosen=1e-2)
    assert curve.axes[0].get_xscale() == "log"
    assert plots.save(curve, tmp_path / "l.png").read_bytes()[:8] == PNG
