"""Check ``solver_options`` against what cvxpy's ``Problem.solve`` and Clarabel accept, before any work.

cvxupdate builds the convex program itself and passes ``solver_options`` to
``Problem.solve``. Three kinds of key are accepted: ``solver`` (an installed
cvxpy solver), ``verbose`` and ``warm_start`` (cvxpy's), and the settings of the
solver. For Clarabel (the default) every key must be one of its settings
(``clarabel.DefaultSettings``) and its value of that setting's type; the
settings of other solvers are left to them (a rejection is an ``OptionError``
when the solver runs). Refused are cvxpy's own keywords that change what
problem is solved or how it is compiled (``gp``, ``qcp``, ``method``,
``requires_grad``, ``enforce_dpp``, ``canon_backend``, ...): they raised a
``KeyError`` or ``DGPError`` from cvxpy before.
"""

from __future__ import annotations

import difflib
import functools
import inspect
from collections.abc import Mapping
from typing import Any

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..errors import OptionError

__all__ = ["POSING_KEYWORDS", "check_solver_options"]

#: The keywords of ``Problem.solve`` that solver_options may hold; the solver's settings come on top.
_PASSED = ("solver", "verbose", "warm_start")

#: The matrices of the smallest problem Clarabel builds a solver for (to check settings).
_ZERO = sp.csc_matrix((1, 1))
_ONE = sp.csc_matrix(np.ones((1, 1)))

#: Clarabel's unsigned integer settings hold at most this (u32).
_CLARABEL_INT_MAX = 2**32 - 1

#: Clarabel's settings and their defaults (their types decide what a value must be).
_CLARABEL_DEFAULTS = {
    name: getattr(clarabel.DefaultSettings(), name)
    for name in dir(clarabel.DefaultSettings())
    if not name.startswith("_") and not callable(getattr(clarabel.DefaultSettings(), name))
}


def _posing_keywords() -> frozenset[str]:
    """cvxpy's own keywords of ``Problem.solve`` (its signature, so new ones are refused too) and ``method``.

    They change what is solved rather than how: the convex path poses its problem
    itself (``method`` was a KeyError from cvxpy, ``gp=True`` a DGPError).
    """
    try:
        names = set(inspect.signature(cp.Problem._solve).parameters) - {"self", "kwargs"}
    except (AttributeError, TypeError, ValueError):  # pragma: no cover - another cvxpy layout
        names = {"gp", "qcp", "requires_grad", "enforce_dpp", "ignore_dpp", "canon_backend", "solver_path"}
    return frozenset(names - set(_PASSED)) | {"method"}


@functools.cache
def _installed_solvers() -> tuple[str, ...]:
    """cvxpy's installed solvers, asked once (each ``cp.installed_solvers()`` tries to import every solver)."""
    return tuple(cp.installed_solvers())


#: The refused keywords, computed once.
POSING_KEYWORDS = _posing_keywords()


def check_solver_options(solver_options: Mapping[Any, Any]) -> dict[str, Any]:
    """Return ``solver_options`` as a dict after checking what can be checked before the solver.

    The keys must be strings and not cvxpy's posing keywords (:data:`POSING_KEYWORDS`);
    ``solver`` must name an installed cvxpy solver; ``verbose`` and ``warm_start``
    are booleans. For Clarabel (the default solver) every other key must be one of
    its settings, of its type: booleans for switches, integers in ``[0, 2**32)``
    for counts, numbers ``>= 0`` (not NaN) for the rest, tolerances finite and
    ``> 0``, ``max_step_fraction`` in ``(0, 1]``; then Clarabel itself judges the
    rest (the names of its methods) on a one-variable problem. Other solvers judge
    their own settings (a rejection is an OptionError when solving).

    Raises
    ------
    OptionError
        Naming ``solver_options`` and the key.
    """
    options = dict(solver_options)
    if not options:  # the common case: nothing to check (and no solver probed)
        return options
    for key in options:
        if not isinstance(key, str):
            raise OptionError(f"solver_options keys must be strings, got {key!r}")
    posing = sorted(set(options) & POSING_KEYWORDS)
    if posing:
        raise OptionError(
            f"solver_options {posing} would change how cvxpy poses the problem; cvxupdate poses it itself: "
            f"give only the solver's settings (and {list(_PASSED)})"
        )
    for key in ("verbose", "warm_start"):
        if key in options and not isinstance(options[key], (bool, np.bool_)):
            raise OptionError(f"solver_options[{key!r}] must be True or False, got {_shown(options[key])}")
    solver = options.get("solver", cp.CLARABEL)
    if not isinstance(solver, str) or solver.upper() not in _installed_solvers():
        raise OptionError(
            f"solver_options['solver'] = {solver!r} is not an installed cvxpy solver: {list(_installed_solvers())}"
        )
    if solver.upper() != cp.CLARABEL:
        return options
    if set(options) <= set(_PASSED):  # no Clarabel setting to check (the common case: no probe solver built)
        return options
    settings = clarabel.DefaultSettings()
    for key, value in options.items():
        if key in _PASSED:
            continue
        if key not in _CLARABEL_DEFAULTS:
            close = difflib.get_close_matches(key, list(_CLARABEL_DEFAULTS), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise OptionError(f"solver_options: {key!r} is not a setting of Clarabel{hint}")
        _check_clarabel_setting(key, value, _CLARABEL_DEFAULTS[key])
        try:
            setattr(settings, key, value)
        except (TypeError, ValueError, OverflowError) as exc:
            raise OptionError(f"Clarabel rejected solver_options[{key!r}] = {_shown(value)}: {exc}") from None
    settings.verbose = False
    try:  # Clarabel checks the rest (the names of its methods) when a solver is made: on a 1-variable LP
        clarabel.DefaultSolver(_ZERO, np.zeros(1), _ONE, np.ones(1), [clarabel.NonnegativeConeT(1)], settings)
    except Exception as exc:  # Clarabel raises a plain Exception ("Bad settings: ...")
        given = {k: v for k, v in options.items() if k not in _PASSED}
        raise OptionError(f"Clarabel rejected solver_options {given}: {exc}") from None
    return options


def _check_clarabel_setting(key: str, value: Any, default: Any) -> None:
    where = f"solver_options[{key!r}]"
    if isinstance(default, bool):
        if not isinstance(value, (bool, np.bool_)):
            raise OptionError(f"{where} must be True or False, got {_shown(value)}")
    elif isinstance(default, int):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise OptionError(f"{where} must be an integer, got {_shown(value)}")
        if not 0 <= int(value) <= _CLARABEL_INT_MAX:
            raise OptionError(f"{where} must be an integer in [0, {_CLARABEL_INT_MAX}], got {_shown(value)}")
    elif isinstance(default, float):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise OptionError(f"{where} must be a number, got {_shown(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise OptionError(f"{where} is an integer too large for a float") from None
        tolerance = key.startswith(("tol_", "reduced_tol_"))
        if np.isnan(number) or number < 0 or (tolerance and not (np.isfinite(number) and number > 0)):
            rule = "a finite number > 0" if tolerance else "a number >= 0"
            raise OptionError(f"{where} must be {rule}, got {_shown(value)}")
        if key == "max_step_fraction" and not 0 < number <= 1:
            raise OptionError(f"{where} must be in (0, 1], got {_shown(value)}")
    elif isinstance(default, str) and not isinstance(value, str):
        raise OptionError(f"{where} must be a string, got {_shown(value)}")


def _shown(value: Any) -> str:
    """``repr(value)``, cut to a readable length (a 400-digit integer is not worth printing)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}... ({len(text)} characters)"
