"""Abaqus: the ``.mtx`` text files that ``*MATRIX OUTPUT`` writes.

The step ::

    *STEP
    *MATRIX GENERATE, STIFFNESS, MASS, ELSET=name      (ELSET optional: one set's elements)
    *MATRIX OUTPUT, STIFFNESS, MASS, FORMAT=MATRIX INPUT
    *END STEP

writes ``job_STIF1.mtx`` and ``job_MASS1.mtx`` (1 the step number). Each entry is
one line:

- ``FORMAT=MATRIX INPUT`` (the default) and ``FORMAT=LABELS``:
  ``row node, row DOF, column node, column DOF, value`` (a node may be written
  ``instance.node`` when the model has one part instance);
- ``FORMAT=COORDINATE``: ``row, column, value`` in equation numbers, 1-based,
  with no node labels: the rows are labelled ``equation:1``, and the problem
  file's ``[model] dofs`` gives the real labels.

One triangle or both (which must then agree) may be written; lines starting with
``*`` are comments or keywords. :func:`read_abaqus_matrix` reads either form.
A ``.mtx`` file is ambiguous (Matrix Market uses the suffix too): the readers of
:mod:`cvxupdate.io` take a ``.mtx`` with the ``%%MatrixMarket`` banner for Matrix
Market and one without for Abaqus, and ``format="abaqus"`` says so explicitly.

Examples
--------
>>> import pathlib, tempfile
>>> from cvxupdate.io import read_abaqus_matrix
>>> path = pathlib.Path(tempfile.mkdtemp()) / "job_STIF1.mtx"
>>> _ = path.write_text("1,1, 1,1, 2.0\\n1,2, 1,1, -1.0\\n1,2, 1,2, 1.0\\n")
>>> read = read_abaqus_matrix(path)
>>> read.matrix.toarray(), [read.labels.name(d) for d in range(2)]
(array([[ 2., -1.],
       [-1.,  1.]]), ['1:1', '1:2'])
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import ModelError
from ._fe_export import LabelledMatrix, read_text, symmetric
from ._labels import DofLabels
from ._paths import file_path

__all__ = ["read_abaqus_matrix"]

_SPLIT = re.compile(r"[,\s]+")


def read_abaqus_matrix(path: str | Path) -> LabelledMatrix:
    """Read an Abaqus ``*MATRIX OUTPUT`` file (MATRIX INPUT, LABELS or COORDINATE format).

    Returns
    -------
    LabelledMatrix
        Symmetric, both triangles filled; its DOFs sorted by node and DOF (the
        DOFs that appear in the file), or by equation number (COORDINATE).

    Raises
    ------
    ModelError
        Naming the file and line: a line of other than 5 (or 3) values, a
        non-integer node or DOF, a DOF outside 1-6, two part instances, both
        triangles given with different values, or an empty file.
    """
    path = file_path(path, "the Abaqus matrix file", ModelError)
    text = read_text(path, "Abaqus *MATRIX OUTPUT")
    records: list[list[str]] = []
    numbers: list[int] = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("*"):
            continue
        records.append([cell for cell in _SPLIT.split(line) if cell])
        numbers.append(number)
    if not records:
        raise ModelError(f"{path}: the file holds no matrix entry")
    width = len(records[0])
    if width not in (3, 5):
        raise ModelError(
            f"{path}: line {numbers[0]}: {len(records[0])} values; Abaqus writes 5 "
            "(node, DOF, node, DOF, value) or 3 (row, column, value: FORMAT=COORDINATE)"
        )
    keys = np.empty((len(records), width - 1), dtype=np.int64)
    values = np.empty(len(records))
    instances: set[str] = set()
    for k, (number, cells) in enumerate(zip(numbers, records, strict=True)):
        if len(cells) != width:
            raise ModelError(f"{path}: line {number}: {len(cells)} values, the first line has {width}")
        try:
            for i, cell in enumerate(cells[:-1]):
                keys[k, i] = _integer(cell, instances) if i % 2 == 0 or width == 3 else int(cell)
            values[k] = float(cells[-1].replace("D", "E").replace("d", "e"))
        except ValueError:
            expected = "node, DOF, node, DOF, value" if width == 5 else "row, column, value"
            raise ModelError(f"{path}: line {number}: {' '.join(cells)!r} is not {expected}") from None
        if not np.isfinite(values[k]):
            raise ModelError(f"{path}: line {number}: the value {cells[-1]!r} is not finite")
        if len(instances) > 1:
            raise ModelError(
                f"{path}: line {number}: nodes of part instances {sorted(instances)}; "
                "write the matrix of a model with one instance (or a flat input file)"
            )
    if width == 5:
        bad = np.flatnonzero((keys[:, [1, 3]] < 1).any(axis=1) | (keys[:, [1, 3]] > 6).any(axis=1))
        if bad.size:
            raise ModelError(
                f"{path}: line {numbers[bad[0]]}: DOF outside 1-6 (a Lagrange multiplier or a "
                "non-structural DOF); cvxupdate labels translations and rotations only"
            )
        pairs = np.concatenate([keys[:, :2], keys[:, 2:]])
        unique, inverse = np.unique(pairs, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        rows, cols = inverse[: len(records)], inverse[len(records) :]
        labels = DofLabels(unique[:, 0], unique[:, 1])
    else:
        if keys.min() < 1:
            raise ModelError(f"{path}: line {numbers[int(np.argmin(keys.min(axis=1)))]}: equation numbers start at 1")
        n = int(keys.max())
        rows, cols = keys[:, 0] - 1, keys[:, 1] - 1
        labels = DofLabels(np.arange(1, n + 1), np.ones(n, dtype=np.int64))
    return LabelledMatrix(symmetric(rows, cols, values, len(labels), str(path)), labels, str(path))


def _integer(cell: str, instances: set[str]) -> int:
    """A node label, possibly written ``instance.node``."""
    instance, dot, node = cell.rpartition(".")
    if dot and instance and not instance.lstrip("-").isdigit():
        instances.add(instance)
        return int(node)
    return int(cell)
