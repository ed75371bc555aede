"""What `cvxupdate run` writes, and where: atomic outputs inside the problem's folder (issue 18, class 2).

The crash tests run the real command in a child process. Stopping it (SIGSTOP) at
a random instant shows the files exactly as a kill at that instant would leave
them (a killed process flushes nothing more; what is on disk stays), so one
child gives many seeded samples; the last sample is a real SIGKILL.
"""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.app import main, run_problem
from cvxupdate.app._runner import OUTPUTS
from cvxupdate.io._atomic import PARTIAL, replacing, write_atomic, write_together
from tests.problem_dir import write_problem

ROOT = Path(__file__).resolve().parents[2]
SEED = 20261218

#: The crash tests need POSIX signals (SIGSTOP, SIGKILL, SIGXFSZ), resource limits and symlinks.
posix_only = pytest.mark.skipif(os.name != "posix", reason="POSIX signals and resource limits")


def _environment() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in folder.iterdir() if not path.name.startswith(".")}


def _litter(folder: Path) -> list[str]:
    """Temporary files of an interrupted write: hidden, named after an output, marked partial."""
    hidden = [path.name for path in folder.iterdir() if path.name.startswith(".")]
    assert all(PARTIAL in name and name[1:].startswith(OUTPUTS) for name in hidden), hidden
    return hidden


def _two_problems(tmp_path: Path) -> tuple[Path, Path]:
    """Two problems whose results differ in every file (3 and 2 modes)."""
    first, _, _ = write_problem(tmp_path / "a", update='[update]\nmethod = "lstsq"\n')
    second, _, _ = write_problem(tmp_path / "b", update='[update]\nmethod = "lstsq"\n', n_modes=2)
    return first, second


# ---- where the results go ----


@pytest.mark.parametrize("folder", ["/tmp/elsewhere", "../..", "..", "sub/../..", ".", "C:/results", "\\\\host\\share"])
def test_a_problem_file_cannot_send_its_results_outside_its_folder(tmp_path, folder):
    toml, _, _ = write_problem(tmp_path / "problem")
    toml.write_text(toml.read_text() + f"[output]\ndir = {json.dumps(folder)}\n")
    with pytest.raises(cu.ProblemFileError, match=r"problem\.toml: \[output\] dir: .*(absolute|folder)"):
        cu.load_problem(toml)
    assert main(["check", str(toml)]) == 2


@posix_only
def test_a_symlink_out_of_the_folder_is_refused_and_out_writes_anywhere(tmp_path):
    toml, _, _ = write_problem(tmp_path / "problem", update='[update]\nmethod = "lstsq"\n')
    (tmp_path / "outside").mkdir()
    (toml.parent / "problem-results").symlink_to(tmp_path / "outside")
    with pytest.raises(cu.ProblemFileError, match=r"default output folder.*outside the problem's folder"):
        run_problem(toml, plots=False)
    assert list((tmp_path / "outside").iterdir()) == []
    run = run_problem(toml, tmp_path / "outside", plots=False)  # the command line's --out decides
    assert run.files["json"] == tmp_path / "outside" / "result.json"
    toml.write_text(toml.read_text() + '[output]\ndir = "deep/results"\n')
    assert run_problem(toml, plots=False).files["json"] == toml.parent / "deep" / "results" / "result.json"


