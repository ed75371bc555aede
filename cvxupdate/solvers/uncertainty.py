"""First-order covariance of the identified group values.

For the weighted, column-scaled system ``A z = b`` (``A = W^(1/2) L D^{-1}``,
``z = D s``) with errors of variance ``sigma^2`` in ``b``, the linearized
estimator ``z = H^{-1} A^T b`` with ``H = A^T A + lam I`` has covariance
``sigma^2 H^{-1} A^T A H^{-1}``; without regularization this is the classical
``sigma^2 (L^T W L)^{-1}`` of weighted least squares (e.g. Bjorck, *Numerical
Methods for Least Squares Problems*, Sec. 1.1.4). ``sigma^2`` is 1 when the
weights are a covariance of ``r``; otherwise it is estimated from the residual,
``||A z - b||^2 / (q - df)``, ``df = trace(A H^{-1} A^T)``.

Groups on an active bound are held there: the covariance of the others is
that of the problem without them, and theirs is zero. The estimate ignores
the errors in ``L`` itself (the measured shapes enter both sides) and the
definiteness constraint: :func:`cvxupdate.monte_carlo` covers both.
"""

from __future__ import annotations

import math

import numpy as np

from .._defaults import COVARIANCE_CONDITION_LIMIT, SIGMA_SPARE_MIN
from .._linalg._checks import readonly

__all__ = ["first_order_covariance", "symmetric_condition"]


def symmetric_condition(matrix: np.ndarray) -> float:
    """The 2-norm condition number of a symmetric positive semidefinite matrix, from its eigenvalues.

    ``inf`` when the smallest eigenvalue is not positive. A third of the cost of
    ``numpy.linalg.cond`` (an SVD) for the Gram matrices of Eq. (22).
    """
    values = np.linalg.eigvalsh(matrix)
    if values.size == 0:
        return 1.0
    return float(values[-1] / values[0]) if values[0] > 0 else math.inf


def first_order_covariance(
    matrix: np.ndarray,
    residual: np.ndarray,
    norms: np.ndarray,
    free: np.ndarray,
    lam: float = 0.0,
    known_scale: bool = False,
) -> np.ndarray | None:
    """Return the (p, p) first-order covariance of ``theta``, or None when it cannot be estimated.

    Parameters
    ----------
    matrix : (q, p) numpy.ndarray
        ``A``: the weighted system with unit columns.
    residual : (q,) numpy.ndarray
        ``A z - b`` at the solution.
    norms : (p,) numpy.ndarray
        The column norms ``D`` (``theta = theta0 + z / D``).
    free : (p,) numpy.ndarray of bool
        The groups not on an active bound.
    lam : float, default 0
        The Tikhonov weight.
    known_scale : bool, default False
        True when the weights are the covariance of ``r`` (``sigma = 1``).

    Returns
    -------
    (p, p) numpy.ndarray or None
        None when no group is free, the free columns are rank-deficient without
        regularization, or no equation is left to estimate ``sigma`` from.
    """
    p = matrix.shape[1]
    index = np.flatnonzero(free)
    if index.size == 0:
        return None
    columns = matrix[:, index]
    gram = columns.T @ columns
    hessian = gram + lam * np.eye(index.size)
    # One symmetric eigendecomposition gives both the condition number and H^{-1}.
    try:
        values, vectors = np.linalg.eigh(hessian)
    except np.linalg.LinAlgError:
        return None
    if not (np.all(np.isfinite(values)) and values[0] > 0 and values[-1] / values[0] <= COVARIANCE_CONDITION_LIMIT):
        return None
    inverse = (vectors / values) @ vectors.T
    # Without regularization H = A^T A, so H^{-1} A^T A H^{-1} = H^{-1} and df = p.
    sandwich = inverse if lam == 0 else inverse @ gram @ inverse
    unit = 1.0  # sigma's scale, taken out before squaring: a residual of 1e-300 would square to 0
    if known_scale:
        variance = 1.0
    else:
        df = float(index.size) if lam == 0 else float(np.trace(inverse @ gram))
        spare = matrix.shape[0] - df
        if spare <= SIGMA_SPARE_MIN:
            return None
        unit = float(np.abs(residual).max()) or 1.0
        variance = float((residual / unit) @ (residual / unit)) / spare
    spread = unit / norms[index]
    covariance = np.zeros((p, p))
    covariance[np.ix_(index, index)] = variance * sandwich * np.outer(spread, spread)
    return readonly((covariance + covariance.T) / 2.0)
