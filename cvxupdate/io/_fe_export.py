"""Matrices exported by a finite-element code, with the DOF label (node, component) of every row.

The readers of :mod:`cvxupdate.io` for Nastran, ANSYS, Abaqus and CalculiX return
:class:`LabelledMatrix` (one matrix, e.g. an Abaqus ``job_STIF1.mtx``) or
:class:`FEMatrices` (stiffness and mass of one run, e.g. a CalculiX ``job.sti``,
``job.mas`` and ``job.dof``), so that test DOFs can be named by label and
groups built from element sets (:func:`cvxupdate.io.groups_from_differences`).
:func:`cvxupdate.io.read_export` reads any of them by suffix or by an explicit ``format=``.

Examples
--------
>>> import numpy as np, scipy.sparse as sp
>>> from cvxupdate.io import DofLabels, LabelledMatrix
>>> a = LabelledMatrix(sp.csr_array(np.diag([1.0, 2.0])), DofLabels([7, 7], [1, 2]))
>>> a.align(DofLabels([7, 7, 8], [2, 1, 1])).toarray()    # rows in another export's order
array([[2., 0., 0.],
       [0., 1., 0.],
       [0., 0., 0.]])
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import SYMMETRY_RTOL
from .._linalg._checks import describe, square_sparse
from ..errors import ModelError
from ._labels import DofLabels

__all__ = ["FEMatrices", "LabelledMatrix", "align", "labels_differ", "read_text", "symmetric"]


@dataclass(frozen=True, eq=False)
class LabelledMatrix:
    """One exported matrix and the label of each of its rows (and columns).

    Attributes
    ----------
    matrix : scipy.sparse.csr_array
        Square, float64, both triangles filled.
    labels : DofLabels
        Node and component of every row, in row order.
    source : str
        The file (and matrix name) it was read from, for messages.
    """

    matrix: sp.csr_array
    labels: DofLabels
    source: str = ""

    def __post_init__(self) -> None:
        where = _source(self.source, "LabelledMatrix") or "LabelledMatrix"
        labels = _labels(self.labels, f"{where}: labels")
        matrix = square_sparse(self.matrix, f"{where}: matrix", ModelError, len(labels))
        object.__setattr__(self, "matrix", matrix)

    def align(self, labels: DofLabels, *, where: str = "", dropped: DofLabels | None = None) -> sp.csr_array:
        """The matrix with its rows and columns in the order of ``labels``; see :func:`align`."""
        return align(self.matrix, self.labels, labels, where or self.source, dropped=dropped)


@dataclass(frozen=True, eq=False)
class FEMatrices:
    """The stiffness and mass matrices of one FE run with their common DOF labels.

    Attributes
    ----------
    stiffness, mass : scipy.sparse.csr_array
        Square, float64, symmetric as written (both triangles filled). ``mass``
        is None when the export holds only a stiffness.
    labels : DofLabels
    source : str
        The files read, for messages.
    constrained : DofLabels or None
        The DOFs the export removed as constrained, where it says (ANSYS ``.full``):
        element matrices may hold them, and :func:`cvxupdate.io.groups_from_elements` drops them.
    """

    stiffness: sp.csr_array
    mass: sp.csr_array | None
    labels: DofLabels
    source: str = ""
    constrained: DofLabels | None = None

    def __post_init__(self) -> None:
        where = _source(self.source, "FEMatrices") or "FEMatrices"
        n = len(_labels(self.labels, f"{where}: labels"))
        object.__setattr__(self, "stiffness", square_sparse(self.stiffness, f"{where}: stiffness", ModelError, n))
        if self.mass is not None:
            object.__setattr__(self, "mass", square_sparse(self.mass, f"{where}: mass", ModelError, n))
        if self.constrained is not None:
            _labels(self.constrained, f"{where}: constrained")

    def matrix(self, which: str) -> LabelledMatrix:
        """``"stiffness"`` or ``"mass"`` as a :class:`LabelledMatrix`."""
        value = {"stiffness": self.stiffness, "mass": self.mass}.get(which)
        if value is None:
            raise ModelError(f"{self.source}: the export holds no {which} matrix")
        return LabelledMatrix(value, self.labels, f"{self.source} ({which})")


def _source(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise ModelError(f"{what}: source must be a string (the file read, for messages), got {describe(value)}")
    return value


def _labels(value: Any, name: str) -> DofLabels:
    if not isinstance(value, DofLabels):
        raise ModelError(f"{name} must be DofLabels, got {describe(value)}")
    return value


def read_text(path: Path, what: str) -> str:
    """The text of an FE code's text export, or a ModelError naming the file and ``what`` writes it."""
    try:
        return path.read_text()
    except OSError as exc:
        raise ModelError(f"{path}: cannot read the {what} file: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ModelError(f"{path}: not a text file ({what} writes it as text)") from None


def align(
    matrix: Any, labels: DofLabels, target: DofLabels, where: str = "matrix", *, dropped: DofLabels | None = None
) -> sp.csr_array:
    """Reorder (and pad) ``matrix``, labelled by ``labels``, to the DOFs of ``target``.

    A DOF of ``target`` that ``labels`` lacks gets a zero row and column (an
    Abaqus matrix file lists only the DOFs its entries touch); the rows and
    columns of the DOFs in ``dropped`` (constrained ones) are left out.

    Raises
    ------
    ModelError
        If ``labels`` has a DOF that ``target`` and ``dropped`` lack and whose row is not zero.
    """
    coo = sp.coo_array(matrix)
    position = np.array(
        [
            -1 if (t := target.find(n, c)) is None else t
            for n, c in zip(labels.nodes.tolist(), labels.components.tolist(), strict=True)
        ],
        dtype=np.int64,
    )
    lost = position < 0
    if lost.any():
        rows = set(coo.row[coo.data != 0].tolist()) | set(coo.col[coo.data != 0].tolist())
        missing = [
            labels.name(int(d))
            for d in np.flatnonzero(lost)
            if int(d) in rows and (dropped is None or dropped.find(labels.nodes[d], labels.components[d]) is None)
        ]
        if missing:
            raise ModelError(f"{where}: DOF(s) {missing[:10]} are not DOFs of the model ({len(target)} DOFs)")
    keep = ~lost[coo.row] & ~lost[coo.col]
    n = len(target)
    return sp.csr_array(
        (coo.data[keep], (position[coo.row[keep]], position[coo.col[keep]])), shape=(n, n), dtype=np.float64
    )


def labels_differ(a: DofLabels, b: DofLabels) -> str | None:
    """None when ``a`` and ``b`` label the same DOFs in the same order, else what differs."""
    if len(a) != len(b):
        return f"{len(a)} DOFs against {len(b)}"
    bad = np.flatnonzero((a.nodes != b.nodes) | (a.components != b.components))
    if bad.size:
        d = int(bad[0])
        return f"DOF {d} is {a.name(d)} in one and {b.name(d)} in the other"
    return None


def symmetric(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, n: int, where: str) -> sp.csr_array:
    """The symmetric matrix of entries given as one triangle, or both (then they must agree).

    Raises
    ------
    ModelError
        If an entry and its transpose are both given and differ by more than
        ``SYMMETRY_RTOL * max|A|``, or an entry repeats.
    """
    matrix = sp.coo_array((values, (rows, cols)), shape=(n, n)).tocsr()
    if matrix.nnz != np.unique(rows.astype(np.int64) * n + cols).size:
        raise ModelError(f"{where}: an entry (row, column) is given twice")
    upper, lower = sp.triu(matrix, 1), sp.tril(matrix, -1)
    if upper.nnz and lower.nnz:  # both triangles: a full (square) listing, which must be symmetric
        difference = abs(matrix - matrix.T)
        if difference.nnz and difference.max() > SYMMETRY_RTOL * abs(matrix).max():
            raise ModelError(f"{where}: both triangles are given and they differ (the matrix is not symmetric)")
        return sp.csr_array(matrix, dtype=np.float64)
    diagonal = sp.diags_array(matrix.diagonal())
    return sp.csr_array(upper + upper.T + lower + lower.T + diagonal, dtype=np.float64)
