"""Read the model's matrices from files: Matrix Market, NumPy ``.npz``, Nastran OP4.

A file name may end in ``#KEY`` to pick one matrix from a file that holds
several: an ``.npz`` archive of named arrays (``np.savez``) or an OP4 file
(``model.op4#KAAX``). A scipy ``save_npz`` file and a Matrix Market file hold
one matrix each.

Examples
--------
>>> import numpy as np, scipy.io, tempfile, pathlib
>>> from cvxupdate.io import read_matrix
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> scipy.io.mmwrite(folder / "K.mtx", np.array([[2.0, -1.0], [-1.0, 1.0]]))
>>> read_matrix(folder / "K.mtx").toarray()
array([[ 2., -1.],
       [-1.,  1.]])
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.sparse as sp

from ..errors import ModelError
from ._fe_read import fe_format, read_export_matrix
from ._nastran import read_op4_matrices

__all__ = ["FORMATS", "read_array", "read_matrix", "split_key"]

#: File suffixes :func:`read_matrix` understands.
FORMATS = (".mtx", ".mm", ".npz", ".op4")


def split_key(spec: str | Path) -> tuple[Path, str | None]:
    """Split ``"file.npz#K1"`` into the path and the key (None when there is no ``#``)."""
    text = str(spec)
    if "#" in text:
        file, key = text.rsplit("#", 1)
        return Path(file), key or None
    return Path(text), None


def read_matrix(spec: str | Path, field: str = "matrix", *, format: str | None = None) -> sp.csr_array:
    """Read one real matrix from a Matrix Market, ``.npz``, OP4 or FE export file.

    Parameters
    ----------
    spec : str or Path
        The file, optionally with ``#KEY`` naming one matrix of several.
    field : str
        How the caller names this matrix in error messages (e.g. a problem-file key).
    format : str, optional
        ``"matrix-market"``, ``"npz"``, ``"op4"`` or an FE export format of
        :func:`cvxupdate.io.read_export` (``"abaqus"``, ``"calculix"``,
        ``"nastran-dmig"``, ``"ansys-full"``: the stiffness of a job with K and M,
        or ``#mass`` for its mass); by suffix when omitted. A ``.mtx`` file without
        the ``%%MatrixMarket`` banner is read as an Abaqus matrix.

    Returns
    -------
    scipy.sparse.csr_array
        A float64 copy; its symmetry and size are checked by the model.

    Raises
    ------
    ModelError
        Naming the file and ``field`` when the file is missing, of an unknown
        format, unreadable, holds no matrix of that key, or the matrix is
        complex or not 2-D. OP4 and DMIG files need pyyeti (``pip install cvxupdate[nastran]``).
    """
    path, key = split_key(spec)
    where = f"{field} ({path}{'#' + key if key else ''})"
    value = read_array(path, key, where, format)
    if sp.issparse(value):
        matrix = sp.csr_array(value)
    else:
        array = np.asarray(value)
        if array.ndim != 2:
            raise ModelError(f"{where}: expected a 2-D matrix, got an array of shape {array.shape}")
        if not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
            raise ModelError(f"{where}: the matrix has non-numeric dtype {array.dtype}")
        matrix = sp.csr_array(array)
    if np.iscomplexobj(matrix.data):
        raise ModelError(f"{where}: the matrix is complex; cvxupdate works with real symmetric matrices")
    if not np.issubdtype(matrix.dtype, np.number):
        raise ModelError(f"{where}: the matrix has non-numeric dtype {matrix.dtype}")
    matrix = sp.csr_array(matrix, dtype=np.float64)
    if not np.all(np.isfinite(matrix.data)):
        raise ModelError(f"{where}: the matrix contains NaN or inf")
    return matrix


def read_array(path: Path, key: str | None, where: str, format: str | None = None) -> Any:
    """Read the raw array (dense or sparse) behind ``path`` / ``key``; see :func:`read_matrix`."""
    suffix = path.suffix.lower()
    export = fe_format(path, format, where)
    if export is not None:
        return read_export_matrix(path, export, key, where, sniffed=format is None and suffix == ".mtx")
    if not path.is_file():
        raise ModelError(f"{where}: no such file")
    if format is not None:
        suffix = {"matrix-market": ".mtx", "npz": ".npz", "op4": ".op4"}[format]
    if suffix not in FORMATS:
        raise ModelError(f"{where}: unknown matrix format {suffix!r}; use one of {list(FORMATS)}")
    if suffix in (".mtx", ".mm"):
        if key is not None:
            raise ModelError(f"{where}: a Matrix Market file holds one matrix; remove '#{key}'")
        try:
            return _mmread(path)
        except (ValueError, OSError, IndexError) as exc:
            raise ModelError(f"{where}: not a readable Matrix Market file: {exc}") from None
    if suffix == ".npz":
        return _read_npz(path, key, where)
    return _read_op4(path, key, where)


def _read_npz(path: Path, key: str | None, where: str) -> Any:
    try:
        archive = np.load(path, allow_pickle=False)
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise ModelError(f"{where}: not a readable .npz file: {exc}") from None
    with archive:
        names = list(archive.files)
        if {"format", "shape", "data"} <= set(names):  # scipy.sparse.save_npz
            if key is not None:
                raise ModelError(f"{where}: a scipy save_npz file holds one matrix; remove '#{key}'")
            return sp.load_npz(path)
        return archive[_pick(names, key, where, f"the archive holds {names}; name one as '{path.name}#KEY'")]


def _read_op4(path: Path, key: str | None, where: str) -> Any:
    matrices = read_op4_matrices(path, key, where)
    names = list(matrices)
    return matrices[_pick(names, key, where, f"the OP4 file holds {names}; name one as '{path.name}#NAME'")]


def _pick(names: list[str], key: str | None, where: str, several: str) -> str:
    """The key of the one matrix wanted: ``key``, or the only one when ``key`` is None."""
    if key is None:
        if len(names) != 1:
            raise ModelError(f"{where}: {several}")
        return names[0]
    if key not in names:
        raise ModelError(f"{where}: no matrix {key!r} in the file; it holds {names}")
    return key


def _mmread(path: Path) -> Any:
    """``scipy.io.mmread`` returning a sparse array (SciPy >= 1.15 takes ``spmatrix=False``; older ones do not)."""
    try:
        return scipy.io.mmread(path, spmatrix=False)
    except TypeError:  # SciPy < 1.15: no such keyword
        return scipy.io.mmread(path)
