"""Regularization of ``L s = r``: Tikhonov toward the nominal model, and L1 for sparse changes.

Both are posed on the column-scaled unknowns ``z = D s``, ``D = diag(||W^(1/2) L_j||)``,
so that ``lam`` does not depend on the units of the groups:

- ``"tikhonov"``: ``min ||W^(1/2) (L s - r)||^2 + lam ||D s||^2`` (Tikhonov; Hansen,
  *Rank-Deficient and Discrete Ill-Posed Problems*, SIAM 1998, Ch. 5); ``lam -> 0``
  is the plain fit, ``lam -> inf`` keeps the nominal model;
- ``"l1"``: ``min ||W^(1/2) (L s - r)||^2 + lam c ||s / theta0||_1`` (a weighted
  lasso; Tibshirani 1996) on the *relative* changes, whose solution changes few
  groups: damage localization when ``q < p``. ``c`` normalizes the weights
  ``c / (D_j |theta0_j|)`` of the scaled unknowns to a mean of 1. A relative
  penalty keeps poorly observed groups (small ``D_j``) from absorbing the noise
  with large relative changes.

``lam`` is a number, or chosen by a rule:

- ``"gcv"``: generalized cross-validation, the minimum of
  ``||A z - b||^2 / (q - df)^2`` (Golub, Heath & Wahba 1979), with ``df`` the trace
  of the influence matrix for Tikhonov and the number of changed groups for L1
  (Zou, Hastie & Tibshirani 2007);
- ``"lcurve"``: the corner (largest curvature) of ``(log ||A z - b||, log ||z||)``
  (Hansen & O'Leary 1993);
- ``"discrepancy"`` or :func:`discrepancy`: the largest ``lam`` whose residual
  does not exceed the noise, ``||A z - b|| <= tau * sigma * sqrt(q)`` (Morozov);
  ``"discrepancy"`` alone needs ``weights=cu.weights.covariance(...)`` (then ``sigma = 1``).

For Tikhonov the rules use the closed form on the singular values of ``A``
without constraints; with bounds, sign or PSD constraints the chosen ``lam`` is
then used in the constrained problem. For L1 each ``lam`` of the curve is a
re-solve of the compiled convex problem with the constraints.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from .._defaults import (
    DISCREPANCY_LOG_LAM_XTOL,
    GCV_SPARE_MIN,
    L1_CURVE_DECADES,
    L1_CURVE_POINTS,
    TIKHONOV_CURVE_DECADES,
    TIKHONOV_CURVE_POINTS,
)
from .._linalg._checks import describe, real_scalar
from ..errors import OptionError

__all__ = ["LAM_RULES", "REGULARIZATIONS", "Discrepancy", "discrepancy"]

#: What ``regularization=`` accepts (besides None).
REGULARIZATIONS = ("tikhonov", "l1")


#: The automatic choices of ``lam``.
LAM_RULES = ("gcv", "lcurve", "discrepancy")


@dataclass(frozen=True)
class Discrepancy:
    """The discrepancy principle with a known noise level; made by :func:`discrepancy`."""

    noise: float
    tau: float = 1.0


def discrepancy(noise: float, tau: float = 1.0) -> Discrepancy:
    """Choose ``lam`` so that the weighted residual matches the noise: ``||A z - b|| = tau sigma sqrt(q)``.

    Parameters
    ----------
    noise : float
        ``sigma``: the standard deviation of the error of each (weighted) equation of ``r``.
    tau : float, default 1
        Safety factor (Morozov's ``tau >= 1``).

    Returns
    -------
    Discrepancy
        For ``lam=`` of :func:`cvxupdate.update`.
    """
    for name, value in (("noise", noise), ("tau", tau)):
        real_scalar(value, f"discrepancy {name}", OptionError, low=0.0, low_open=True)
    return Discrepancy(float(noise), float(tau))


@dataclass(frozen=True)
class Regularization:
    """A checked ``regularization=`` / ``lam=`` pair."""

    kind: str
    lam: float | str | Discrepancy

    @property
    def automatic(self) -> bool:
        """True when ``lam`` is chosen by a rule."""
        return not isinstance(self.lam, float)


def _finite(value: Any) -> bool:
    """``math.isfinite``, False for an integer too large for a float (instead of an OverflowError)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}... ({len(text)} characters)"


