"""The direct solve paths: the normal equations (Eq. 22) and QR."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .._defaults import NORMAL_CONDITION_LIMIT
from ..errors import IdentifiabilityError, SolverError
from ._fit import Fit
from .uncertainty import symmetric_condition


def solve_normal(fit: Fit) -> tuple[np.ndarray, str]:
    gram = fit.matrix.T @ fit.matrix + fit.lam * np.eye(fit.matrix.shape[1])
    condition = symmetric_condition(gram)
    if not condition <= NORMAL_CONDITION_LIMIT:
        raise SolverError(
            f"the normal equations (Eq. 22) are too ill-conditioned: cond(L^T L) = {condition:.3g} after column "
            f"scaling exceeds {NORMAL_CONDITION_LIMIT:g}, so fewer than four digits would be right; use "
            "method='lstsq' (an orthogonal factorization) or method='cvxpy'"
        )
    try:
        factor = scipy.linalg.cho_factor(gram)
    except np.linalg.LinAlgError:
        raise SolverError("L^T L is not positive definite in floating point; use method='lstsq'") from None
    z = scipy.linalg.cho_solve(factor, fit.matrix.T @ fit.rhs)
    what = "normal equations (Eq. 22)" if fit.penalty is None else f"Tikhonov normal equations, lam = {fit.lam:.3g}"
    return z, f"{what} by Cholesky; cond(L^T L) = {condition:.3g} after column scaling"


def solve_lstsq(fit: Fit) -> tuple[np.ndarray, str]:
    matrix, rhs = fit.matrix, fit.rhs
    p = matrix.shape[1]
    if fit.penalty is not None and fit.lam > 0:
        matrix = np.vstack([matrix, np.sqrt(fit.lam) * np.eye(p)])
        rhs = np.concatenate([rhs, np.zeros(p)])
    z, _, rank, _ = scipy.linalg.lstsq(matrix, rhs, lapack_driver="gelsy")
    if rank < p:
        raise IdentifiabilityError(f"L has numerical rank {rank} < {p} parameters")
    what = "" if fit.penalty is None else f", Tikhonov lam = {fit.lam:.3g}"
    return z, f"least squares by QR with column pivoting (LAPACK gelsy), rank {rank}{what}"
