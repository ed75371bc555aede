"""Regenerate the CalculiX exports of ``truss.inp`` (needs ``ccx``: ``apt-get install calculix-ccx``).

Runs CalculiX five times in a temporary folder and copies what it writes into ``export/``:

- ``nominal.sti``, ``nominal.mas``, ``nominal.dof``: the deck as it is, ``*FREQUENCY,
  SOLVER=MATRIXSTORAGE`` (stiffness and mass, upper triangle, constrained DOFs removed,
  and the ``node.direction`` of every row);
- ``<set>.sti``, ``<set>.dof`` for each element set (chords, verticals, diagonals): the
  same deck with that set's spring constant multiplied by ``SCALE``, for the per-group
  stiffness by differencing (``cvxupdate.io.groups_from_differences``);
- ``truth.sti``, ``truth.mas``, ``truth.dof``: the "real" truss of the worked example
  (``TRUTH``: chords 10 % softer, diagonals 15 % stiffer), whose modes ``survey.py``
  turns into the measured UFF file;
- ``frequency.dat``: the deck with an ordinary ``*FREQUENCY`` step, CalculiX's own
  eigenvalues of the nominal model (the second route the tests check the reader against).

    python examples/calculix_truss/regenerate.py [--check]

With ``--check`` nothing is copied: the fresh matrices are compared with the committed
ones (used by tests/io/test_calculix.py where ``ccx`` exists).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from cvxupdate.io import read_calculix

HERE = Path(__file__).resolve().parent
DECK = HERE / "truss.inp"
EXPORT = HERE / "export"
#: The factor each element set's spring constant is multiplied by in its own run.
SCALE = 2.0
SETS = ("CHORDS", "VERTICALS", "DIAGONALS")
#: The factors of the "real" truss, whose modes are the worked example's measurements.
TRUTH = {"CHORDS": 0.90, "VERTICALS": 1.0, "DIAGONALS": 1.15}
N_MODES = 5


def scaled(deck: str, elset: str, factor: float) -> str:
    """The deck with the spring constant of ``*SPRING, ELSET=elset`` multiplied by ``factor``."""
    pattern = re.compile(rf"(\*SPRING, ELSET={elset}\n\n)([^\n]+)\n")
    match = pattern.search(deck)
    if match is None:
        raise SystemExit(f"{DECK}: no '*SPRING, ELSET={elset}' card followed by a blank line and a constant")
    return deck[: match.start(2)] + f"{float(match.group(2)) * factor!r}" + deck[match.end(2) :]


def frequency(deck: str) -> str:
    """The deck with an ordinary eigenvalue step instead of the matrix storage."""
    return deck.replace("*FREQUENCY, SOLVER=MATRIXSTORAGE", f"*FREQUENCY\n{N_MODES}")


def run(deck: str, job: str, folder: Path) -> None:
    (folder / f"{job}.inp").write_text(deck)
    done = subprocess.run(["ccx", job], cwd=folder, capture_output=True, text=True, check=False)
    if done.returncode != 0 or "Job finished" not in done.stdout:
        raise SystemExit(f"ccx {job} failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")


def regenerate(target: Path) -> None:
    """Run every job and copy its outputs into ``target``."""
    deck = DECK.read_text()
    target.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        truth = deck
        for elset, factor in TRUTH.items():
            truth = scaled(truth, elset, factor)
        jobs = {"nominal": deck, **{elset.lower(): scaled(deck, elset, SCALE) for elset in SETS}, "truth": truth}
        for job, text in jobs.items():
            run(text, job, folder)
            for suffix in (".sti", ".mas", ".dof") if job in ("nominal", "truth") else (".sti", ".dof"):
                shutil.copy(folder / f"{job}{suffix}", target / f"{job}{suffix}")
        run(frequency(deck), "frequency", folder)
        shutil.copy(folder / "frequency.dat", target / "frequency.dat")


def main(argv: list[str]) -> int:
    if "--check" not in argv:
        regenerate(EXPORT)
        print(f"wrote {sorted(p.name for p in EXPORT.iterdir())}")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        regenerate(Path(tmp))
        for job in ("nominal", *(s.lower() for s in SETS), "truth"):
            mass = job in ("nominal", "truth")
            fresh, committed = read_calculix(Path(tmp) / job, mass=mass), read_calculix(EXPORT / job, mass=mass)
            assert np.array_equal(fresh.labels.nodes, committed.labels.nodes), job
            for name in ("stiffness", "mass") if mass else ("stiffness",):
                a, b = getattr(fresh, name).toarray(), getattr(committed, name).toarray()
                assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * abs(b).max()), (job, name)
    print("the committed exports match a fresh ccx run")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
