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

import inspect
from collections.abc import Mapping
from typing import Any

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..errors import OptionError

__all__ = ["check_solver_options"]

#: The keywords of ``Problem.solve`` that solver_options may hold; the solver's settings come on top.
_PASSED = ("solver", "verbose", "warm_start")

#: The matrices of the smallest problem Clarabel builds a solver for (to check settings).
_ZERO = sp.csc_matrix((1, 1))
_ONE = sp.csc_matrix(np.ones((1, 1)))


def _cvxpy_keywords() -> frozenset[str]:
    """cvxpy's own keywords of ``Problem.solve`` (its signature, so new ones are refused too) and ``method``."""
    try:
        names = set(inspect.signature(cp.Problem._solve).parameters) - {"self", "kwargs"}
    except (AttributeError, TypeError, ValueError):  # pragma: no cover - another cvxpy layout
        names = {"gp", "qcp", "requires_grad", "enforce_dpp", "ignore_dpp", "canon_backend", "bibtex", "nlp"}
    return frozenset(names - set(_PASSED)) | {"method"}


def check_solver_options(options: Mapping[str, Any]) -> None:
    """Refuse ``solver_options`` that cvxpy or Clarabel would reject or that change the problem.

    Raises
    ------
    OptionError
        Naming ``solver_options`` and the key: a key that is not a string, one of
        cvxpy's problem keywords, a ``solver`` that is not installed, a ``verbose``
        or ``warm_start`` that is not a bool, or (Clarabel) a key that is not one
        of its settings or a value of the wrong type.
    """
    for key in options:
        if not isinstance(key, str):
            raise OptionError(f"solver_options: keys must be strings, got {key!r}")
    refused = sorted(set(options) & _cvxpy_keywords())
    if refused:
        raise OptionError(
            f"solver_options {refused}: cvxpy keywords that change which problem is solved or how it is "
            f"compiled; cvxupdate builds the program itself. Give the solver's settings (and {list(_PASSED)})"
        )
    for key in ("verbose", "warm_start"):
        if key in options and not isinstance(options[key], bool):
            raise OptionError(f"solver_options {key}: must be true or false, got {options[key]!r}")
    solver = options.get("solver", cp.CLARABEL)
    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        raise OptionError(f"solver_options solver: {solver!r} is not an installed cvxpy solver; installed: "
                          f"{cp.installed_solvers()}")  # fmt: skip
    if solver.upper() != cp.CLARABEL:
        return
    settings = clarabel.DefaultSettings()
    names = sorted(n for n in dir(settings) if not n.startswith("_") and n != "default")
    for key, value in options.items():
        if key in _PASSED:
            continue
        if key not in names:
            raise OptionError(f"solver_options {key}: not a setting of Clarabel; its settings are {names}")
        default = getattr(settings, key)
        if isinstance(value, bool) != isinstance(default, bool):
            kind = "true or false" if isinstance(default, bool) else "a value"
            raise OptionError(
                f"solver_options {key}: must be {kind} like Clarabel's default {default!r}, got {value!r}"
            )
        try:
            setattr(settings, key, value)
        except (TypeError, ValueError, OverflowError) as exc:
            raise OptionError(
                f"Clarabel rejected solver_options {key} = {value!r} (default {default!r}): {exc}"
            ) from None
        if isinstance(default, float) and not getattr(settings, key) >= 0:  # tolerances, ratios, time: NaN or < 0
            raise OptionError(f"solver_options {key}: must be a number >= 0 (default {default!r}), got {value!r}")
    settings.verbose = False
    try:  # Clarabel checks the rest (the names of its methods) when a solver is made: on a 1-variable LP
        clarabel.DefaultSolver(_ZERO, np.zeros(1), _ONE, np.ones(1), [clarabel.NonnegativeConeT(1)], settings)
    except Exception as exc:  # Clarabel raises a plain Exception ("Bad settings: ...")
        given = {k: v for k, v in options.items() if k not in _PASSED}
        raise OptionError(f"Clarabel rejected solver_options {given}: {exc}") from None
