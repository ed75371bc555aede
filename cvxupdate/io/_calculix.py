"""CalculiX: the stiffness and mass that ``*FREQUENCY, SOLVER=MATRIXSTORAGE`` writes.

A CalculiX job ``job.inp`` with the step ::

    *STEP
    *FREQUENCY, SOLVER=MATRIXSTORAGE
    *END STEP

writes ``job.sti`` (stiffness) and ``job.mas`` (mass), one entry per line,
``row column value``, 1-based, the upper triangle, with the constrained DOFs
removed, and ``job.dof``, one line per row, ``node.direction`` (1, 2, 3 the
translations x, y, z). :func:`read_calculix` reads the three into a
:class:`~cvxupdate.io.FEMatrices`.

Examples
--------
>>> import pathlib, tempfile
>>> from cvxupdate.io import read_calculix
>>> job = pathlib.Path(tempfile.mkdtemp()) / "job"
>>> _ = job.with_suffix(".sti").write_text("1 1 2.0\\n1 2 -1.0\\n2 2 1.0\\n")
>>> _ = job.with_suffix(".mas").write_text("1 1 1.0\\n2 2 1.0\\n")
>>> _ = job.with_suffix(".dof").write_text("2.1\\n2.2\\n")
>>> export = read_calculix(job)
>>> export.stiffness.toarray(), [export.labels.name(d) for d in range(2)]
(array([[ 2., -1.],
       [-1.,  1.]]), ['2:1', '2:2'])
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sp

from .._linalg._checks import flag
from ..errors import ModelError
from ._fe_export import FEMatrices, read_text, symmetric
from ._labels import DofLabels
from ._paths import file_path

__all__ = ["read_calculix", "read_calculix_dof", "read_calculix_matrix"]


def _job(path: str | Path) -> Path:
    """``job``, ``job.sti``, ``job.mas`` or ``job.dof`` -> ``job`` (without suffix)."""
    path = file_path(path, "the CalculiX job", ModelError)
    if not path.name:
        raise ModelError(
            f"the CalculiX job {str(path)!r} names no job: give run/job or one of its .sti/.mas/.dof files"
        )
    return path.with_suffix("") if path.suffix.lower() in (".sti", ".mas", ".dof", ".inp") else path


def read_calculix(job: str | Path, *, mass: bool = True) -> FEMatrices:
    """Read ``job.sti``, ``job.mas`` and ``job.dof`` written by CalculiX's matrix storage.

    Parameters
    ----------
    job : str or Path
        The job name with its folder (``run/job``), or any of its three files.
    mass : bool
        Read ``job.mas`` too (default); False for a stiffness-only export.

    Returns
    -------
    FEMatrices
        Stiffness and mass, both triangles filled, labelled ``(node, direction)`` in row order.

    Raises
    ------
    ModelError
        Naming the file and line: a missing file, a line that is not
        ``row column value``, an index outside the ``.dof`` file's rows, or a
        ``.dof`` line that is not ``node.direction``.
    """
    base = _job(job)
    mass = flag(mass, "mass", ModelError)
    labels = read_calculix_dof(base.with_suffix(".dof"))
    stiffness = read_calculix_matrix(base.with_suffix(".sti"), len(labels))
    mass_matrix = read_calculix_matrix(base.with_suffix(".mas"), len(labels)) if mass else None
    return FEMatrices(stiffness, mass_matrix, labels, str(base))


def read_calculix_dof(path: str | Path) -> DofLabels:
    """Read a CalculiX ``job.dof`` file: one ``node.direction`` per matrix row."""
    path = file_path(path, "the CalculiX .dof file", ModelError)
    lines = _lines(path)
    nodes, components = np.empty(len(lines), dtype=np.int64), np.empty(len(lines), dtype=np.int64)
    for k, (number, line) in enumerate(lines):
        node, dot, direction = line.partition(".")
        try:
            nodes[k], components[k] = int(node), int(direction)
        except ValueError:
            raise ModelError(f"{path}: line {number}: {line!r} is not node.direction") from None
        if not dot or not 1 <= components[k] <= 6:
            raise ModelError(f"{path}: line {number}: {line!r} is not node.direction with a direction 1-6")
    try:
        return DofLabels(nodes, components)
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None


def read_calculix_matrix(path: str | Path, n: int) -> sp.csr_array:
    """Read a CalculiX ``.sti`` or ``.mas`` file (``row column value``, 1-based, one triangle) of size ``n``."""
    path = file_path(path, "the CalculiX matrix file", ModelError)
    lines = _lines(path)
    rows, cols = np.empty(len(lines), dtype=np.int64), np.empty(len(lines), dtype=np.int64)
    values = np.empty(len(lines))
    for k, (number, line) in enumerate(lines):
        cells = line.split()
        try:
            if len(cells) != 3:
                raise ValueError
            rows[k], cols[k], values[k] = int(cells[0]), int(cells[1]), float(cells[2].replace("D", "E"))
        except ValueError:
            raise ModelError(f"{path}: line {number}: {line!r} is not 'row column value'") from None
        if not (1 <= rows[k] <= n and 1 <= cols[k] <= n):
            raise ModelError(f"{path}: line {number}: row or column outside 1..{n} (the .dof file's rows)")
        if not np.isfinite(values[k]):
            raise ModelError(f"{path}: line {number}: the value {cells[2]!r} is not finite")
    return symmetric(rows - 1, cols - 1, values, n, str(path))


def _lines(path: Path) -> list[tuple[int, str]]:
    text = read_text(path, "CalculiX")
    lines = [(number, line.strip()) for number, line in enumerate(text.splitlines(), start=1) if line.strip()]
    if not lines:
        raise ModelError(f"{path}: the file is empty")
    return lines
