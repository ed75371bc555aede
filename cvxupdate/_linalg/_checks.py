"""Input checks shared by the public entry points.

Each helper validates one argument and returns a fresh, owned, read-only copy
so that no caller's array is ever mutated or aliased. Failures raise the
package's own errors with a message that names the argument.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import SYMMETRY_RTOL
from ..errors import CvxUpdateError

# numpy >= 1.25 has it in np.exceptions; older ones at the top level.
_ComplexWarning = getattr(np, "exceptions", np).ComplexWarning


def square_sparse(value: Any, name: str, error: type[CvxUpdateError], size: int | None = None) -> sp.csr_array:
    """Return ``value`` as an owned, read-only, finite, real, square, symmetric CSR array.

    Parameters
    ----------
    value : array_like or sparse matrix
        The matrix to check.
    name : str
        How the matrix is named in error messages (e.g. ``"groups[2]"``).
    error : type
        The package error raised on failure.
    size : int, optional
        Required number of rows and columns.
    """
    if sp.issparse(value):
        try:
            matrix = sp.csr_array(value, copy=True)
        except (TypeError, ValueError) as exc:
            raise error(f"{name} is not a numeric matrix: {exc}") from None
    else:
        dense = real_array(
            value, name, error, "is not a numeric matrix", "cvxupdate works with real symmetric matrices"
        )
        if dense.ndim != 2:
            raise error(f"{name} must be a 2-D matrix, got an array of shape {dense.shape}")
        matrix = sp.csr_array(dense)
    if np.iscomplexobj(matrix.data):
        raise error(f"{name} is complex; cvxupdate works with real symmetric matrices")
    if matrix.dtype == bool or not np.issubdtype(matrix.dtype, np.number):
        raise error(f"{name} has dtype {matrix.dtype}; give a matrix of real numbers")
    matrix = matrix.astype(np.float64)
    rows, cols = matrix.shape
    if rows != cols:
        raise error(f"{name} must be square, got shape {matrix.shape}")
    if size is not None and rows != size:
        raise error(f"{name} has shape {matrix.shape}, expected ({size}, {size}) like the mass matrix")
    if not np.all(np.isfinite(matrix.data)):
        coo = matrix.tocoo()
        first = np.flatnonzero(~np.isfinite(coo.data))[0]
        raise error(f"{name} contains NaN or inf (first at row {coo.row[first]}, column {coo.col[first]})")
    matrix.sum_duplicates()
    matrix.eliminate_zeros()
    asymmetry = abs(matrix - matrix.T).max() if matrix.nnz else 0.0
    scale = abs(matrix).max() if matrix.nnz else 0.0
    if asymmetry > SYMMETRY_RTOL * scale:
        raise error(
            f"{name} is not symmetric: max|A - A^T| = {asymmetry:.3g} against max|A| = {scale:.3g}; "
            "pass a symmetric matrix (e.g. (A + A.T) / 2 if the asymmetry is round-off)"
        )
    return readonly_sparse(matrix)


def readonly_sparse(matrix: sp.csr_array) -> sp.csr_array:
    """Mark the arrays behind a CSR array this package owns as read-only and return it."""
    for array in (matrix.data, matrix.indices, matrix.indptr):
        array.setflags(write=False)
    return matrix


def real_array(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    what: str = "must be an array of real numbers",
    fix: str = "give real numbers",
) -> np.ndarray:
    """Return ``value`` as an owned float64 array, refusing what a cast would change silently.

    Ragged nesting, strings and other non-numbers raise ``error`` with the
    message ``f"{name} {what}"``; complex values raise instead of losing their
    imaginary part, and booleans raise instead of becoming 0 and 1.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise error(f"{name} {what}: {exc}") from None
    if np.iscomplexobj(raw):
        raise error(f"{name} is complex; {fix}")
    if raw.dtype == bool:
        raise error(f"{name} is boolean; {fix}")
    if raw.dtype.kind not in "iuf" and raw.dtype != object:
        raise error(f"{name} {what}, got dtype {raw.dtype}")
    try:
        with warnings.catch_warnings():
            # A complex entry inside an object array must raise, not be cast to its real part.
            warnings.simplefilter("error", _ComplexWarning)
            return np.array(raw, dtype=np.float64, copy=True)
    except (TypeError, ValueError, _ComplexWarning) as exc:
        raise error(f"{name} {what}: {exc}") from None


