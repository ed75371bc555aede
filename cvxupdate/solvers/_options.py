"""The options of one solve of ``L s = r``, read and checked once.

:func:`cvxupdate.solve`, :func:`cvxupdate.update` and :func:`cvxupdate.monte_carlo`
take the same keywords; each turns them into one :class:`SolveOptions` before
any work, and the solve paths receive only that object. The keywords and their
defaults are those of :func:`cvxupdate.solve`'s signature (``SOLVE_KEYWORDS``),
so no list of them is kept anywhere else.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from .._defaults import PSD_EPS_LIMIT
from .._linalg._checks import real_scalar
from ..errors import BoundsError, OptionError
from ..model._parameterized import ParameterizedModel
from ._solver_options import check_solver_options
from .bounds import Bounds, apply_sign, check_sign, resolve_bounds
from .regularization import Regularization, resolve_regularization
from .weights import Weights, resolve_weights

__all__ = [
    "METHODS",
    "SolveOptions",
    "bounded_box",
    "check_method",
    "check_method_takes_bounds",
    "check_psd",
    "check_solver_options",
    "read_solve_options",
]

#: The solve methods :func:`cvxupdate.solve` and :func:`cvxupdate.update` accept.
METHODS = ("normal", "lstsq", "cvxpy")


@dataclass(frozen=True)
class SolveOptions:
    """Checked options of one solve (see :func:`cvxupdate.solve` for their meaning).

    Attributes
    ----------
    method : {"normal", "lstsq", "cvxpy"}
    bounds : Bounds
        As given: bounds are resolved against the model's nominal values and
        names when the system is solved.
    solver_options : mapping
        Keyword arguments for ``cvxpy.Problem.solve`` (read-only; empty for the
        other methods).
    weights : Weights or None
    regularization : Regularization or None
        The kind and ``lam`` (a number or a rule).
    sign : {None, "nonpositive", "nonnegative"}
    psd : float or None
        The ``eps`` of ``K_R(theta) >= eps I``; None when the constraint is off.
    """

    method: str = "normal"
    bounds: Bounds = None
    solver_options: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    weights: Weights | None = None
    regularization: Regularization | None = None
    sign: str | None = None
    psd: float | None = None


def read_solve_options(
    method: Any, keywords: Mapping[str, Any], model: ParameterizedModel | None = None
) -> SolveOptions:
    """Check the options of a solve and return them as one :class:`SolveOptions`.

    ``keywords`` holds every keyword of :func:`cvxupdate.solve` (its defaults
    filled in by :func:`cvxupdate.solvers._solve.solve_options`). Each option is
    checked here, in the order of 0.1: the bounds and ``sign`` first (against
    ``model``'s nominal values and names, when it is given; without a model
    only the sign's name), then the weights, the regularization and ``psd``,
    then what the method does not take, then ``solver_options``.

    Raises
    ------
    BoundsError
        On malformed or infeasible bounds, an unknown ``sign``, or bounds with a
        method that cannot honour them.
    DataError
        On malformed weights.
    OptionError
        On an unknown method, a bad ``solver_options``, ``regularization``,
        ``lam`` or ``psd``, or an option the method does not take.
    """
    check_method(method)
    bounds, sign, solver_options = keywords["bounds"], keywords["sign"], keywords["solver_options"]
    box = None
    if model is None:
        check_sign(sign)
    else:
        box = bounded_box(bounds, sign, model)
    weighting = resolve_weights(keywords["weights"])
    regular = resolve_regularization(keywords["regularization"], keywords["lam"])
    eps = check_psd(keywords["psd"], model)
    if box is not None:
        check_method_takes_bounds(method, *box)
    if method != "cvxpy":
        if regular is not None and regular.kind == "l1":
            raise OptionError(f"regularization='l1' needs method='cvxpy', not {method!r}")
        if eps is not None:
            raise OptionError(f"psd= (the LMI K_R(theta) >= eps I) needs method='cvxpy', not {method!r}")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise OptionError(f"solver_options must be a mapping of keyword arguments, got {type(solver_options).__name__}")
    if method != "cvxpy" and solver_options:
        raise OptionError(f"solver_options are for method='cvxpy', not {method!r}")
    return SolveOptions(
        method=method,
        bounds=bounds,
        solver_options=MappingProxyType(check_solver_options(solver_options or {})),
        weights=weighting,
        regularization=regular,
        sign=sign,
        psd=eps,
    )


def bounded_box(bounds: Bounds, sign: str | None, model: ParameterizedModel) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` on theta from ``bounds=`` and ``sign=`` against the model (BoundsError when malformed)."""
    lower, upper = resolve_bounds(bounds, model.nominal, model.names)
    return apply_sign(sign, lower, upper, model.nominal, model.names)


def check_method_takes_bounds(method: str, lower: np.ndarray, upper: np.ndarray) -> None:
    """Raise BoundsError when a finite bound (or a sign) is given to a method that cannot honour it."""
    if method != "cvxpy" and bool(np.any(np.isfinite(lower)) or np.any(np.isfinite(upper))):
        raise BoundsError(f"method {method!r} does not take bounds or sign=; use method='cvxpy' for bounded updates")


def check_method(method: Any) -> str:
    """Return ``method`` if it names a solve method, else raise OptionError."""
    if not isinstance(method, str) or method not in METHODS:
        raise OptionError(f"unknown method {method!r}; choose one of {list(METHODS)}")
    return method


def check_psd(psd: Any, model: ParameterizedModel | None = None) -> float | None:
    """Return the ``eps`` of ``psd=`` (``True`` is 0), or None when the constraint is off.

    ``eps`` must be a finite number ``>= 0``; with ``model``, also at most
    ``PSD_EPS_LIMIT`` times its largest nominal stiffness coefficient (a margin
    that large asks the update to stiffen the model by as much, and its LMI
    is beyond what the solver can pose in double precision).

    Raises
    ------
    OptionError
        Naming ``psd`` and the range it must lie in.
    """
    if psd is None or isinstance(psd, (bool, np.bool_)):
        return 0.0 if psd else None
    eps = real_scalar(psd, "psd", OptionError, low=0.0, expected="False, True, or eps >= 0 (K_R(theta) >= eps I)")
    if model is not None and eps > 0:
        scale = float(abs(model.stiffness()).max())
        if scale > 0 and eps > PSD_EPS_LIMIT * scale:
            raise OptionError(
                f"psd={eps:g} is out of range: eps must be at most {PSD_EPS_LIMIT:g} x the largest nominal "
                f"stiffness coefficient ({scale:g}), i.e. <= {PSD_EPS_LIMIT * scale:g}; psd= is a margin that "
                "keeps K_R(theta) definite, not a stiffness to reach"
            )
    return eps
