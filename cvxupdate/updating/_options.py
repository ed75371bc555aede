"""The options of :func:`cvxupdate.update`, read and checked once into :class:`UpdateOptions`.

The keywords of :func:`update_options` are those of :func:`cvxupdate.update`
(:data:`UPDATE_KEYWORDS`); the problem file's ``[update]`` table takes exactly
these, and the solve keywords among them go into one
:class:`~cvxupdate.solve._options.SolveOptions`.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import OptionError
from ..reduction._base import ReductionSpec
from ..result import DYNAMIC_RESIDUAL, canonical_method
from ..solve._options import METHODS, SolveOptions, solve_options
from ..solve.bounds import Bounds

__all__ = [
    "DYNAMIC_RESIDUAL",
    "UPDATE_KEYWORDS",
    "UPDATE_METHODS",
    "UpdateOptions",
    "check_iteration",
    "update_options",
]

#: The methods :func:`cvxupdate.update` accepts: the stacked-system solves of
#: :func:`cvxupdate.solve`, and the modal dynamic residual.
UPDATE_METHODS = (*METHODS, DYNAMIC_RESIDUAL)


@dataclass(frozen=True)
class UpdateOptions:
    """Checked options of one :func:`cvxupdate.update` call (see there for their meaning).

    Attributes
    ----------
    method : str
        One of :data:`UPDATE_METHODS`, in its one spelling.
    reduction, assembly, backend
        As given: each is checked by the stage that uses it
        (:func:`cvxupdate.reduction.resolve_reduction`, :func:`cvxupdate.build_system`,
        :func:`cvxupdate.factorize`).
    iterate : bool
    tol : float
    max_iter : int
    bounds : Bounds
        As given (resolved against the model by the solve).
    solve : SolveOptions or None
        The options of the stacked-system solve; None for the dynamic residual.
    """

    method: str
    reduction: ReductionSpec
    iterate: bool
    tol: float
    max_iter: int
    assembly: str
    backend: str
    bounds: Bounds
    solve: SolveOptions | None


def update_options(
    *,
    reduction: ReductionSpec = "guyan",
    method: str = "normal",
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
    iterate: bool = False,
    tol: float = 1e-10,
    max_iter: int = 50,
    weights: Any = None,
    regularization: str | None = None,
    lam: Any = None,
    sign: str | None = None,
    psd: bool | float = False,
    assembly: str = "auto",
    backend: str = "auto",
) -> UpdateOptions:
    """Check the keywords of :func:`cvxupdate.update` once; return them as :class:`UpdateOptions`.

    Raises
    ------
    OptionError
        On an unknown method, a bad ``iterate``, ``tol`` or ``max_iter``, an
        option the method does not take, or a bad solve option (see
        :func:`cvxupdate.solve`).
    DataError, BoundsError
        On malformed weights or an unknown ``sign``.
    """
    tol, max_iter = check_iteration(tol, max_iter)
    if not isinstance(iterate, bool):
        raise OptionError(f"iterate must be True or False, got {iterate!r}")
    method = canonical_method(method)
    if not (isinstance(method, str) and method in UPDATE_METHODS):
        raise OptionError(f"unknown method {method!r}; choose one of {list(UPDATE_METHODS)}")
    common = {"method": method, "reduction": reduction, "iterate": iterate, "tol": tol, "max_iter": max_iter}
    if method == DYNAMIC_RESIDUAL:
        _reject_for_dynamic_residual(
            weights=weights,
            regularization=regularization,
            lam=lam,
            sign=sign,
            psd=psd,
            reduction=reduction,
            assembly=assembly,
            backend=backend,
            iterate=iterate,
            solver_options=solver_options,
        )
        return UpdateOptions(**common, assembly=assembly, backend=backend, bounds=bounds, solve=None)
    solve = solve_options(
        method,
        bounds=bounds,
        solver_options=solver_options,
        weights=weights,
        regularization=regularization,
        lam=lam,
        sign=sign,
        psd=psd,
    )
    return UpdateOptions(**common, assembly=assembly, backend=backend, bounds=bounds, solve=solve)


#: The keywords of :func:`cvxupdate.update` (and of a problem file's ``[update]`` table).
UPDATE_KEYWORDS = tuple(
    name
    for name, parameter in inspect.signature(update_options).parameters.items()
    if parameter.kind is inspect.Parameter.KEYWORD_ONLY
)


def check_iteration(tol: Any, max_iter: Any) -> tuple[float, int]:
    """Validate the stopping rule of an iterative update; return ``(tol, max_iter)``.

    Raises
    ------
    OptionError
        If ``tol`` is not a positive finite number or ``max_iter`` not a positive integer.
    """
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating, np.integer)) or not 0 < tol < math.inf:
        raise OptionError(f"tol must be a positive number (a relative change of theta), got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise OptionError(f"max_iter must be a positive integer, got {max_iter!r}")
    return float(tol), int(max_iter)


def _reject_for_dynamic_residual(
    *,
    weights: Any,
    regularization: Any,
    lam: Any,
    sign: Any,
    psd: Any,
    reduction: Any,
    assembly: Any,
    backend: Any,
    iterate: bool,
    solver_options: Any,
) -> None:
    """The options of the stacked system that the dynamic residual does not take, named."""
    convex = {"weights": weights, "regularization": regularization, "lam": lam, "sign": sign, "psd": psd}
    given = sorted(name for name, value in convex.items() if value is not None and value is not False)
    if given:
        raise OptionError(
            f"{given} are options of the stacked-system methods {list(METHODS)}, not of {DYNAMIC_RESIDUAL!r}"
        )
    unused = [
        f"{name}={value!r}"
        for name, value, default in (
            ("reduction", reduction, "guyan"),
            ("assembly", assembly, "auto"),
            ("backend", backend, "auto"),
        )
        if not (isinstance(value, str) and value == default)
    ]
    if unused:
        raise OptionError(
            f"{', '.join(unused)}: method='dynamic-residual' builds no TAM and no L (it expands the modes "
            "dynamically and factors K - lambda M with SuperLU); leave these at their defaults"
        )
    if iterate:
        raise OptionError("iterate=True rebuilds a reduction; method='dynamic-residual' uses none (it iterates itself)")
    if solver_options:
        raise OptionError("solver_options are for method='cvxpy', not 'dynamic-residual'")
