"""Column scaling of a least-squares matrix (the scaling of Eq. 22's normal equations)."""

from __future__ import annotations

import numpy as np

__all__ = ["safe_column_norms", "unit_columns"]


def unit_columns(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale the columns of ``matrix`` to unit norm; return it and the norms (zero columns stay zero)."""
    norms = np.linalg.norm(matrix, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    return matrix / safe, norms


def safe_column_norms(matrix: np.ndarray) -> np.ndarray:
    """The columns' 2-norms, with 1 for a zero column (a divisor that leaves that column zero)."""
    norms = np.linalg.norm(matrix, axis=0)
    return np.where(norms > 0, norms, 1.0)