def finite_vector(value: Any, name: str, error: type[CvxUpdateError], length: int | None = None) -> np.ndarray:
    """Return ``value`` as an owned, read-only, finite, real float vector."""
    vector = real_array(value, name, error, "must be a vector of real numbers")
    if vector.ndim == 0:
        vector = vector.reshape(1)
    if vector.ndim != 1:
        raise error(f"{name} must be 1-D, got shape {vector.shape}")
    if length is not None and vector.shape[0] != length:
        raise error(f"{name} has {vector.shape[0]} entries, expected {length}")
    bad = np.flatnonzero(~np.isfinite(vector))
    if bad.size:
        raise error(f"{name} contains NaN or inf at index {bad[0]} (value {vector[bad[0]]})")
    return readonly(vector)


def index_vector(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    *,
    upper: int | None = None,
    unique: bool = True,
    what: str = "DOF",
) -> np.ndarray:
    """Return ``value`` as an owned, read-only 1-D vector of 0-based integer indices.

    Integers, or floats that are whole numbers, are accepted; booleans, fractions,
    negative values, values ``>= upper`` and (when ``unique``) repeats are not.
    """
    try:
        array = np.array(value, copy=True)
    except (TypeError, ValueError) as exc:
        raise error(f"{name} must be a list of {what} indices: {exc}") from None
    if array.ndim == 0:
        array = array.reshape(1)
    if array.ndim != 1:
        raise error(f"{name} must be a 1-D list of {what} indices (0-based), got shape {array.shape}")
    if array.size and (array.dtype == bool or array.dtype.kind not in "iuf"):
        raise error(f"{name} must hold integer {what} indices (0-based), got {value!r}")
    if array.dtype.kind == "f":
        if not np.all(np.isfinite(array)) or np.any(array != np.round(array)):
            raise error(f"{name} must hold whole-number {what} indices, got {array.tolist()}")
        if array.size and np.abs(array).max() >= 2.0**62:
            raise error(f"{name} holds {what} indices too large to be real: {array[np.abs(array) >= 2.0**62].tolist()}")
    array = array.astype(np.int64)
    if array.size and array.min() < 0:
        raise error(f"{name} must be non-negative (0-based), got {array[array < 0].tolist()}")
    if upper is not None and array.size and array.max() >= upper:
        outside = array[array >= upper].tolist()
        raise error(f"{name} {outside} out of range: {what}s are 0..{upper - 1}")
    if unique:
        values, counts = np.unique(array, return_counts=True)
        if np.any(counts > 1):
            raise error(f"{name} are repeated: {values[counts > 1].tolist()}")
    return readonly(array)


def index_scalar(value: Any, name: str, error: type[CvxUpdateError], *, upper: int | None = None) -> int:
    """Return ``value`` as a non-negative int below ``upper``; reject bools, fractions, strings."""
    valid_type = isinstance(value, (int, np.integer, float, np.floating)) and not isinstance(value, (bool, np.bool_))
    if (
        not valid_type
        or not np.isfinite(value)
        or value != int(value)
        or value < 0
        or (upper is not None and value >= upper)
    ):
        allowed = "a non-negative integer" if upper is None else f"an integer in 0..{upper - 1}"
        raise error(f"{name} {value!r} is not valid: give {allowed}")
    return int(value)


def operand(value: Any, rows: int, name: str, error: type[CvxUpdateError]) -> np.ndarray:
    """Return ``value`` as a finite real float array with ``rows`` rows (1-D or 2-D), to multiply by."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        array = value  # the common, internal case: no copy, it is only read
    else:
        array = real_array(value, name, error, f"must be a real ({rows}, k) array")
    if array.ndim not in (1, 2) or array.shape[0] != rows:
        raise error(f"{name} has shape {array.shape}; expected {rows} rows")
    if not np.all(np.isfinite(array)):
        raise error(f"{name} contains NaN or inf (if the inputs are finite, they are too large: rescale them)")
    return array


def readonly(array: np.ndarray) -> np.ndarray:
    """Mark an array this package owns as read-only and return it."""
    array.setflags(write=False)
    return array
