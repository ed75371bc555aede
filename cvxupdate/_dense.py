"""Dense reduced matrices ``T^T A T`` for the small (r x r) parts of the convex variants."""

from __future__ import annotations

from typing import Any

import numpy as np


def reduced_dense(transform: Any, matrix: Any) -> np.ndarray:
    """Dense ``T^T A T`` (Eq. 12-13), symmetrized against round-off, for a dense or sparse ``T``."""
    product = transform.T @ (matrix @ transform)
    dense = product.toarray() if hasattr(product, "toarray") else np.asarray(product)
    return (dense + dense.T) / 2.0
