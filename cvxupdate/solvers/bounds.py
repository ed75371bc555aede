"""Bounds on the group values ``theta``, and which of them a solution touches.

``bounds=`` takes an absolute pair ``(lower, upper)`` or one of the helpers of
this module, resolved against the model's nominal values ``theta0``:

- :func:`relative`: ``theta`` within a fraction of ``theta0`` (``relative(0.5)``: +-50 %);
- :func:`physical`: every group value non-negative, or above a fraction of its nominal.

Examples
--------
>>> import cvxupdate as cu
>>> cu.resolve_bounds(cu.bounds.relative(0.5), [10.0, 4.0])
(array([5., 2.]), array([15.,  6.]))
>>> cu.resolve_bounds(cu.bounds.physical(0.01), [10.0, 4.0])
(array([0.1 , 0.04]), array([inf, inf]))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._linalg._checks import finite_vector, readonly, real_array, real_scalar
from ..errors import BoundsError

__all__ = [
    "SIGNS",
    "Bounds",
    "RelativeBounds",
    "active_bounds",
    "apply_sign",
    "check_sign",
    "physical",
    "relative",
    "resolve_bounds",
    "snap_to_bounds",
    "value_tolerance",
]

#: What ``sign=`` accepts (besides None): the sign of every change ``s = theta - theta0``.
SIGNS = ("nonpositive", "nonnegative")


#: What ``bounds=`` accepts: None, ``(lower, upper)`` with scalars, (p,) arrays or None,
#: or a :class:`RelativeBounds` from :func:`relative` / :func:`physical`.
Bounds = Any


@dataclass(frozen=True)
class RelativeBounds:
    """Bounds given as fractions of the nominal values, resolved by :func:`resolve_bounds`.

    ``lower = theta0 - below * |theta0|`` and ``upper = theta0 + above * |theta0|``;
    a side given as None is free; with ``minimum``, ``lower = minimum * |theta0|``.
    Made by :func:`relative` and :func:`physical`.
    """

    below: float | None
    above: float | None
    minimum: float | None = None

    def __post_init__(self) -> None:
        for side in ("below", "above", "minimum"):
            value = getattr(self, side)
            if value is None:
                continue
            number = real_scalar(value, f"relative bound {side!r}", BoundsError, low=0.0, hint="or None")
            object.__setattr__(self, side, number)

    def resolve(self, nominal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(lower, upper)`` for these nominal values."""
        scale = np.abs(nominal)
        lower = np.full(nominal.shape, -np.inf) if self.below is None else nominal - self.below * scale
        if self.minimum is not None:
            lower = self.minimum * scale
        upper = np.full(nominal.shape, np.inf) if self.above is None else nominal + self.above * scale
        return lower, upper


def relative(
    fraction: float | None = None, *, below: float | None = None, above: float | None = None
) -> RelativeBounds:
    """Bounds ``theta0 - below |theta0| <= theta <= theta0 + above |theta0|``.

    Parameters
    ----------
    fraction : float, optional
        Both sides at once: ``relative(0.5)`` keeps every group within +-50 % of
        its nominal value.
    below, above : float, optional
        One side each (override ``fraction``); None leaves that side free.

    Returns
    -------
    RelativeBounds
        For ``bounds=`` of :func:`cvxupdate.update` and :func:`cvxupdate.solve`.

    Raises
    ------
    BoundsError
        If a fraction is negative, not finite or not a number, or none is given.
    """
    below = fraction if below is None else below
    above = fraction if above is None else above
    if below is None and above is None:
        raise BoundsError("relative() needs a fraction, or below= and/or above=")
    return RelativeBounds(below, above)


def physical(minimum: float = 0.0) -> RelativeBounds:
    """Keep every group value physically realizable: ``theta_j >= minimum * |theta0_j|``.

    Parameters
    ----------
    minimum : float, default 0
        The smallest admissible value as a fraction of the nominal one: 0 keeps
        every stiffness non-negative, 0.01 above 1 % of its nominal value.

    Returns
    -------
    RelativeBounds

    Raises
    ------
    BoundsError
        If ``minimum`` is not in ``[0, 1]``.
    """
    if isinstance(minimum, bool) or not isinstance(minimum, (int, float, np.integer, np.floating)):
        raise BoundsError(f"physical(minimum) must be a number in [0, 1], got {minimum!r}")
    if not 0.0 <= minimum <= 1.0:
        raise BoundsError(f"physical(minimum) must be in [0, 1] (a fraction of the nominal value), got {minimum!r}")
    return RelativeBounds(below=None, above=None, minimum=float(minimum))