def resolve_regularization(regularization: Any, lam: Any) -> Regularization | None:
    """Check ``regularization`` and ``lam``; None when the fit is not regularized.

    ``lam`` defaults to ``"gcv"`` when a regularization is given.

    Raises
    ------
    SolverError
        On an unknown regularization or rule, a negative or non-finite ``lam``,
        or ``lam`` without a regularization.
    """
    if regularization is None:
        if lam is not None:
            raise OptionError(f"lam={describe(lam)} needs regularization='tikhonov' or 'l1'")
        return None
    if not isinstance(regularization, str) or regularization not in REGULARIZATIONS:
        raise OptionError(f"unknown regularization {regularization!r}; choose None or one of {list(REGULARIZATIONS)}")
    if lam is None:
        lam = "gcv"
    if isinstance(lam, str):
        if lam not in LAM_RULES:
            raise OptionError(f"unknown lam rule {lam!r}; give a number >= 0 or one of {list(LAM_RULES)}")
        return Regularization(regularization, lam)
    if isinstance(lam, Discrepancy):
        return Regularization(regularization, lam)
    hint = f"or a rule {list(LAM_RULES)} or cu.regularization.discrepancy(...)"
    return Regularization(regularization, real_scalar(lam, "lam", OptionError, low=0.0, hint=hint))


def discrepancy_target(rule: str | Discrepancy, n_equations: int, known_scale: bool) -> float:
    """The residual norm the discrepancy principle aims at."""
    if isinstance(rule, Discrepancy):
        return rule.tau * rule.noise * math.sqrt(n_equations)
    if not known_scale:
        raise OptionError(
            "lam='discrepancy' needs the noise level: pass lam=cu.regularization.discrepancy(sigma) with the "
            "standard deviation of each equation's error, or weights=cu.weights.covariance(C)"
        )
    return math.sqrt(n_equations)


def tikhonov_curve(matrix: np.ndarray, rhs: np.ndarray, lams: np.ndarray) -> dict[str, np.ndarray]:
    """Residual norm, solution norm and GCV function of ``min ||A z - b||^2 + lam ||z||^2`` for each lam.

    Closed form from the thin SVD ``A = U S V^T``: the filter factors are
    ``f_i = s_i^2 / (s_i^2 + lam)`` and ``df = sum f_i`` (Hansen 1998, Sec. 5.1 and 7.4).
    """
    u, values, _ = np.linalg.svd(matrix, full_matrices=False)
    beta = u.T @ rhs
    outside = max(float(rhs @ rhs - beta @ beta), 0.0)
    filters = values[None, :] ** 2 / (values[None, :] ** 2 + lams[:, None])
    residual = np.sqrt(np.sum(((1.0 - filters) * beta) ** 2, axis=1) + outside)
    safe = np.where(values > 0, values, 1.0)
    solution = np.linalg.norm(filters * beta / safe, axis=1)
    df = filters.sum(axis=1)
    spare = matrix.shape[0] - df
    with np.errstate(divide="ignore"):
        gcv = np.where(spare > GCV_SPARE_MIN, residual**2 / np.maximum(spare, 1e-300) ** 2, np.inf)
    return {"lam": lams, "residual_norm": residual, "solution_norm": solution, "df": df, "gcv": gcv}


