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

import math
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.sparse as sp
from numpy.lib.npyio import NpzFile

from .._defaults import MATRIX_DIMENSION_LIMIT, NPZ_EXPANSION_LIMIT
from ..errors import ModelError
from ._fe_read import fe_format, read_export_matrix
from ._nastran import read_op4_matrices
from ._paths import exists, file_path, is_file

__all__ = ["FORMATS", "read_array", "read_matrix", "split_key"]

#: File suffixes :func:`read_matrix` understands.
FORMATS = (".mtx", ".mm", ".npz", ".op4")


def split_key(spec: str | Path) -> tuple[Path, str | None]:
    """Split ``"file.npz#K1"`` into the path and the key (None when there is no key).

    Only the file name, the last part of the path, can end in ``#KEY``, and only when
    the spec is not itself an existing file or folder: ``run#1/M.mtx`` is a file in
    the folder ``run#1``, and a file ``a#b.mtx`` that exists is that file.
    """
    path = Path(spec)
    if "#" not in path.name or exists(path):
        return path, None
    name, key = path.name.rsplit("#", 1)
    if not name:
        return path, None
    return path.with_name(name), key or None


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
    path, key = split_key(file_path(spec, f"{field}: spec", ModelError))
    where = f"{field} ({path}{'#' + key if key else ''})"
    value = read_array(path, key, where, format)
    _check_dimensions(getattr(value, "shape", ()), where)  # before a sparse array is converted to CSR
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
    if not is_file(path):
        raise ModelError(f"{where}: no such file")
    if format is not None:
        suffix = {"matrix-market": ".mtx", "npz": ".npz", "op4": ".op4"}[format]
    if suffix not in FORMATS:
        raise ModelError(f"{where}: unknown matrix format {suffix!r}; use one of {list(FORMATS)}")
    if suffix in (".mtx", ".mm"):
        if key is not None:
            raise ModelError(f"{where}: a Matrix Market file holds one matrix; remove '#{key}'")
        _check_matrix_market_header(path, where)
        try:
            return _mmread(path)
        except (ValueError, OSError, IndexError, OverflowError, TypeError, MemoryError) as exc:
            raise ModelError(f"{where}: not a readable Matrix Market file: {exc}") from None
    if suffix == ".npz":
        return _read_npz(path, key, where)
    return _read_op4(path, key, where)


#: What reading a malformed .npz archive raises (numpy, zipfile and zlib): a wrong member, a bad header,
#: a bad CRC, a compression method or encryption zipfile does not support, a size beyond memory.
_NPZ_ERRORS = (
    ValueError, TypeError, KeyError, IndexError, OSError, EOFError, zipfile.BadZipFile, zlib.error,
    NotImplementedError, RuntimeError, MemoryError,
)  # fmt: skip


def _read_npz(path: Path, key: str | None, where: str) -> Any:
    # The file is opened here, not by np.load, which leaves its handle open when the archive is malformed.
    with path.open("rb") as handle:
        try:
            archive = np.load(handle, allow_pickle=False)
        except _NPZ_ERRORS as exc:
            raise ModelError(f"{where}: not a readable .npz file: {exc}") from None
        if not isinstance(archive, NpzFile):
            raise ModelError(f"{where}: not an .npz archive (np.savez or scipy.sparse.save_npz); a single .npy array?")
        with archive:
            return _read_archive(archive, path, key, where)


def _read_archive(archive: NpzFile, path: Path, key: str | None, where: str) -> Any:
    names = list(archive.files)
    if {"format", "shape", "data"} <= set(names):  # scipy.sparse.save_npz
        if key is not None:
            raise ModelError(f"{where}: a scipy save_npz file holds one matrix; remove '#{key}'")
        for name in names:
            _check_npz_member(archive, name, path, where)
        try:
            return sp.load_npz(path)
        except _NPZ_ERRORS as exc:
            raise ModelError(f"{where}: not a readable scipy save_npz file: {exc}") from None
    name = _pick(names, key, where, f"the archive holds {names}; name one as '{path.name}#KEY'")
    _check_npz_member(archive, name, path, where)
    try:
        return archive[name]
    except _NPZ_ERRORS as exc:
        raise ModelError(f"{where}: array {name!r} of the archive cannot be read: {exc}") from None


def _check_npz_member(archive: NpzFile, name: str, path: Path, where: str) -> None:
    """Read one member's ``.npy`` header and refuse, before numpy allocates it, an object
    array (never unpickled) or a shape that the member's bytes cannot hold."""
    members = archive.zip
    assert members is not None, "an NpzFile that np.load returned is open"
    member = name if name in members.namelist() else name + ".npy"
    try:
        info = members.getinfo(member)
        with members.open(member) as handle:
            version = np.lib.format.read_magic(handle)
            read_header = (
                np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
            )
            shape, _, dtype = read_header(handle)
    except _NPZ_ERRORS as exc:
        raise ModelError(f"{where}: array {name!r} of the archive is not a readable .npy member: {exc}") from None
    if dtype.hasobject:
        raise ModelError(f"{where}: array {name!r} holds Python objects (dtype object); cvxupdate never unpickles")
    declared = math.prod(shape) * dtype.itemsize
    if declared > info.file_size or declared > NPZ_EXPANSION_LIMIT * max(path.stat().st_size, 1):
        raise ModelError(
            f"{where}: array {name!r} declares shape {shape} ({declared} bytes), more than the archive holds "
            f"({info.file_size} bytes uncompressed): a corrupt or forged file"
        )


def _check_dimensions(shape: tuple[int, ...], where: str) -> None:
    if any(int(n) > MATRIX_DIMENSION_LIMIT for n in shape):
        raise ModelError(
            f"{where}: the file declares a matrix of shape {tuple(int(n) for n in shape)}; more than "
            f"{MATRIX_DIMENSION_LIMIT} rows or columns is refused before reading (a wrong header?)"
        )


def _check_matrix_market_header(path: Path, where: str) -> None:
    """Check a Matrix Market file's header before scipy allocates what it declares.

    Refuses a ``pattern`` file (it holds where the nonzeros are, not their values),
    a size beyond :data:`MATRIX_DIMENSION_LIMIT`, and more entries than the file's
    bytes can hold (each coordinate entry takes at least 6 bytes, ``i j v`` and a
    line end; each dense entry at least 2, half of them for a symmetric one).
    """
    try:
        rows, cols, entries, layout, kind, _ = scipy.io.mminfo(path)
    except (ValueError, OSError, IndexError, OverflowError, TypeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{where}: not a readable Matrix Market file: {exc}") from None
    if kind == "pattern":
        raise ModelError(
            f"{where}: a Matrix Market 'pattern' file holds where the nonzeros are, not their values; "
            "write the matrix with its values (field 'real')"
        )
    _check_dimensions((rows, cols), where)
    needed = 6 * entries if layout == "coordinate" else entries  # 2 bytes a stored entry, >= half of them stored
    size = path.stat().st_size
    if needed > size:
        raise ModelError(
            f"{where}: the header declares {entries} entries of a {rows} x {cols} matrix, more than the file's "
            f"{size} bytes can hold: the file is truncated or its header is wrong"
        )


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
