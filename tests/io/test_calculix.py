"""CalculiX matrix storage (.sti/.mas/.dof) on files written by ccx, and the truss example end to end."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import cvxupdate as cu
from cvxupdate.errors import ModelError
from cvxupdate.io import FEMatrices, groups_from_differences, load_problem, read_calculix, read_export, read_matrix

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "calculix_truss"
EXPORT = EXAMPLE / "export"
SETS = ("chords", "verticals", "diagonals")
#: The spring constants (EA/L, N/m) of the deck examples/calculix_truss/truss.inp.
THETA0 = {"chords": 4.2e8, "verticals": 2.8e8, "diagonals": 2.1e8}
#: The factors of the "real" truss (examples/calculix_truss/regenerate.py, TRUTH).
TRUTH = {"chords": 0.90, "verticals": 1.0, "diagonals": 1.15}


def ccx_eigenvalues(path: Path) -> np.ndarray:
    """The EIGENVALUE column of the table CalculiX prints in a .dat file (7 significant digits)."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if "E I G E N V A L U E   O U T P U T" in line)
    values = []
    for line in lines[start + 1 :]:
        cells = line.split()
        if values and not cells:
            break
        if len(cells) == 5 and cells[0].isdigit():
            values.append(float(cells[1]))
    return np.array(values)


def nominal_model():
    nominal = read_calculix(EXPORT / "nominal")
    scaled = {name: read_calculix(EXPORT / name, mass=False) for name in SETS}
    return nominal, groups_from_differences(nominal, scaled, 2.0, theta0=THETA0)


def test_read_matches_calculix_own_eigenvalues():
    export = read_calculix(EXPORT / "nominal.sti")
    assert isinstance(export, FEMatrices) and export.stiffness.shape == (25, 25)
    # 14 nodes x (x, y) minus node 1 (pinned) and 7:y (roller): CalculiX removes constrained DOFs.
    assert len(export.labels) == 25 and export.labels.find(1, 1) is None and export.labels.find(7, 2) is None
    assert export.labels.find(7, 1) is not None and set(export.labels.components.tolist()) == {1, 2}
    assert abs(export.stiffness - export.stiffness.T).max() == 0  # the upper triangle mirrored
    computed = scipy.linalg.eigh(export.stiffness.toarray(), export.mass.toarray(), eigvals_only=True)
    printed = ccx_eigenvalues(EXPORT / "frequency.dat")  # ccx *FREQUENCY on the same deck
    assert printed.size == 5
    np.testing.assert_allclose(computed[:5], printed, rtol=1e-6)  # 7 printed digits


def test_differencing_reassembles_the_export_and_predicts_another_run():
    nominal, built = nominal_model()
    model = built.model
    assert model.names == SETS and built.no_effect == ()
    k = nominal.stiffness
    assert abs(model.stiffness() - k).max() <= 1e-12 * abs(k).max()  # the assembled total
    # The unit chord matrix at 2:x: the two chords along x meet there (EA/L = 1 each).
    assert model.groups[0].toarray()[nominal.labels.find(2, 1), nominal.labels.find(2, 1)] == pytest.approx(2.0)
    # A third CalculiX run, the "real" truss with other constants, is K(theta) of the built model.
    truth = read_calculix(EXPORT / "truth")
    theta = [THETA0[n] * TRUTH[n] for n in SETS]
    assert abs(model.stiffness(theta) - truth.stiffness).max() <= 1e-12 * abs(truth.stiffness).max()


def test_differencing_checks():
    nominal = read_calculix(EXPORT / "nominal")
    chords = read_calculix(EXPORT / "chords", mass=False)
    built = groups_from_differences(nominal, {"chords": chords, "none": nominal}, 2.0)
    assert built.no_effect == ("none",) and built.model.names == ("chords",)
    assert np.allclose(built.model.nominal, 1.0)  # theta is the factor on the nominal constant
    with pytest.raises(ModelError, match="scale must be a finite number other than 1"):
        groups_from_differences(nominal, {"chords": chords}, 1.0)
    with pytest.raises(ModelError, match="every set has no effect"):
        groups_from_differences(nominal, {"none": nominal}, 2.0)
    # A run with the set's constant halved, declared as doubled: -K_j is not positive semidefinite.
    negative = FEMatrices(2 * nominal.stiffness - chords.stiffness, None, nominal.labels, "halved")
    with pytest.raises(ModelError, match=r"group 'chords' \(halved, scale 2\): .*not positive semidefinite"):
        groups_from_differences(nominal, {"chords": negative}, 2.0)
    reordered = read_calculix(EXPORT / "chords", mass=False)
    labels = cu.DofLabels(reordered.labels.nodes[::-1], reordered.labels.components[::-1])
    with pytest.raises(ModelError, match=r"group 'x' .* DOF labels differ from the nominal export's: DOF 0 is"):
        groups_from_differences(nominal, {"x": FEMatrices(chords.stiffness, None, labels, "rev")}, 2.0)


