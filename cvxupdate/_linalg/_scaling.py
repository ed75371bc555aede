"""Column scaling of a least-squares matrix (the scaling of Eq. 22's normal equations)."""

from __future__ import annotations

import numpy as np

__all__ = ["column_norms", "safe_column_norms", "unit_columns", "vector_norm"]


def column_norms(matrix: np.ndarray) -> np.ndarray:
    """The columns' 2-norms, measured after scaling each column by its largest entry.

    ``np.linalg.norm`` squares the entries: a column of 1e-300 (a model in tiny
    units) has norm 0 and one of 1e200 norm inf. Dividing by the largest entry
    first keeps every square in [0, 1], so the norm is exact to round-off over the
    whole floating-point range.
    """
    matrix = np.asarray(matrix)
    if matrix.size == 0:
        return np.linalg.norm(matrix, axis=0)
    largest = np.abs(matrix).max(axis=0)
    return largest * np.linalg.norm(matrix / np.where(largest > 0, largest, 1.0), axis=0)


def vector_norm(vector: np.ndarray) -> float:
    """The 2-norm of a vector over the whole floating-point range (see :func:`column_norms`)."""
    return float(column_norms(np.reshape(vector, (-1, 1)))[0])


def unit_columns(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale the columns of ``matrix`` to unit norm; return it and the norms (zero columns stay zero)."""
    norms = column_norms(matrix)
    safe = np.where(norms > 0, norms, 1.0)
    return matrix / safe, norms


def safe_column_norms(matrix: np.ndarray) -> np.ndarray:
    """The columns' 2-norms, with 1 for a zero column (a divisor that leaves that column zero)."""
    norms = column_norms(matrix)
    return np.where(norms > 0, norms, 1.0)
