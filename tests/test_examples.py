"""The example scripts: every one runs (small sizes, in a temporary folder), and prints what it promises."""

import subprocess
import sys

import pytest

from tests.helpers import EXAMPLES

#: Arguments that keep a script quick (a few seconds at most); a script not listed runs as it is.
QUICK = {"problem_files.py": ("frame_demo",)}
#: The optional package a script needs (with these arguments): skipped without it.
NEEDS = {"damage_localization.py": "matplotlib", "skfem_plate.py": "skfem"}
#: Scripts that a test of their own already runs (and checks what they print): not run again below.
COVERED = {
    "reproduce_paper.py": "test_reproduce_paper_example",
    "noisy_modes.py": "test_noisy_modes_is_seeded (twice, with the quick arguments)",
    "damage_localization.py": "tests/solvers/test_sign_and_l1.py::test_damage_localization_example_runs",
}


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


@pytest.mark.parametrize("script", sorted(path.name for path in EXAMPLES.glob("*.py") if path.name not in COVERED))
def test_every_example_runs(script, tmp_path):
    """Every other script in examples/, exit code 0, whatever it writes kept in a temporary folder."""
    if script in NEEDS:
        pytest.importorskip(NEEDS[script])
    run(script, *QUICK.get(script, ()), cwd=tmp_path)


def test_the_quick_arguments_name_existing_examples():
    assert set(QUICK) | set(NEEDS) | set(COVERED) <= {path.name for path in EXAMPLES.glob("*.py")}


def test_noisy_modes_crlb_study_runs(tmp_path):
    """The --crlb study of issue 16 at its smallest (3 trials, one configuration): every method, the bound."""
    out = run(
        "noisy_modes.py",
        *("--crlb", "--trials", "3", "--levels", "0.03", "--frequency-noises", "0.005", "--modes", "3", "--plot", ""),
        cwd=tmp_path,
    )
    assert "CRLB sd / exact, %:    0.6   10.4    1.4   16.8    2.5    3.6" in out
    methods = [line.split("|")[0].strip() for line in out.splitlines() if line.count("|") >= 5]
    assert [m for m in methods if m] == ["LS", "B", "Tik", "ML", "Sens"]
