"""Bounds on the group values ``theta``, and which of them a solution touches."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._checks import finite_vector, readonly, real_array
from .errors import BoundsError

__all__ = ["Bounds", "active_bounds", "resolve_bounds"]

#: What ``bounds=`` accepts: None, or ``(lower, upper)`` with scalars, (p,) arrays or None.
Bounds = Any


def resolve_bounds(bounds: Bounds, nominal: Any, names: Sequence[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(lower, upper)`` arrays on ``theta``, with ``-inf`` / ``inf`` for free sides.

    Parameters
    ----------
    bounds : None or (lower, upper)
        Each side a scalar, a (p,) array, or None; None and infinite entries
        leave that side free.
    nominal : (p,) array_like
        ``theta0``; only its length is used.
    names : sequence of str, optional
        Group names for error messages; ``k1 ... kp`` when omitted.

    Raises
    ------
    BoundsError
        If ``bounds`` is not a pair, a side has the wrong length, is complex or
        contains NaN, a lower bound is ``+inf`` or an upper bound ``-inf``, or a
        lower bound exceeds its upper bound (infeasible).
    """
    p = finite_vector(nominal, "nominal", BoundsError).shape[0]
    if names is None:
        names = tuple(f"k{j + 1}" for j in range(p))
    else:
        try:
            names = tuple(str(name) for name in (None if isinstance(names, str) else names))
        except TypeError:
            raise BoundsError(f"names must be a sequence of group names, got {names!r}") from None
    if len(names) != p:
        raise BoundsError(f"names has {len(names)} entries for {p} groups")
    if bounds is None:
        return np.full(p, -np.inf), np.full(p, np.inf)
    if not isinstance(bounds, (tuple, list, np.ndarray)) or len(bounds) != 2:
        raise BoundsError(f"bounds must be None or a pair (lower, upper), got {bounds!r}")
    lower = _side(bounds[0], "lower", -np.inf, p)
    upper = _side(bounds[1], "upper", np.inf, p)
    if np.any(lower == np.inf):
        raise BoundsError(f"lower bound is +inf for groups {_names(lower == np.inf, names)}")
    if np.any(upper == -np.inf):
        raise BoundsError(f"upper bound is -inf for groups {_names(upper == -np.inf, names)}")
    crossed = lower > upper
    if np.any(crossed):
        detail = ", ".join(f"{names[j]}: lower {lower[j]:.6g} > upper {upper[j]:.6g}" for j in np.flatnonzero(crossed))
        raise BoundsError(f"bounds are infeasible ({detail}); each lower bound must not exceed its upper bound")
    return lower, upper


def active_bounds(theta: np.ndarray, lower: np.ndarray, upper: np.ndarray, tolerance: Any = 0.0) -> np.ndarray:
    """Return ``-1`` where ``theta`` is on its lower bound, ``+1`` on its upper, ``0`` elsewhere.

    The same convention as ``scipy.optimize.lsq_linear``'s ``active_mask``.

    Parameters
    ----------
    theta, lower, upper : (p,) numpy.ndarray
    tolerance : float or (p,) numpy.ndarray, default 0
        How close to a bound counts as on it.
    """
    mask = np.zeros(theta.shape[0], dtype=np.int8)
    mask[theta <= lower + tolerance] = -1
    mask[theta >= upper - tolerance] = 1
    return readonly(mask)


def _side(spec: Any, side: str, free: float, p: int) -> np.ndarray:
    if spec is None:
        return np.full(p, free)
    values = real_array(spec, f"{side} bound", BoundsError, f"must be a number, a length-{p} array or None")
    if values.ndim == 0:
        values = np.full(p, float(values))
    if values.shape != (p,):
        raise BoundsError(f"{side} bound has shape {values.shape}; give a scalar or one value per group ({p})")
    if np.any(np.isnan(values)):
        raise BoundsError(
            f"{side} bound contains NaN at index {np.flatnonzero(np.isnan(values))[0]}; use None or inf for a free side"
        )
    return values


def _names(mask: np.ndarray, names: tuple[str, ...]) -> list[str]:
    return [names[j] for j in np.flatnonzero(mask)]
