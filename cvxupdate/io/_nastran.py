"""Nastran: DMIG entries of a punch file (labelled) and OP4 files, through pyyeti.

``PARAM,EXTOUT,DMIGPCH`` (with ``EXTSEOUT``) or a DMAP ``MATPCH`` writes DMIG
entries to the ``.pch`` file: every term carries its (GRID, component) for the
row and the column, so :func:`read_dmig` returns the matrix with its DOF
labels. ``OUTPUT4`` writes OP4 files (binary or ASCII), which hold no labels:
:func:`cvxupdate.io.read_matrix` reads one matrix of them (``model.op4#KAAX``).

Both go through pyyeti (``pip install 'cvxupdate[nastran]'``), which works with
numpy 2. pyNastran's ``pyNastran.op4.op4.read_op4`` reads OP4 files too, where
its numpy pin allows it; export its matrices with ``scipy.io.mmwrite`` for cvxupdate.

A scalar point (SPOINT, EPOINT) has component 0 in Nastran: its one DOF is
labelled component 1 here (Nastran forbids a GRID and a scalar point with the same id).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._linalg._checks import describe
from ..errors import ModelError
from ._fe_export import LabelledMatrix
from ._labels import DofLabels
from ._paths import file_path, is_file

__all__ = ["read_dmig", "read_op4_matrices"]

_INSTALL = "pip install 'cvxupdate[nastran]' (pyyeti)"


def _pyyeti(what: str, where: str) -> Any:
    try:
        with np.printoptions():  # importing pyyeti.nastran sets numpy's printing to legacy="1.13": undo that
            from pyyeti.nastran import bulk, op4
    except ImportError:
        raise ModelError(f"{where}: reading {what} needs pyyeti; {_INSTALL}") from None
    return bulk, op4


def read_op4_matrices(path: str | Path, name: str | None, where: str) -> dict[str, Any]:
    """The real matrices of an OP4 file (binary or ASCII) by name; only ``name`` when given.

    Names are matched without case (pyyeti lower-cases them; Nastran writes upper case).

    Raises
    ------
    ModelError
        Naming ``where`` when pyyeti is missing or the file is not a readable OP4 file.
    """
    _, op4 = _pyyeti("OP4 files", where)
    try:
        matrices = op4.read(str(path), namelist=None if name is None else [name.lower()], sparse=None)
    except Exception as exc:  # pyyeti raises many types on malformed files
        raise ModelError(f"{where}: not a readable OP4 file: {exc}") from None
    if name is not None and name.lower() in matrices:
        return {name: matrices[name.lower()]}
    return {key.upper(): value for key, value in matrices.items()}


def read_dmig(path: str | Path, name: str | None = None) -> LabelledMatrix:
    """Read one DMIG matrix of a Nastran punch (``.pch``) or bulk file with its DOF labels.

    Parameters
    ----------
    path : str or Path
    name : str, optional
        The DMIG name (e.g. ``KAAX``); may be omitted when the file holds one.

    Returns
    -------
    LabelledMatrix
        Square, both triangles filled (a symmetric ``form 6`` entry gives one), rows
        and columns in the same (grid, component) order.

    Raises
    ------
    ModelError
        Naming the file: pyyeti missing, no such DMIG (the message lists those
        there are), a complex or non-square matrix, rows and columns of other DOFs.
    """
    path = file_path(path, "the DMIG file", ModelError)
    if name is not None and (not isinstance(name, str) or not name):
        raise ModelError(f"{path}: the DMIG name must be a non-empty string or None, got {describe(name)}")
    where = f"{path}{'#' + name if name else ''}"
    if not is_file(path):
        raise ModelError(f"{where}: no such file")
    bulk, _ = _pyyeti("DMIG punch files", where)
    try:
        entries = bulk.rddmig(str(path))
    except Exception as exc:  # pyyeti raises many types on malformed files
        raise ModelError(f"{where}: not a readable DMIG punch file: {exc}") from None
    names = [key.upper() for key in entries]
    if not names:
        raise ModelError(f"{where}: the file holds no DMIG entry")
    if name is None:
        if len(names) != 1:
            raise ModelError(f"{where}: the file holds DMIG {names}; name one as '{path.name}#NAME'")
        name = names[0]
    if name.lower() not in entries:
        raise ModelError(f"{where}: no DMIG {name!r} in the file; it holds {names}")
    frame = entries[name.lower()]
    values = np.asarray(frame.values)
    if np.iscomplexobj(values):
        raise ModelError(f"{where}: the DMIG is complex; cvxupdate works with real symmetric matrices")
    rows, cols = list(frame.index), list(frame.columns)
    if set(rows) != set(cols) or any(not isinstance(c, tuple) for c in cols):
        raise ModelError(
            f"{where}: the DMIG is not square over one set of DOFs ({len(rows)} rows, {len(cols)} columns)"
        )
    frame = frame.loc[rows, rows]
    nodes = np.array([r[0] for r in rows], dtype=np.int64)
    components = np.array([max(int(r[1]), 1) for r in rows], dtype=np.int64)  # scalar point: 0 -> 1
    try:
        labels = DofLabels(nodes, components)
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None
    matrix = sp.csr_array(np.asarray(frame.values, dtype=np.float64))
    if not np.all(np.isfinite(matrix.data)):
        raise ModelError(f"{where}: the DMIG contains NaN or inf")
    return LabelledMatrix(matrix, labels, where)