def test_errors_name_the_file_and_line(tmp_path):
    for suffix in (".sti", ".mas", ".dof"):
        shutil.copy(EXPORT / f"nominal{suffix}", tmp_path / f"job{suffix}")
    lines = (tmp_path / "job.sti").read_text().splitlines()
    lines[3] = "4 four 1.0"
    (tmp_path / "job.sti").write_text("\n".join(lines) + "\n")
    with pytest.raises(ModelError, match=r"job.sti: line 4: '4 four 1.0' is not 'row column value'"):
        read_calculix(tmp_path / "job")
    (tmp_path / "job.sti").write_text("1 26 1.0\n")
    with pytest.raises(ModelError, match=r"job.sti: line 1: row or column outside 1..25"):
        read_calculix(tmp_path / "job")
    (tmp_path / "job.dof").write_text("2.1\n2\n")
    with pytest.raises(ModelError, match=r"job.dof: line 2: '2' is not node.direction"):
        read_calculix(tmp_path / "job")
    with pytest.raises(ModelError, match=r"absent.dof: cannot read the CalculiX file"):
        read_calculix(tmp_path / "absent")


def test_read_matrix_and_read_export_take_calculix_files():
    k = read_matrix(EXPORT / "nominal.sti")
    m = read_matrix(EXPORT / "nominal.mas")
    assert k.shape == m.shape == (25, 25) and m.sum() == pytest.approx(50.0 * 25)  # 50 kg per free DOF
    assert abs(read_matrix(f"{EXPORT / 'nominal.sti'}#mass") - m).max() == 0
    export = read_export(EXPORT / "nominal", "calculix")
    assert isinstance(export, FEMatrices) and export.mass is not None


def test_problem_file_with_exports_loads_and_runs(tmp_path):
    problem = load_problem(EXAMPLE / "problem.toml")
    assert problem.model.names == SETS and problem.labels is not None
    assert problem.data.n_modes == 4 and problem.labels.name(int(problem.data.dofs[0])) == "2:2"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-m", "cvxupdate", "run", str(EXAMPLE / "problem.toml"), "--out", str(tmp_path)],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "result.json").read_text())
    # The truss's chords are 10 % softer and its diagonals 15 % stiffer (TRUTH); the survey has 0.2 % noise.
    factors = {name: result["theta"][name] / THETA0[name] for name in SETS}
    assert factors["chords"] == pytest.approx(0.90, abs=0.02)
    assert factors["verticals"] == pytest.approx(1.0, abs=0.03)
    assert factors["diagonals"] == pytest.approx(1.15, abs=0.05)
    rebuilt = cu.rebuild_model(tmp_path / "result.json")
    assert np.allclose(rebuilt.nominal, list(result["theta"].values()))
    assert abs(rebuilt.groups[0] - problem.model.groups[0]).max() == 0


def test_the_committed_survey_is_what_survey_py_writes(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, str(EXAMPLE / "survey.py"), str(tmp_path / "modes.uff")],
                          capture_output=True, text=True, env=env, check=False)  # fmt: skip
    assert done.returncode == 0, done.stderr
    labels = read_calculix(EXPORT / "truth").labels
    fresh = cu.read_modes(tmp_path / "modes.uff", n_dof=25, labels=labels)
    committed = cu.read_modes(EXAMPLE / "modes.uff", n_dof=25, labels=labels)
    assert np.array_equal(fresh.data.dofs, committed.data.dofs) and fresh.data.shapes.shape == (14, 4)
    assert np.array_equal(fresh.data.shapes, committed.data.shapes)
    assert np.allclose(fresh.data.eigenvalues, committed.data.eigenvalues, rtol=1e-5)  # UFF: 6 digits


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (ccx) is not installed: apt-get install calculix-ccx")
def test_committed_exports_match_a_fresh_ccx_run():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, str(EXAMPLE / "regenerate.py"), "--check"], capture_output=True,
                          text=True, env=env, check=False, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert "match a fresh ccx run" in done.stdout
