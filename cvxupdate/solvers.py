"""Solvers for the stacked system ``L s = r``.

Three paths share one result type:

- ``"normal"``: the paper's normal equations ``s = (L^T L)^{-1} L^T r`` (Eq. 22),
  the baseline, with the columns of ``L`` equilibrated before the Cholesky solve;
- ``"lstsq"``: least squares by QR with column pivoting (LAPACK ``gelsy``),
  which never squares the condition number;
- ``"cvxpy"``: the same least-squares problem posed in cvxpy and solved by
  Clarabel, with optional bounds on ``theta``.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg

from .bounds import Bounds, active_bounds, resolve_bounds
from .errors import BoundsError, IdentifiabilityError, SolverError
from .result import UpdateResult
from .system import LinearSystem, check_identifiable

__all__ = ["METHODS", "solve"]

#: Clarabel tolerances used unless ``solver_options`` overrides them: tighter
#: than Clarabel's defaults (1e-8), which the p-sized problem affords.
CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}

#: The solve methods :func:`solve` and :func:`cvxupdate.update` accept.
METHODS = ("normal", "lstsq", "cvxpy")


def solve(
    system: LinearSystem,
    method: str = "normal",
    *,
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
) -> UpdateResult:
    """Solve ``L s = r`` in the least-squares sense and return the updated model.

    Parameters
    ----------
    system : LinearSystem
        From :func:`cvxupdate.build_system`.
    method : {"normal", "lstsq", "cvxpy"}, default "normal"
        ``"normal"`` is the paper's Eq. (22); ``"lstsq"`` an orthogonal
        factorization; ``"cvxpy"`` the problem ``min ||L s - r||^2`` with
        ``lower <= theta0 + s <= upper``, solved by Clarabel.
    bounds : None or (lower, upper)
        Bounds on ``theta``; scalars or (p,) arrays, None or inf for a free side.
        Only ``method="cvxpy"`` takes finite bounds.
    solver_options : mapping, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (e.g. Clarabel's
        ``tol_gap_rel``); ``method="cvxpy"`` only.

    Returns
    -------
    UpdateResult

    Raises
    ------
    BoundsError
        On malformed or infeasible bounds, or finite bounds with a method that
        cannot honour them.
    IdentifiabilityError
        If ``L`` does not have full column rank (see
        :func:`cvxupdate.check_identifiable`).
    SolverError
        If cvxpy/Clarabel ends with any status other than optimal, or the
        solution is not finite.
    """
    if method not in METHODS:
        raise SolverError(f"unknown method {method!r}; choose one of {list(METHODS)}")
    if not isinstance(system, LinearSystem):
        raise SolverError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    check_identifiable(system)
    model = system.model
    theta0 = model.nominal
    lower, upper = resolve_bounds(bounds, theta0, model.names)
    bounded = bool(np.any(np.isfinite(lower)) or np.any(np.isfinite(upper)))
    if method != "cvxpy" and bounded:
        raise BoundsError(f"method {method!r} does not take bounds; use method='cvxpy' for bounded updates")
    if method != "cvxpy" and solver_options:
        raise SolverError(f"solver_options are for method='cvxpy', not {method!r}")
    if method == "normal":
        s, message = _solve_normal(system)
    elif method == "lstsq":
        s, message = _solve_lstsq(system)
    else:
        s, message = _solve_cvxpy(system, lower, upper, dict(solver_options or {}))
    if not np.all(np.isfinite(s)):
        raise SolverError(f"method {method!r} returned a non-finite solution; the system is too ill-conditioned")
    theta = np.clip(theta0 + s, lower, upper)
    # An interior-point solution approaches an active bound from inside: put it on the bound.
    active = active_bounds(theta, lower, upper, theta0)
    theta[active == -1] = lower[active == -1]
    theta[active == 1] = upper[active == 1]
    s = theta - theta0
    theta.setflags(write=False)
    s.setflags(write=False)
    updated = model.with_nominal(theta)
    return UpdateResult(
        theta=theta,
        s=s,
        model=updated,
        stiffness=updated.stiffness(),
        residual_norm=float(np.linalg.norm(system.residual(s))),
        status="optimal",
        message=message,
        method=method,
        active_bounds=active,
        system=system,
    )


def _equilibrate(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norms = np.linalg.norm(matrix, axis=0)
    if np.any(norms == 0):
        raise IdentifiabilityError("L has a zero column; check identifiability before solving")
    return matrix / norms, norms


def _solve_normal(system: LinearSystem) -> tuple[np.ndarray, str]:
    scaled, norms = _equilibrate(system.matrix)
    gram = scaled.T @ scaled
    try:
        factor = scipy.linalg.cho_factor(gram)
    except np.linalg.LinAlgError:
        raise IdentifiabilityError(
            "the normal matrix L^T L (Eq. 22) is not positive definite: L is rank-deficient"
        ) from None
    z = scipy.linalg.cho_solve(factor, scaled.T @ system.rhs)
    condition = np.linalg.cond(gram)
    return (
        z / norms,
        f"normal equations (Eq. 22) by Cholesky; cond(L^T L) = {condition:.3g} after column scaling",
    )


def _solve_lstsq(system: LinearSystem) -> tuple[np.ndarray, str]:
    scaled, norms = _equilibrate(system.matrix)
    z, _, rank, _ = scipy.linalg.lstsq(scaled, system.rhs, lapack_driver="gelsy")
    if rank < system.n_parameters:
        raise IdentifiabilityError(f"L has numerical rank {rank} < {system.n_parameters} parameters")
    return z / norms, f"least squares by QR with column pivoting (LAPACK gelsy), rank {rank}"


def _solve_cvxpy(
    system: LinearSystem, lower: np.ndarray, upper: np.ndarray, options: dict[str, Any]
) -> tuple[np.ndarray, str]:
    """Pose ``min ||L s - r||^2`` s.t. bounds in cvxpy and solve with Clarabel.

    The objective is compressed exactly by the thin QR factorization of the
    column-scaled ``L = Q R D^{-1}``: ``||L s - r||^2 = ||R z - Q^T r||^2 + const``
    with ``z = D s``, so the conic problem has ``p`` unknowns and a
    ``p x p`` data block whatever the number of equations, and is well scaled.
    """
    import cvxpy as cp

    theta0 = system.model.nominal
    scaled, norms = _equilibrate(system.matrix)
    q_factor, r_factor = np.linalg.qr(scaled, mode="reduced")
    target = q_factor.T @ system.rhs
    has_lower = np.isfinite(lower)
    has_upper = np.isfinite(upper)
    program = _least_squares_program(system.n_parameters, tuple(has_lower), tuple(has_upper))
    program.r_factor.value = r_factor
    program.target.value = target
    if program.lower is not None:
        program.lower.value = ((lower - theta0) * norms)[has_lower]
    if program.upper is not None:
        program.upper.value = ((upper - theta0) * norms)[has_upper]
    options.setdefault("solver", cp.CLARABEL)
    if options["solver"] == cp.CLARABEL:
        for key, value in CLARABEL_TOLERANCES.items():
            options.setdefault(key, value)
    try:
        program.problem.solve(**options)
    except cp.error.SolverError as exc:
        raise SolverError(f"cvxpy could not solve the problem with {options['solver']}: {exc}") from None
    status = program.problem.status
    if status != cp.OPTIMAL or program.variable.value is None:
        hint = ""
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            hint = "; the bounds admit no solution"
        raise SolverError(f"cvxpy/{options['solver']} ended with status {status!r}{hint}")
    stats = program.problem.solver_stats
    message = (
        f"cvxpy status {status!r} from {stats.solver_name} after {stats.num_iters} iterations"
        f" ({int(has_lower.sum())} lower and {int(has_upper.sum())} upper bounds)"
    )
    return np.asarray(program.variable.value) / norms, message


class _Program:
    """A compiled, parameterized least-squares problem: re-solved without recompiling."""

    def __init__(self, p: int, has_lower: tuple[bool, ...], has_upper: tuple[bool, ...]) -> None:
        import cvxpy as cp

        self.variable = cp.Variable(p)
        self.r_factor = cp.Parameter((p, p))
        self.target = cp.Parameter(p)
        constraints = []
        self.lower = self.upper = None
        lower_index = np.flatnonzero(has_lower)
        upper_index = np.flatnonzero(has_upper)
        if lower_index.size:
            self.lower = cp.Parameter(lower_index.size)
            constraints.append(self.variable[lower_index] >= self.lower)
        if upper_index.size:
            self.upper = cp.Parameter(upper_index.size)
            constraints.append(self.variable[upper_index] <= self.upper)
        objective = cp.Minimize(cp.sum_squares(self.r_factor @ self.variable - self.target))
        self.problem = cp.Problem(objective, constraints)


@lru_cache(maxsize=16)
def _least_squares_program(p: int, has_lower: tuple[bool, ...], has_upper: tuple[bool, ...]) -> _Program:
    return _Program(p, has_lower, has_upper)