def tikhonov_lam(
    matrix: np.ndarray, rhs: np.ndarray, rule: str | Discrepancy, known_scale: bool
) -> tuple[float, dict[str, np.ndarray]]:
    """Choose the Tikhonov ``lam`` by ``rule`` on the scaled, weighted system; return it and the curve."""
    largest = float(np.linalg.norm(matrix, 2)) ** 2 or 1.0
    lams = largest * np.logspace(*TIKHONOV_CURVE_DECADES, TIKHONOV_CURVE_POINTS)
    curve = tikhonov_curve(matrix, rhs, lams)
    if rule == "gcv":
        q, p = matrix.shape
        if q <= p:
            # With no spare equation the GCV function is flat at round-off: its minimum means nothing.
            raise OptionError(
                f"lam='gcv' needs more equations than groups (q = {q}, p = {p}): generalized cross-validation "
                "has no spare equation to validate with; give lam as a number, 'lcurve' or a discrepancy"
            )
        best = int(np.argmin(curve["gcv"]))
        low, high = np.log(lams[max(best - 1, 0)]), np.log(lams[min(best + 1, lams.size - 1)])

        def gcv(log_lam: float) -> float:
            return float(tikhonov_curve(matrix, rhs, np.array([math.exp(log_lam)]))["gcv"][0])

        found = scipy.optimize.minimize_scalar(gcv, bounds=(low, high), method="bounded")
        lam = math.exp(found.x) if found.fun <= curve["gcv"][best] else float(lams[best])
    elif rule == "lcurve":
        lam = float(lams[lcurve_corner(curve["residual_norm"], curve["solution_norm"])])
    else:
        target = discrepancy_target(rule, matrix.shape[0], known_scale)
        lam = _discrepancy_lam(lambda lam: _tikhonov_residual(matrix, rhs, lam), lams, curve, target)
    return lam, curve


def l1_lam(
    evaluate: Callable[[float], tuple[float, float, int]],
    largest: float,
    n_equations: int,
    rule: str | Discrepancy,
    known_scale: bool,
) -> tuple[float, dict[str, np.ndarray]]:
    """Choose the L1 ``lam`` by ``rule`` from re-solves ``evaluate(lam) -> (residual, ||z||_1, df)``.

    ``largest`` is ``2 ||W^{-1} A^T b||_inf``, above which the unconstrained solution is ``z = 0``.
    """
    lams = max(largest, 1e-300) * np.logspace(*L1_CURVE_DECADES, L1_CURVE_POINTS)
    values = np.array([evaluate(float(lam)) for lam in lams], dtype=np.float64)
    residual, penalty, df = values.T
    spare = n_equations - df
    with np.errstate(divide="ignore"):
        gcv = np.where(spare > 0, residual**2 / np.maximum(spare, 1e-300) ** 2, np.inf)
    curve = {"lam": lams, "residual_norm": residual, "solution_norm": penalty, "df": df, "gcv": gcv}
    if rule == "gcv":
        if not np.any(np.isfinite(gcv)):
            raise OptionError(
                "GCV is undefined: every lam of the curve leaves no spare equations (df >= q); give lam as a number"
            )
        lam = float(lams[int(np.argmin(gcv))])
    elif rule == "lcurve":
        lam = float(lams[lcurve_corner(residual, np.maximum(penalty, 1e-300))])
    else:
        target = discrepancy_target(rule, n_equations, known_scale)
        below = np.flatnonzero(residual <= target)
        lam = float(lams[below.max()]) if below.size else float(lams[0])
    return lam, curve


def lcurve_corner(residual: np.ndarray, solution: np.ndarray) -> int:
    """Index of the largest curvature of the curve ``(log residual, log solution)``, parametrized by log lam."""
    x, y = np.log(np.maximum(residual, 1e-300)), np.log(np.maximum(solution, 1e-300))
    dx, dy = np.gradient(x), np.gradient(y)
    ddx, ddy = np.gradient(dx), np.gradient(dy)
    speed = (dx**2 + dy**2) ** 1.5
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(speed > 1e-300, (dx * ddy - dy * ddx) / speed, -np.inf)
    curvature[[0, -1]] = -np.inf
    # The corner bends the curve toward the origin: the largest positive curvature.
    return int(np.argmax(curvature))


def _tikhonov_residual(matrix: np.ndarray, rhs: np.ndarray, lam: float) -> float:
    return float(tikhonov_curve(matrix, rhs, np.array([lam]))["residual_norm"][0])


def _discrepancy_lam(residual_of: Callable[[float], float], lams: np.ndarray, curve: dict, target: float) -> float:
    residual = curve["residual_norm"]
    if residual[0] >= target:
        return float(lams[0])  # even the least regularized fit does not reach the noise level
    if residual[-1] <= target:
        return float(lams[-1])
    above = int(np.flatnonzero(residual > target)[0])
    low, high = math.log(lams[above - 1]), math.log(lams[above])
    root = scipy.optimize.brentq(lambda t: residual_of(math.exp(t)) - target, low, high, xtol=DISCREPANCY_LOG_LAM_XTOL)
    return math.exp(root)
