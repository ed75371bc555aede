"""The options of :func:`cvxupdate.update`, read and checked once into :class:`UpdateOptions`.

The keywords are those of :func:`cvxupdate.update`'s signature (``UPDATE_KEYWORDS``,
the one list of them); the problem file's ``[update]`` table takes exactly
these, and the solve keywords among them go into one
:class:`~cvxupdate.solvers._options.SolveOptions`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .._linalg._checks import flag, integer_scalar, real_scalar
from ..errors import OptionError
from ..model._parameterized import ParameterizedModel
from ..reduction._base import ReductionSpec
from ..result import DYNAMIC_RESIDUAL, canonical_method
from ..solvers._options import METHODS, SolveOptions
from ..solvers._solve import SOLVE_KEYWORDS, solve_options
from ..solvers.bounds import Bounds

__all__ = ["DYNAMIC_RESIDUAL", "UPDATE_METHODS", "UpdateOptions", "check_iteration", "read_update_options"]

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


def read_update_options(
    keywords: Mapping[str, Any], defaults: Mapping[str, Any], model: ParameterizedModel | None = None
) -> UpdateOptions:
    """Check the keywords of :func:`cvxupdate.update` once; return them as :class:`UpdateOptions`.

    Parameters
    ----------
    keywords : mapping
        Every keyword of :func:`cvxupdate.update` (its signature is the one
        list of them, ``cvxupdate.updating._update.UPDATE_KEYWORDS``).
    defaults : mapping
        Their defaults (``UPDATE_DEFAULTS``): the dynamic residual refuses a
        reduction, assembly or backend other than these.
    model : ParameterizedModel, optional
        Bounds and ``sign`` are checked against its nominal values and names.

    Raises
    ------
    OptionError
        On an unknown method, a bad ``iterate``, ``tol`` or ``max_iter``, an
        option the method does not take, or a bad solve option (see
        :func:`cvxupdate.solve`).
    DataError, BoundsError
        On malformed weights or an unknown ``sign``.
    """
    tol, max_iter = check_iteration(keywords["tol"], keywords["max_iter"])
    iterate = keywords["iterate"]
    iterate = flag(iterate, "iterate", OptionError)
    method = canonical_method(keywords["method"])
    if not (isinstance(method, str) and method in UPDATE_METHODS):
        raise OptionError(f"unknown method {method!r}; choose one of {list(UPDATE_METHODS)}")
    elimination = keywords["elimination"]
    if not (isinstance(elimination, str) and elimination == defaults["elimination"]):
        raise OptionError(
            f"elimination={elimination!r} is an option of the exact path (reduction='dynamic'), not of "
            "the stacked-system fit or the dynamic residual"
        )
    solve_keywords = {name: keywords[name] for name in SOLVE_KEYWORDS}
    if method == DYNAMIC_RESIDUAL:
        _reject_for_dynamic_residual(keywords, defaults)
        solve = None
    else:
        solve = solve_options(method, solve_keywords, model)
    return UpdateOptions(
        method=method,
        reduction=keywords["reduction"],
        iterate=iterate,
        tol=tol,
        max_iter=max_iter,
        assembly=keywords["assembly"],
        backend=keywords["backend"],
        bounds=keywords["bounds"],
        solve=solve,
    )


def check_iteration(tol: Any, max_iter: Any) -> tuple[float, int]:
    """Validate the stopping rule of an iterative update; return ``(tol, max_iter)``.

    Raises
    ------
    OptionError
        If ``tol`` is not a positive finite number or ``max_iter`` not a positive integer.
    """
    tol = real_scalar(
        tol, "tol", OptionError, low=0.0, low_open=True, expected="a positive number (a relative change of theta)"
    )
    return tol, integer_scalar(max_iter, "max_iter", OptionError, low=1, expected="a positive integer")


def _reject_for_dynamic_residual(keywords: Mapping[str, Any], defaults: Mapping[str, Any]) -> None:
    """The options of the stacked system that the dynamic residual does not take, named."""
    # Every solve option but the bounds (the dynamic residual honours them) and solver_options (cvxpy's, below).
    convex = [name for name in SOLVE_KEYWORDS if name not in ("bounds", "solver_options")]
    given = sorted(name for name in convex if keywords[name] is not None and keywords[name] is not False)
    if given:
        methods = list(METHODS)
        raise OptionError(f"{given} are options of the stacked-system methods {methods}, not of {DYNAMIC_RESIDUAL!r}")
    unused = [
        f"{name}={keywords[name]!r}"
        for name in ("reduction", "assembly", "backend")
        if not (isinstance(keywords[name], str) and keywords[name] == defaults[name])
    ]
    if unused:
        raise OptionError(
            f"{', '.join(unused)}: method='dynamic-residual' builds no TAM and no L (it expands the modes "
            "dynamically and factors K - lambda M with SuperLU); leave these at their defaults"
        )
    if keywords["iterate"]:
        raise OptionError("iterate=True rebuilds a reduction; method='dynamic-residual' uses none (it iterates itself)")
    if keywords["solver_options"]:
        raise OptionError("solver_options are for method='cvxpy', not 'dynamic-residual'")
