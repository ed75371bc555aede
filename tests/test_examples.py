"""The example scripts run and print what they promise (small trial counts)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(script, *args, cwd=None):
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, timeout=300, cwd=cwd
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_reproduce_paper_example():
    out = run("reproduce_paper.py")
    assert "Agreement with the paper" in out
    assert "k6 with theta >= 0: 0.000" in out


def test_noisy_modes_example(tmp_path):
    pytest.importorskip("matplotlib")
    figure = tmp_path / "noisy.png"
    out = run("noisy_modes.py", "--trials", "8", "--levels", "0.01", "0.1", "--modes", "1", "2", "--plot", str(figure))
    lines = [line for line in out.splitlines() if line.strip().endswith("%")]
    assert len(lines) == 4  # 2 levels x 2 mode counts
    for line in lines:
        assert line.split()[-1] == "100.0%"  # bounded results are always realizable
    assert figure.stat().st_size > 10_000


def test_noisy_modes_is_seeded(tmp_path):
    args = ("--trials", "5", "--levels", "0.03", "--modes", "1", "--plot", "")  # the table only: no figure
    first = run("noisy_modes.py", *args, cwd=tmp_path).splitlines()
    second = run("noisy_modes.py", *args, cwd=tmp_path).splitlines()
    assert first[:3] == second[:3] and len(first) >= 3
    assert not list(tmp_path.iterdir())  # --plot '' saves nothing
