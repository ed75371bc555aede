"""The worked example's "measurement": modes of the real truss at labelled test DOFs, as UFF dataset 55.

The real truss is CalculiX's export ``export/truth.*`` (chords 10 % softer,
diagonals 15 % stiffer than the deck; see regenerate.py). Its four lowest
modes, with shape noise of 0.2 % of each mode's peak (seeded), are "measured"
in y at the ten inner chord nodes and in x at the four top corner and quarter
nodes, and written to ``modes.uff`` with the nodes and directions of CalculiX's
``.dof`` labels. ``problem.toml`` then names the nominal export, the three runs
with one element set's spring constant doubled, and the UFF file:

    python examples/calculix_truss/regenerate.py     # only to regenerate export/ (needs ccx)
    python examples/calculix_truss/survey.py [out.uff]   # writes modes.uff (needs pyuff)
    cvxupdate run examples/calculix_truss/problem.toml --out truss_results
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.linalg

import cvxupdate as cu
from cvxupdate.io import read_calculix, write_modes_uff

HERE = Path(__file__).resolve().parent
TEST_DOFS = [f"{node}:y" for node in (2, 3, 4, 5, 6, 9, 10, 11, 12, 13)] + ["8:x", "10:x", "12:x", "14:x"]
N_MODES = 4
NOISE = 0.002
SEED = 17


def survey(path: Path = HERE / "modes.uff") -> Path:
    """Write the measured modes of the real truss (export/truth) to ``path``."""
    truth = read_calculix(HERE / "export" / "truth")
    eigenvalues, shapes = scipy.linalg.eigh(truth.stiffness.toarray(), truth.mass.toarray())
    dofs = truth.labels.index(TEST_DOFS)
    measured = shapes[dofs, :N_MODES]
    rng = np.random.default_rng(SEED)
    measured = measured + NOISE * np.abs(measured).max(axis=0) * rng.standard_normal(measured.shape)
    data = cu.ModalData(measured, eigenvalues[:N_MODES], dofs)
    return write_modes_uff(path, data, truth.labels, title="calculix truss, real")


if __name__ == "__main__":
    print(f"wrote {survey(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / 'modes.uff')}")