def test_a_second_run_says_what_it_replaced_and_what_it_left(tmp_path, capsys):
    toml, _, _ = write_problem(tmp_path, update='[update]\nmethod = "lstsq"\n')
    assert main(["run", str(toml)]) == 0
    assert "replaced" not in capsys.readouterr().out
    assert main(["run", str(toml), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "replaced the previous run's report.md, result.json" in printed
    assert "left from an earlier run (not written by this one): frequencies.png, parameters.png, mac.png" in printed
    folder = tmp_path / "problem-results"
    outputs = json.loads((folder / "result.json").read_text())["outputs"]
    assert list(outputs) == ["report.md"]  # the files of its own run, with their SHA-256
    assert outputs["report.md"] == __import__("hashlib").sha256((folder / "report.md").read_bytes()).hexdigest()
    assert _litter(folder) == []


# ---- the atomic writer ----


def test_an_interrupted_write_leaves_the_previous_file(tmp_path):
    target = write_atomic(tmp_path / "result.json", "old\n")
    with pytest.raises(RuntimeError), replacing(target) as partial:
        partial.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]
    write_atomic(target, b"new\n")
    assert target.read_bytes() == b"new\n" and oct(target.stat().st_mode & 0o777) != oct(0o600)


def test_a_device_is_written_into_not_replaced(tmp_path):
    """``--out /dev/null`` and the like: a target that is a device is written into; renaming a temporary
    file onto it would put a regular file where the device was (as root, /dev/null itself)."""
    device = tmp_path / "null"
    try:
        os.mknod(device, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the null device's own numbers
    except (PermissionError, AttributeError):
        pytest.skip("making a device node needs root (CAP_MKNOD) on POSIX")
    write_atomic(device, b"a figure")
    with replacing(device) as partial:
        assert partial == device
        partial.write_bytes(b"a mode file")
    write_together({device: b"a set", tmp_path / "result.json": b"{}"})
    assert stat.S_ISCHR(device.stat().st_mode) and (tmp_path / "result.json").read_bytes() == b"{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null", "result.json"]  # no temporary file left


def test_the_mode_writers_are_atomic(tmp_path):
    pytest.importorskip("pyuff")
    data = cu.problems.kabe_8dof().exact_modes(2)
    labels = cu.io.DofLabels.grid(8, (1,))
    for write, name in ((cu.io.write_modes_csv, "modes.csv"), (cu.io.write_modes_uff, "modes.uff")):
        (tmp_path / name).write_text("previous")
        arguments = (data, labels)
        assert write(tmp_path / name, *arguments) == tmp_path / name
        read = cu.read_modes(tmp_path / name, n_dof=8, labels=labels).data
        np.testing.assert_allclose(read.frequencies_hz, data.frequencies_hz, rtol=1e-5)
        assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


# ---- crash safety of `cvxupdate run` ----

_CHILD = """
import itertools, os, sys
from cvxupdate.app import main
first, second, out = sys.argv[1:4]
sys.stdout = open(os.devnull, "w")
print("ready", file=sys.stderr, flush=True)
for k in itertools.count():
    main(["run", (first, second)[k % 2], "--out", out, "--no-plots"])
"""


def _assert_whole(folder: Path, references: tuple[dict[str, bytes], dict[str, bytes]]) -> tuple[bool, bool]:
    """Every output file is, byte for byte, the one of the first or of the second run: none is torn."""
    files = _snapshot(folder)
    assert set(files) == {"report.md", "result.json"}, sorted(files)
    sources = []
    for name, content in files.items():
        assert content in (references[0][name], references[1][name]), f"{name} is torn: {content[-80:]!r}"
        sources.append(content == references[1][name])
    return len(set(sources)) > 1, bool(_litter(folder))


@posix_only
def test_killing_the_run_at_random_instants_never_leaves_a_torn_file(tmp_path):
    first, second = _two_problems(tmp_path)
    out = tmp_path / "out"
    references = []
    for toml in (first, second):
        run_problem(toml, out, plots=False)
        references.append(_snapshot(out))
    assert references[0]["result.json"] != references[1]["result.json"]
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(first), str(second), str(out)],
        env=_environment(),
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stderr is not None and child.stderr.readline().strip() == "ready"
        rng = np.random.default_rng(SEED)
        for delay in rng.uniform(0.0, 0.02, size=100):
            time.sleep(delay)
            child.send_signal(signal.SIGSTOP)  # the files as a kill now would leave them
            _, status = os.waitpid(child.pid, os.WUNTRACED)  # the signal is asynchronous: wait until it stopped
            assert os.WIFSTOPPED(status)
            try:
                _assert_whole(out, (references[0], references[1]))
            finally:
                child.send_signal(signal.SIGCONT)
        time.sleep(float(rng.uniform(0.0, 0.05)))
        child.kill()  # and one real SIGKILL
        child.wait(timeout=30)
        assert child.returncode == -signal.SIGKILL
        _assert_whole(out, (references[0], references[1]))
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(timeout=30)
        if child.stderr is not None:
            child.stderr.close()
    run_problem(first, out, plots=False)  # a later run removes the litter of the killed one
    assert _litter(out) == [] and _snapshot(out) == references[0]


def _limited(limit: int):
    """preexec_fn: a file-size limit, with SIGXFSZ ignored, so that a write beyond it fails with EFBIG
    (Python ignores SIGXFSZ at start-up anyway; ``_DIE_ON_XFSZ`` restores it, and the child is killed mid-write)."""

    import resource  # POSIX only

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    return apply


_DIE_ON_XFSZ = """
import signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_DFL)
from cvxupdate.app import main
sys.exit(main(sys.argv[1:]))
"""


