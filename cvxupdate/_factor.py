"""One sparse LU factorization of a symmetric *indefinite* matrix, many solves.

The dynamic expansion (``K_dd - lambda M_dd``) and the modal dynamic residual
(its augmented system) factor matrices that are not positive definite, which
Cholesky backends refuse; they go through :func:`lu_solver` (SciPy's SuperLU).
Positive definite blocks (``K_dd`` of Guyan and IRS) go through
:func:`cvxupdate.factorization.factorize` and its faster backends.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["PIVOT_RTOL", "lu_solver"]

#: A pivot below this fraction of the largest entry counts as singular.
PIVOT_RTOL = 1e-12


def lu_solver(matrix: Any, scale: float | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """LU-factorize a square sparse matrix once and return its solve.

    Parameters
    ----------
    matrix : (k, k) sparse matrix or array_like
    scale : float, optional
        The magnitude pivots are judged against; the largest entry of ``matrix``
        when None. A shifted matrix such as ``K_dd - lambda M_dd`` passes the
        size of its terms, since the shift can cancel them.

    Returns
    -------
    callable
        ``solve(rhs)`` for (k,) or (k, c) right-hand sides.

    Raises
    ------
    numpy.linalg.LinAlgError
        If the matrix is singular to working precision (a pivot below
        ``PIVOT_RTOL`` times ``scale``, or a non-finite solution);
        callers turn it into the package error that names their input.
    """
    csc = sp.csc_array(matrix, dtype=np.float64)
    largest = float(abs(csc).max()) if csc.nnz else 0.0
    if largest == 0.0:
        raise np.linalg.LinAlgError("the matrix is zero")
    scale = max(largest, scale or 0.0)
    try:
        lu = spla.splu(csc)
    except RuntimeError as exc:
        raise np.linalg.LinAlgError(str(exc)) from None
    if np.abs(lu.U.diagonal()).min() <= PIVOT_RTOL * scale:
        raise np.linalg.LinAlgError("a pivot is below round-off")

    def solve(rhs: np.ndarray) -> np.ndarray:
        solution = lu.solve(np.asarray(rhs, dtype=np.float64))
        if not np.all(np.isfinite(solution)):
            raise np.linalg.LinAlgError("the solution is not finite")
        return solution

    return solve