def resolve_bounds(bounds: Bounds, nominal: Any, names: Sequence[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(lower, upper)`` arrays on ``theta``, with ``-inf`` / ``inf`` for free sides.

    Parameters
    ----------
    bounds : None, (lower, upper) or RelativeBounds
        Each side a scalar, a (p,) array, or None; None and infinite entries
        leave that side free. :func:`relative` and :func:`physical` give bounds
        relative to ``nominal``.
    nominal : (p,) array_like
        ``theta0``; its length, and its values for relative bounds.
    names : sequence of str, optional
        Group names for error messages; ``k1 ... kp`` when omitted.

    Returns
    -------
    lower, upper : (p,) numpy.ndarray
        ``-inf`` and ``inf`` on free sides.

    Raises
    ------
    BoundsError
        If ``bounds`` is not a pair, a side has the wrong length, is complex or
        contains NaN, a lower bound is ``+inf`` or an upper bound ``-inf``, or a
        lower bound exceeds its upper bound (infeasible).
    """
    nominal = finite_vector(nominal, "nominal", BoundsError)
    p = nominal.shape[0]
    if names is None:
        names = tuple(f"k{j + 1}" for j in range(p))
    elif isinstance(names, str):
        raise BoundsError(f"names must be a sequence of group names, got {names!r}")
    else:
        try:
            names = tuple(str(name) for name in names)
        except TypeError:
            raise BoundsError(f"names must be a sequence of group names, got {names!r}") from None
    if len(names) != p:
        raise BoundsError(f"names has {len(names)} entries for {p} groups")
    if bounds is None:
        return np.full(p, -np.inf), np.full(p, np.inf)
    if isinstance(bounds, RelativeBounds):
        return bounds.resolve(nominal)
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


def check_sign(sign: Any) -> str | None:
    """Return ``sign`` if it is None or one of :data:`SIGNS`, else raise BoundsError."""
    if sign is not None and (not isinstance(sign, str) or sign not in SIGNS):
        raise BoundsError(f"unknown sign {sign!r}; choose None or one of {list(SIGNS)}")
    return sign


def apply_sign(
    sign: str | None, lower: np.ndarray, upper: np.ndarray, nominal: np.ndarray, names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Intersect ``(lower, upper)`` with a sign constraint on ``s = theta - theta0``.

    ``"nonpositive"`` (damage only lowers stiffness) is ``theta <= theta0``,
    ``"nonnegative"`` is ``theta >= theta0``.

    Raises
    ------
    BoundsError
        On an unknown sign, or bounds that exclude the nominal value, named per group.
    """
    if check_sign(sign) is None:
        return lower, upper
    if sign == "nonpositive":
        conflict, side, values = lower > nominal, "lower", lower
        upper = np.minimum(upper, nominal)
    else:
        conflict, side, values = upper < nominal, "upper", upper
        lower = np.maximum(lower, nominal)
    if np.any(conflict):
        detail = ", ".join(
            f"{names[int(j)]}: {side} {values[j]:.6g} vs nominal {nominal[j]:.6g}" for j in np.flatnonzero(conflict)
        )
        relation = "<=" if sign == "nonpositive" else ">="
        raise BoundsError(
            f"sign={sign!r} (theta {relation} theta0) conflicts with the {side} bounds ({detail}); "
            "the constraints are infeasible"
        )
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


def snap_to_bounds(
    theta: np.ndarray, lower: np.ndarray, upper: np.ndarray, tolerance: Any
) -> tuple[np.ndarray, np.ndarray]:
    """Put every value within ``tolerance`` of a bound on that bound; return it and :func:`active_bounds`.

    The one rule by which every path reports an active bound: an interior-point
    or iterative solution approaches an active bound from inside, and a value
    that close to it is reported on it. The caller states what "close" means in
    its own terms: :func:`cvxupdate.solve` by the change of ``L s`` against
    ``||r||`` (``ACTIVE_RESIDUAL_RTOL``), the iterative methods by
    :func:`value_tolerance`.

    Returns
    -------
    theta : (p,) numpy.ndarray
        A new array, read-only.
    active : (p,) numpy.ndarray of int8
        ``-1`` on a lower bound, ``+1`` on an upper bound, ``0`` elsewhere.
    """
    active = active_bounds(theta, lower, upper, tolerance)
    snapped = np.where(active == -1, lower, np.where(active == 1, upper, theta))
    return readonly(snapped), active


def value_tolerance(theta: np.ndarray, rtol: float, scale: Any = 1.0) -> np.ndarray:
    """``rtol * max(|theta|, scale)``: how close to a bound an iterative method's value counts as on it."""
    return rtol * np.maximum(np.abs(theta), scale)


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