@posix_only
@pytest.mark.parametrize("die", [False, True], ids=["write-fails", "killed-by-SIGXFSZ"])
def test_a_file_size_limit_leaves_the_previous_results(tmp_path, die):
    first, second = _two_problems(tmp_path)
    out = tmp_path / "out"
    run_problem(first, out, plots=not die)  # result.json, report.md (and three PNGs)
    previous = _snapshot(out)
    assert len(previous) == (2 if die else 5) and all(len(content) < 60_000 for content in previous.values())
    limit = 2048  # report.md (about 1 KB) fits, result.json (about 4 KB) does not
    script = _DIE_ON_XFSZ if die else "from cvxupdate.app import main; raise SystemExit(main())"
    child = subprocess.run(
        [sys.executable, "-c", script, "run", str(second), "--out", str(out), "--no-plots"],
        env=_environment(),
        preexec_fn=_limited(limit),
        capture_output=True,
        text=True,
        timeout=120,
    )
    if die:
        assert child.returncode == -signal.SIGXFSZ, child.stderr
    else:
        assert child.returncode == 2, child.stderr
        assert "cannot write the results in" in child.stderr and "File too large" in child.stderr, child.stderr
        assert "Traceback" not in child.stderr
        assert _litter(out) == []  # the write failed: its temporary files are gone
    assert _snapshot(out) == previous  # every file as the first run wrote it
    run = run_problem(second, out, plots=False)  # no limit: the run completes
    assert json.loads(run.files["json"].read_text())["data"]["test_dofs"] == [1, 4, 5, 6, 7]
    assert _litter(out) == []


# ---- [update] options that only the data or the solver could judge: still named by file and key ----

UPDATE_ERRORS = [
    # (the [update] lines, the words the message names, caught by `check` (True) or only by `run`)
    ('lam = "bogus"', "lam", True),
    ("tol = -1", "tol", True),
    ('iterate = "yes"', "iterate", True),
    ('weights = "heavy"', "weights", True),
    ('psd = "maybe"', "psd", True),
    ('solver_options = {method = "bogus"}', "solver_options", True),
    ("solver_options = {gp = true}", "solver_options", True),
    ('solver_options = {direct_solve_method = "bogus"}', "solver_options", True),
    ("solver_options = {tol_gap_abs = -1.0}", "solver_options['tol_gap_abs']", True),
    ('reduction = {name = "irs", bogus = 1}', "reduction 'irs'", True),
    ('reduction = {name = "serep", n_modes = 100}', "n_modes", True),
    ("weights = [1.0, 2.0]", "weights", False),
]


@pytest.mark.parametrize("lines, named, by_check", UPDATE_ERRORS, ids=[e[0] for e in UPDATE_ERRORS])
def test_update_options_fail_naming_the_file_and_the_key(tmp_path, capsys, lines, named, by_check):
    """Issue 18, class 8: these passed `cvxupdate check`, and `run` failed naming neither file nor key
    (or with a KeyError / DGPError traceback from cvxpy)."""
    toml, _, _ = write_problem(tmp_path, update=f'[update]\nmethod = "cvxpy"\n{lines}\n')
    assert main(["check", str(toml)]) == (2 if by_check else 0)
    assert main(["run", str(toml), "--no-plots"]) == 2
    message = capsys.readouterr().err.strip().splitlines()[-1]
    assert message.startswith(f"cvxupdate: error: {toml}: ") and named in message, message
    assert not (tmp_path / "problem-results").exists()


def test_a_problem_file_takes_the_exact_path(tmp_path, capsys):
    """[update] reduction = "dynamic" runs the exact incomplete-DOF path (issue 15): Problem 2's theta exactly."""
    toml, _, _ = write_problem(tmp_path, update='[update]\nreduction = "dynamic"\nbounds = [0.0, "inf"]\n')
    assert main(["check", str(toml)]) == 0
    assert main(["run", str(toml), "--no-plots"]) == 0
    result = json.loads((tmp_path / "problem-results" / "result.json").read_text())
    theta = [group["theta"] for group in result["model"]["groups"]]
    np.testing.assert_allclose(theta, [50.0, 40.0, 60.0, 20.0, 30.0, 10.0], rtol=1e-9)
    # six groups, five test DOFs: the default elimination='auto' took the direct elimination, and says so
    assert (
        "method: dynamic-condensation, status: optimal, elimination: direct"
        in (tmp_path / "problem-results" / "report.md").read_text()
    )
    bad, _, _ = write_problem(tmp_path / "bad", update='[update]\nreduction = "dynamic"\nmethod = "cvxpy"\n')
    assert main(["check", str(bad)]) == 2
    assert "reduction='dynamic'" in capsys.readouterr().err
