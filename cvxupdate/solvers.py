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

import threading
import warnings
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.linalg

from ._checks import readonly_sparse
from .bounds import Bounds, active_bounds, resolve_bounds
from .errors import BoundsError, IdentifiabilityError, SolverError
from .result import UpdateResult
from .system import LinearSystem, check_identifiable, unit_columns

__all__ = ["METHODS", "solve"]

#: Clarabel tolerances used unless ``solver_options`` overrides them: tighter
#: than Clarabel's defaults (1e-8), which the p-sized problem affords.
CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}

#: The solve methods :func:`solve` and :func:`cvxupdate.update` accept.
METHODS = ("normal", "lstsq", "cvxpy")

#: The normal equations refuse a system whose ``cond(L^T L)`` (columns scaled)
#: exceeds this: fewer than about four correct digits would be left. Use "lstsq".
NORMAL_CONDITION_LIMIT = 1e12

#: A bounded value whose distance to its bound changes ``L s`` by less than this
#: fraction of ``||r||`` is put on the bound and reported active.
ACTIVE_RTOL = 1e-8

# The compiled cvxpy problems are shared; one solve at a time sets their parameters.
_PROGRAM_LOCK = threading.Lock()


def check_method(method: Any) -> str:
    """Return ``method`` if it names a solve method, else raise SolverError."""
    if not isinstance(method, str) or method not in METHODS:
        raise SolverError(f"unknown method {method!r}; choose one of {list(METHODS)}")
    return method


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
        If cvxpy/Clarabel ends with any status other than optimal, the
        solution is not finite, the normal equations are too ill-conditioned
        (``cond(L^T L) > NORMAL_CONDITION_LIMIT``), or ``solver_options`` are invalid.
    """
    check_method(method)
    if not isinstance(system, LinearSystem):
        raise SolverError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    model = system.model
    theta0 = model.nominal
    lower, upper = resolve_bounds(bounds, theta0, model.names)
    bounded = bool(np.any(np.isfinite(lower)) or np.any(np.isfinite(upper)))
    if method != "cvxpy" and bounded:
        raise BoundsError(f"method {method!r} does not take bounds; use method='cvxpy' for bounded updates")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise SolverError(f"solver_options must be a mapping of keyword arguments, got {type(solver_options).__name__}")
    if method != "cvxpy" and solver_options:
        raise SolverError(f"solver_options are for method='cvxpy', not {method!r}")
    check_identifiable(system)
    status = "optimal"
    if method == "normal":
        s, message = _solve_normal(system)
    elif method == "lstsq":
        s, message = _solve_lstsq(system)
    else:
        s, status, message = _solve_cvxpy(system, lower, upper, dict(solver_options or {}))
    if not np.all(np.isfinite(s)):
        raise SolverError(f"method {method!r} returned a non-finite solution; the system is too ill-conditioned")
    theta = np.clip(theta0 + s, lower, upper)
    # An interior-point solution approaches an active bound from inside: put it on the bound.
    norms = np.linalg.norm(system.matrix, axis=0)
    tolerance = ACTIVE_RTOL * (float(np.linalg.norm(system.rhs)) or 1.0) / norms
    active = active_bounds(theta, lower, upper, tolerance)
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
        stiffness=readonly_sparse(updated.stiffness()),
        residual_norm=float(np.linalg.norm(system.residual(s))),
        status=status,
        message=message,
        method=method,
        active_bounds=active,
        system=system,
    )


def _solve_normal(system: LinearSystem) -> tuple[np.ndarray, str]:
    scaled, norms = unit_columns(system.matrix)
    gram = scaled.T @ scaled
    condition = float(np.linalg.cond(gram))
    if not condition <= NORMAL_CONDITION_LIMIT:
        raise SolverError(
            f"the normal equations (Eq. 22) are too ill-conditioned: cond(L^T L) = {condition:.3g} after column "
            f"scaling exceeds {NORMAL_CONDITION_LIMIT:g}, so fewer than four digits would be right; use "
            "method='lstsq' (an orthogonal factorization) or method='cvxpy'"
        )
    try:
        factor = scipy.linalg.cho_factor(gram)
    except np.linalg.LinAlgError:
        raise SolverError("L^T L is not positive definite in floating point; use method='lstsq'") from None
    z = scipy.linalg.cho_solve(factor, scaled.T @ system.rhs)
    return z / norms, f"normal equations (Eq. 22) by Cholesky; cond(L^T L) = {condition:.3g} after column scaling"


def _solve_lstsq(system: LinearSystem) -> tuple[np.ndarray, str]:
    scaled, norms = unit_columns(system.matrix)
    z, _, rank, _ = scipy.linalg.lstsq(scaled, system.rhs, lapack_driver="gelsy")
    if rank < system.n_parameters:
        raise IdentifiabilityError(f"L has numerical rank {rank} < {system.n_parameters} parameters")
    return z / norms, f"least squares by QR with column pivoting (LAPACK gelsy), rank {rank}"


def _solve_cvxpy(
    system: LinearSystem, lower: np.ndarray, upper: np.ndarray, options: dict[str, Any]
) -> tuple[np.ndarray, str, str]:
    """Pose ``min ||L s - r||^2`` s.t. bounds in cvxpy and solve with Clarabel.

    The objective is compressed exactly by the thin QR factorization of the
    column-scaled ``L = Q R D^{-1}``: ``||L s - r||^2 = ||R z - Q^T r||^2 + const``
    with ``z = D s``, so the conic problem has ``p`` unknowns and a ``p x p``
    data block whatever the number of equations, and is well scaled.
    """
    import cvxpy as cp

    theta0 = system.model.nominal
    scaled, norms = unit_columns(system.matrix)
    q_factor, r_factor = np.linalg.qr(scaled, mode="reduced")
    target = q_factor.T @ system.rhs
    has_lower = np.isfinite(lower)
    has_upper = np.isfinite(upper)
    with np.errstate(over="ignore", invalid="ignore"):
        scaled_lower, scaled_upper = (lower - theta0) * norms, (upper - theta0) * norms
    if not (np.all(np.isfinite(scaled_lower[has_lower])) and np.all(np.isfinite(scaled_upper[has_upper]))):
        raise BoundsError(
            "a finite bound is too large to scale (|bound - theta0| * ||L_j|| overflows); use None for a free side"
        )
    solver = str(options.pop("solver", cp.CLARABEL)).upper()
    options.pop("warm_start", None)
    if solver == cp.CLARABEL:
        options = {**CLARABEL_TOLERANCES, **options}
    program = _least_squares_program(system.n_parameters, tuple(has_lower), tuple(has_upper))
    with _PROGRAM_LOCK:
        program.r_factor.value = r_factor
        program.target.value = target
        if program.lower is not None:
            program.lower.value = scaled_lower[has_lower]
        if program.upper is not None:
            program.upper.value = scaled_upper[has_upper]
        try:
            with warnings.catch_warnings():
                # An inaccurate solve is reported below as a SolverError, not as a warning.
                warnings.simplefilter("ignore", UserWarning)
                # warm_start=False: a reused Clarabel instance would keep the settings of an earlier call.
                program.problem.solve(solver=solver, warm_start=False, **options)
        except cp.error.SolverError as exc:
            raise SolverError(f"cvxpy could not solve the problem with {solver}: {exc}") from None
        except (TypeError, ValueError) as exc:
            raise SolverError(f"{solver} rejected solver_options {sorted(options)}: {exc}") from None
        status = program.problem.status
        value = program.variable.value
        stats = program.problem.solver_stats
    if status != cp.OPTIMAL or value is None:
        raise SolverError(
            f"cvxpy/{solver} ended with status {status!r} after {stats.num_iters} iterations; "
            "the result is not reliable (raise max_iter, loosen the tolerances, or check the data)"
        )
    message = (
        f"cvxpy status {status!r} from {stats.solver_name} after {stats.num_iters} iterations"
        f" ({int(has_lower.sum())} lower and {int(has_upper.sum())} upper bounds)"
    )
    return np.asarray(value) / norms, status, message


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
