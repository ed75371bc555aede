"""Input checks shared by the public entry points.

Each helper validates one argument and returns a fresh, owned copy so that no
caller's array is ever mutated or aliased. Failures raise the package's own
errors with a message that names the argument.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from .errors import CvxUpdateError

#: Relative tolerance for symmetry: ``max|A - A^T| <= SYMMETRY_RTOL * max|A|``.
SYMMETRY_RTOL = 1e-8


def square_sparse(value: Any, name: str, error: type[CvxUpdateError], size: int | None = None) -> sp.csr_array:
    """Return ``value`` as an owned, finite, real, square, symmetric CSR array.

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
        if np.iscomplexobj(value.data):
            raise error(f"{name} is complex; cvxupdate works with real symmetric matrices")
        try:
            matrix = sp.csr_array(value, dtype=np.float64, copy=True)
        except (TypeError, ValueError) as exc:
            raise error(f"{name} is not a numeric matrix: {exc}") from None
    else:
        if np.iscomplexobj(value):
            raise error(f"{name} is complex; cvxupdate works with real symmetric matrices")
        try:
            dense = np.array(value, dtype=np.float64, copy=True)
        except (TypeError, ValueError) as exc:
            raise error(f"{name} is not a numeric matrix: {exc}") from None
        if dense.ndim != 2:
            raise error(f"{name} must be a 2-D matrix, got an array of shape {dense.shape}")
        matrix = sp.csr_array(dense)
    rows, cols = matrix.shape
    if rows != cols:
        raise error(f"{name} must be square, got shape {matrix.shape}")
    if size is not None and rows != size:
        raise error(f"{name} has shape {matrix.shape}, expected ({size}, {size}) like the mass matrix")
    if not np.all(np.isfinite(matrix.data)):
        coo = matrix.tocoo()
        first = np.flatnonzero(~np.isfinite(coo.data))[0]
        raise error(f"{name} contains NaN or inf (first at row {coo.row[first]}, column {coo.col[first]})")
    matrix.eliminate_zeros()
    matrix.sum_duplicates()
    asymmetry = abs(matrix - matrix.T).max() if matrix.nnz else 0.0
    scale = abs(matrix).max() if matrix.nnz else 0.0
    if asymmetry > SYMMETRY_RTOL * scale:
        raise error(
            f"{name} is not symmetric: max|A - A^T| = {asymmetry:.3g} against max|A| = {scale:.3g}; "
            "pass a symmetric matrix (e.g. (A + A.T) / 2 if the asymmetry is round-off)"
        )
    return matrix


def finite_vector(value: Any, name: str, error: type[CvxUpdateError], length: int | None = None) -> np.ndarray:
    """Return ``value`` as an owned, read-only, finite float vector."""
    try:
        vector = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise error(f"{name} must be a vector of real numbers: {exc}") from None
    if vector.ndim == 0:
        vector = vector.reshape(1)
    if vector.ndim != 1:
        raise error(f"{name} must be 1-D, got shape {vector.shape}")
    if length is not None and vector.shape[0] != length:
        raise error(f"{name} has {vector.shape[0]} entries, expected {length}")
    bad = np.flatnonzero(~np.isfinite(vector))
    if bad.size:
        raise error(f"{name} contains NaN or inf at index {bad[0]} (value {vector[bad[0]]})")
    vector.setflags(write=False)
    return vector


def readonly(array: np.ndarray) -> np.ndarray:
    """Mark an array this package owns as read-only and return it."""
    array.setflags(write=False)
    return array
