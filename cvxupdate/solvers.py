"""Solvers for the stacked system ``L s = r``.

Three paths share one result type:

- ``"normal"``: the paper's normal equations ``s = (L^T L)^{-1} L^T r`` (Eq. 22),
  the baseline, with the columns of ``L`` equilibrated before the Cholesky solve;
- ``"lstsq"``: least squares by QR with column pivoting (LAPACK ``gelsy``),
  which never squares the condition number;
- ``"cvxpy"``: the same least-squares problem posed in cvxpy and solved by
  Clarabel, with optional bounds on ``theta``, sign constraints on ``s``, an L1
  penalty and the definiteness constraint ``K_R(theta) >= eps I``.

Every path takes weights (:mod:`cvxupdate.weights`) and Tikhonov regularization
(:mod:`cvxupdate.regularization`); all options are posed on the weighted,
column-scaled system ``A z = b`` with ``A = W^(1/2) L D^{-1}``, ``z = D s``,
``D = diag(||W^(1/2) L_j||)``.
"""

from __future__ import annotations

import hashlib
import threading
import warnings
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg

from ._checks import readonly, readonly_sparse
from .bounds import Bounds, active_bounds, apply_sign, resolve_bounds
from .errors import BoundsError, IdentifiabilityError, SolverError
from .regularization import Regularization, l1_lam, resolve_regularization, tikhonov_lam
from .result import UpdateResult
from .system import LinearSystem, check_identifiable, unit_columns
from .uncertainty import first_order_covariance, symmetric_condition
from .weights import resolve_weights, whiten

__all__ = ["METHODS", "Solution", "solve", "solve_parameters"]

#: Clarabel tolerances used unless ``solver_options`` overrides them: tighter
#: than Clarabel's defaults (1e-8), which the p-sized problem affords.
CLARABEL_TOLERANCES = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11}

#: With the semidefinite cone of ``psd=``, Clarabel's interior point stops
#: earlier; these tolerances it reaches reliably.
CLARABEL_PSD_TOLERANCES = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9}

#: The cvxpy path rescales the problem so that ||b|| (the scaled right-hand side) lies in this range.
RHS_RANGE = (1.0, 1e4)

#: The solve methods :func:`solve` and :func:`cvxupdate.update` accept.
METHODS = ("normal", "lstsq", "cvxpy")

#: The normal equations refuse a system whose ``cond(L^T L)`` (columns scaled)
#: exceeds this: fewer than about four correct digits would be left. Use "lstsq".
NORMAL_CONDITION_LIMIT = 1e12

#: A bounded value whose distance to its bound changes ``L s`` by less than this
#: fraction of ``||r||`` is put on the bound and reported active.
ACTIVE_RTOL = 1e-8

#: Up to this many groups the convex program keeps its whole data (the p x p
#: triangular factor of ``A``) as cvxpy Parameters: compiled once per shape and
#: re-solved for new data without recompiling (Monte Carlo trials). Above it the
#: factor as a Parameter compiles ever more slowly (about 15 s at p = 1000 against
#: 1.8 s for the QP form; at p = 100-200 the two are within a factor of 2); the program is the QP
#: ``z^T (A^T A) z - 2 (A^T b)^T z`` with the Gram matrix as a constant and only
#: the linear term, ``lam`` and the bounds as Parameters, compiled once per system.
PARAMETER_FACTOR_LIMIT = 64

#: An L1 change below this fraction of the largest one counts as zero in the
#: degrees of freedom of GCV.
L1_ZERO_RTOL = 1e-6

# The compiled cvxpy problems are shared; one solve at a time sets their parameters.
_PROGRAM_LOCK = threading.Lock()


def check_method(method: Any) -> str:
    """Return ``method`` if it names a solve method, else raise SolverError."""
    if not isinstance(method, str) or method not in METHODS:
        raise SolverError(f"unknown method {method!r}; choose one of {list(METHODS)}")
    return method


def check_psd(psd: Any) -> float | None:
    """Return the ``eps`` of ``psd=`` (``True`` is 0), or None when the constraint is off."""
    if psd is False or psd is None:
        return None
    if psd is True:
        return 0.0
    if isinstance(psd, (int, float, np.integer, np.floating)) and np.isfinite(psd) and psd >= 0:
        return float(psd)
    raise SolverError(f"psd must be False, True, or eps >= 0 (K_R(theta) >= eps I), got {psd!r}")


def reject_convex_options(method: str, **options: Any) -> None:
    """Raise SolverError if any convex-variant option is set for a method that does not take it."""
    given = sorted(name for name, value in options.items() if value is not None and value is not False)
    if given:
        raise SolverError(f"{given} are options of the stacked-system methods {list(METHODS)}, not of {method!r}")


def solve(
    system: LinearSystem,
    method: str = "normal",
    *,
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
    weights: Any = None,
    regularization: str | None = None,
    lam: Any = None,
    sign: str | None = None,
    psd: bool | float = False,
) -> UpdateResult:
    """Solve ``L s = r`` in the least-squares sense and return the updated model.

    Parameters
    ----------
    system : LinearSystem
        From :func:`cvxupdate.build_system`.
    method : {"normal", "lstsq", "cvxpy"}, default "normal"
        ``"normal"`` is the paper's Eq. (22); ``"lstsq"`` an orthogonal
        factorization; ``"cvxpy"`` the problem ``min ||L s - r||^2`` with
        ``lower <= theta0 + s <= upper`` and the options below, solved by Clarabel.
    bounds : None, (lower, upper), or cu.bounds.relative / cu.bounds.physical
        Bounds on ``theta``; scalars or (p,) arrays, None or inf for a free side.
        Only ``method="cvxpy"`` takes finite bounds.
    solver_options : mapping, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (e.g. Clarabel's
        ``tol_gap_rel``); ``method="cvxpy"`` only.
    weights : None, (q,) array or cu.weights.Weights
        Minimize ``||W^(1/2) (L s - r)||^2``: one weight per equation, or
        ``cu.weights.per_mode``, ``per_dof``, ``covariance`` (every method).
    regularization : None, "tikhonov" or "l1"
        Add ``lam ||D s||^2`` (toward the nominal model; every method), with
        ``D = diag(||W^(1/2) L_j||)``, or ``lam c ||s / theta0||_1`` (few changed
        groups; ``method="cvxpy"``); see :mod:`cvxupdate.regularization`. A regularized fit does not need
        ``q >= p`` or full rank.
    lam : float, "gcv", "lcurve", "discrepancy" or cu.regularization.discrepancy(sigma)
        The regularization weight or the rule that chooses it (default "gcv");
        see :mod:`cvxupdate.regularization`.
    sign : None, "nonpositive" or "nonnegative"
        Constrain every change ``s = theta - theta0`` (damage only lowers
        stiffness: "nonpositive"); ``method="cvxpy"``.
    psd : bool or float, default False
        Keep the reduced stiffness definite, ``T^T K(theta) T >= eps I`` (a
        linear matrix inequality); True is ``eps = 0``; ``method="cvxpy"``.

    Returns
    -------
    UpdateResult
        With ``lam`` when regularized, ``covariance`` when it can be estimated
        (:func:`cvxupdate.uncertainty.first_order_covariance`; not for L1), and
        in ``details``: ``"weights"``, ``"weighted_residual_norm"``, the lam
        curve ``"lam_curve"`` (``lam``, ``residual_norm``, ``solution_norm``,
        ``df``, ``gcv``) when ``lam`` was chosen by a rule, and
        ``"psd_min_eigenvalue"`` with ``psd``; when regularized, ``"regularization"``
        (the kind) and ``"lam_rule"`` (the rule, or the type of a numeric ``lam``).

    Raises
    ------
    BoundsError
        On malformed or infeasible bounds (named per group, also against
        ``sign`` and ``psd``), or constraints with a method that cannot honour them.
    DataError
        If the weights do not fit the system.
    IdentifiabilityError
        If the fit is not regularized and ``L`` does not have full column rank
        (see :func:`cvxupdate.check_identifiable`).
    SolverError
        If cvxpy/Clarabel ends with any status other than optimal, the
        solution is not finite, the normal equations are too ill-conditioned
        (``cond(L^T L) > NORMAL_CONDITION_LIMIT``), or an option is invalid
        (``solver_options``, ``regularization``, ``lam``, ``psd``).
    """
    solution = solve_parameters(
        system,
        method,
        bounds=bounds,
        solver_options=solver_options,
        weights=weights,
        regularization=regularization,
        lam=lam,
        sign=sign,
        psd=psd,
    )
    updated = system.model.with_nominal(solution.theta)
    return UpdateResult(
        theta=solution.theta,
        s=solution.s,
        model=updated,
        stiffness=readonly_sparse(updated.stiffness()),
        residual_norm=float(np.linalg.norm(system.residual(solution.s))),
        status="optimal",
        message=solution.message,
        method=method,
        active_bounds=solution.active,
        system=system,
        lam=solution.lam,
        covariance=solution.covariance,
        details=MappingProxyType(solution.details),
    )


class Solution(NamedTuple):
    """What :func:`solve_parameters` returns: the parts of an UpdateResult that need no assembly."""

    theta: np.ndarray
    s: np.ndarray
    active: np.ndarray
    lam: float | None
    covariance: np.ndarray | None
    message: str
    details: dict[str, Any]


def solve_parameters(
    system: LinearSystem,
    method: str = "normal",
    *,
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
    weights: Any = None,
    regularization: str | None = None,
    lam: Any = None,
    sign: str | None = None,
    psd: bool | float = False,
    covariance: bool = True,
) -> Solution:
    """:func:`solve` without assembling the updated model: theta, s, active bounds, lam, covariance.

    For loops over many systems (:func:`cvxupdate.monte_carlo`); ``covariance=False``
    skips the first-order covariance. Same parameters and errors as :func:`solve`.
    """

    check_method(method)
    if not isinstance(system, LinearSystem):
        raise SolverError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    model = system.model
    theta0 = model.nominal
    lower, upper = resolve_bounds(bounds, theta0, model.names)
    lower, upper = apply_sign(sign, lower, upper, theta0, model.names)
    weighting = resolve_weights(weights)
    regular = resolve_regularization(regularization, lam)
    eps = check_psd(psd)
    bounded = bool(np.any(np.isfinite(lower)) or np.any(np.isfinite(upper)))
    if method != "cvxpy":
        if bounded:
            raise BoundsError(
                f"method {method!r} does not take bounds or sign=; use method='cvxpy' for bounded updates"
            )
        if regular is not None and regular.kind == "l1":
            raise SolverError(f"regularization='l1' needs method='cvxpy', not {method!r}")
        if eps is not None:
            raise SolverError(f"psd= (the LMI K_R(theta) >= eps I) needs method='cvxpy', not {method!r}")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise SolverError(f"solver_options must be a mapping of keyword arguments, got {type(solver_options).__name__}")
    if method != "cvxpy" and solver_options:
        raise SolverError(f"solver_options are for method='cvxpy', not {method!r}")
    _check_well_posed(system, regular)
    weighted_matrix, rhs = whiten(system, weighting)
    matrix, norms = unit_columns(weighted_matrix)
    norms = np.where(norms > 0, norms, 1.0)
    known_scale = weighting is not None and weighting.known_scale
    details: dict[str, Any] = {"weights": "none" if weighting is None else weighting.kind}
    lam_value = curve = None
    if regular is not None:
        details["regularization"] = regular.kind
        if not regular.automatic:
            lam_value = regular.lam
        elif regular.kind == "tikhonov":
            lam_value, curve = tikhonov_lam(matrix, rhs, regular.lam, known_scale)
    fit = _Fit(matrix, rhs, norms, theta0, lower, upper, regular, lam_value or 0.0, model.names)
    if method == "normal":
        z, message = _solve_normal(fit)
    elif method == "lstsq":
        z, message = _solve_lstsq(fit)
    else:
        z, lam_value, l1_curve, message, lmi = _solve_cvxpy(system, fit, eps, dict(solver_options or {}), known_scale)
        curve = curve if l1_curve is None else l1_curve
        if lmi is not None:
            details["psd_min_eigenvalue"] = lmi
    if regular is not None:
        details["lam_rule"] = regular.lam if isinstance(regular.lam, str) else type(regular.lam).__name__
    if curve is not None:
        details["lam_curve"] = MappingProxyType({key: readonly(np.array(value)) for key, value in curve.items()})
    if not np.all(np.isfinite(z)):
        raise SolverError(f"method {method!r} returned a non-finite solution; the system is too ill-conditioned")
    theta = np.clip(theta0 + z / norms, lower, upper)
    # An interior-point solution approaches an active bound from inside: put it on the bound.
    tolerance = ACTIVE_RTOL * (float(np.linalg.norm(system.rhs)) or 1.0) / _safe_norms(system.matrix)
    active = active_bounds(theta, lower, upper, tolerance)
    theta[active == -1] = lower[active == -1]
    theta[active == 1] = upper[active == 1]
    s = theta - theta0
    theta.setflags(write=False)
    s.setflags(write=False)
    weighted_residual = matrix @ (s * norms) - rhs
    details["weighted_residual_norm"] = float(np.linalg.norm(weighted_residual))
    estimate = None
    if covariance and (regular is None or regular.kind == "tikhonov"):
        free = active == 0
        estimate = first_order_covariance(matrix, weighted_residual, norms, free, lam_value or 0.0, known_scale)
    lam_used = None if regular is None else float(lam_value)
    return Solution(theta, s, active, lam_used, estimate, message, details)


def _check_well_posed(system: LinearSystem, regular: Regularization | None) -> None:
    """The one place that decides whether ``L`` must have full column rank.

    Plain least squares (also with ``lam = 0``) needs it (Eq. 21); a regularized
    fit with ``lam > 0`` or a rule is well posed without it (L1 damage
    localization has ``q < p``).
    """
    if regular is None or regular.lam == 0.0:
        check_identifiable(system)


@dataclass(frozen=True, eq=False)
class _Fit:
    """The scaled, weighted problem ``min ||A z - b||^2 + lam P(z)`` with bounds on ``theta``."""

    matrix: np.ndarray
    rhs: np.ndarray
    norms: np.ndarray
    theta0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    regular: Regularization | None
    lam: float
    names: tuple[str, ...]

    @property
    def penalty(self) -> str | None:
        return None if self.regular is None else self.regular.kind


def _solve_normal(fit: _Fit) -> tuple[np.ndarray, str]:
    gram = fit.matrix.T @ fit.matrix + fit.lam * np.eye(fit.matrix.shape[1])
    condition = symmetric_condition(gram)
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
    z = scipy.linalg.cho_solve(factor, fit.matrix.T @ fit.rhs)
    what = "normal equations (Eq. 22)" if fit.penalty is None else f"Tikhonov normal equations, lam = {fit.lam:.3g}"
    return z, f"{what} by Cholesky; cond(L^T L) = {condition:.3g} after column scaling"


def _solve_lstsq(fit: _Fit) -> tuple[np.ndarray, str]:
    matrix, rhs = fit.matrix, fit.rhs
    p = matrix.shape[1]
    if fit.penalty is not None and fit.lam > 0:
        matrix = np.vstack([matrix, np.sqrt(fit.lam) * np.eye(p)])
        rhs = np.concatenate([rhs, np.zeros(p)])
    z, _, rank, _ = scipy.linalg.lstsq(matrix, rhs, lapack_driver="gelsy")
    if rank < p:
        raise IdentifiabilityError(f"L has numerical rank {rank} < {p} parameters")
    what = "" if fit.penalty is None else f", Tikhonov lam = {fit.lam:.3g}"
    return z, f"least squares by QR with column pivoting (LAPACK gelsy), rank {rank}{what}"


def _solve_cvxpy(
    system: LinearSystem, fit: _Fit, eps: float | None, options: dict[str, Any], known_scale: bool
) -> tuple[np.ndarray, float | None, dict | None, str, float | None]:
    """Pose ``min ||A z - b||^2 + lam P(z)`` with bounds (and the LMI) in cvxpy; solve with Clarabel.

    Up to :data:`PARAMETER_FACTOR_LIMIT` groups the objective is compressed
    exactly by the thin QR factorization ``A = Q R``:
    ``||A z - b||^2 = ||R z - Q^T b||^2 + const``, with ``R`` and ``Q^T b`` as
    Parameters; above it, the QP form with the Gram matrix ``A^T A`` as a constant.
    Returns ``z``, ``lam``, the lam curve, the message and the smallest
    eigenvalue of ``K_R(theta)`` (with ``psd``).
    """
    import cvxpy as cp

    p = fit.matrix.shape[1]
    has_lower = np.isfinite(fit.lower)
    has_upper = np.isfinite(fit.upper)
    solver = str(options.pop("solver", cp.CLARABEL)).upper()
    options.pop("warm_start", None)
    fallback = None
    if solver == cp.CLARABEL:
        tight = CLARABEL_TOLERANCES if eps is None else CLARABEL_PSD_TOLERANCES
        if not set(tight) & set(options):
            fallback = dict(options)  # Clarabel's own tolerances (1e-8), if ours prove too tight
        options = {**tight, **options}
    lmi = None if eps is None else _LinearMatrixInequality.build(system, fit, eps)
    lmi_size = 0 if lmi is None else lmi.size
    shape = _Shape(p, min(fit.matrix.shape), tuple(has_lower), tuple(has_upper), fit.penalty, lmi_size)
    values: dict[str, np.ndarray] = {}
    # Clarabel's tolerances are partly absolute and its infeasibility test needs data of moderate
    # size: with ||b|| ~ 1e-6 (a large model) any point of a flat valley meets the tolerances, and
    # with ||b|| ~ 1e6 (stiffness in N/m) feasible bounds were declared infeasible. So the problem is
    # posed in units y = z / unit that bring ||b|| into [RHS_RANGE[0], RHS_RANGE[1]].
    # The LMI path keeps the data's units: its feasibility test and its conditioning depend on them
    # (README, Limits), and rescaling moved which units it solves in rather than removing that.
    norm = float(np.linalg.norm(fit.rhs))
    unit = norm / float(np.clip(norm, *RHS_RANGE)) if norm > 0 and lmi is None else 1.0
    if p <= PARAMETER_FACTOR_LIMIT:
        program = _least_squares_program(shape)
        q_factor, r_factor = np.linalg.qr(fit.matrix, mode="reduced")
        values["factor"] = r_factor
        values["target"] = q_factor.T @ fit.rhs / unit
    else:
        gram = fit.matrix.T @ fit.matrix
        program = _gram_program(shape, (gram + gram.T) / 2.0)
        values["linear"] = fit.matrix.T @ fit.rhs / unit
    with np.errstate(over="ignore", invalid="ignore"):
        scaled_lower = (fit.lower - fit.theta0) * fit.norms / unit
        scaled_upper = (fit.upper - fit.theta0) * fit.norms / unit
    if not (np.all(np.isfinite(scaled_lower[has_lower])) and np.all(np.isfinite(scaled_upper[has_upper]))):
        raise BoundsError(
            "a finite bound is too large to scale (|bound - theta0| * ||L_j|| overflows); use None for a free side"
        )
    if has_lower.any():
        values["lower"] = scaled_lower[has_lower]
    if has_upper.any():
        values["upper"] = scaled_upper[has_upper]
    if lmi is not None:
        values["lmi_slope"], values["lmi_offset"] = lmi.slope, lmi.offset  # unit is 1 with the LMI
    weights = l1_weights(fit.norms, fit.theta0) if fit.penalty == "l1" else None

    def run(lam: float) -> np.ndarray:
        if program.lam is not None:
            values["lam"] = np.asarray(lam)
        if weights is not None:
            values["l1_weights"] = lam * weights / unit
        return unit * _run(program, values, solver, options, fit, lmi, fallback)

    lam, curve = fit.lam, None
    if fit.regular is not None and fit.regular.kind == "l1" and fit.regular.automatic:

        def evaluate(lam: float) -> tuple[float, float, int]:
            z = run(lam)
            changed = np.abs(z) > L1_ZERO_RTOL * max(float(np.abs(z).max()), 1e-300)
            theta = fit.theta0 + z / fit.norms
            on_bound = np.isclose(theta, fit.lower, rtol=1e-9, atol=0) | np.isclose(theta, fit.upper, rtol=1e-9, atol=0)
            residual = float(np.linalg.norm(fit.matrix @ z - fit.rhs))
            return residual, float(np.abs(z).sum()), int((changed & ~on_bound).sum())

        largest = 2.0 * float(np.abs(fit.matrix.T @ fit.rhs / weights).max())
        lam, curve = l1_lam(evaluate, largest, fit.matrix.shape[0], fit.regular.lam, known_scale)
    z = run(lam)
    stats = program.problem.solver_stats
    message = (
        f"cvxpy status 'optimal' from {stats.solver_name} after {stats.num_iters} iterations"
        f" ({int(has_lower.sum())} lower and {int(has_upper.sum())} upper bounds"
        + ("" if fit.penalty is None else f", {fit.penalty} lam = {lam:.3g}")
        + ("" if lmi is None else f", K_R(theta) >= {eps:g} I")
        + ")"
    )
    smallest = None if lmi is None else lmi.smallest_eigenvalue(fit.theta0 + z / fit.norms)
    return z, (lam if fit.regular is not None else None), curve, message, smallest


def _run(
    program: _Program,
    values: dict[str, np.ndarray],
    solver: str,
    options: dict,
    fit: _Fit,
    lmi: _LinearMatrixInequality | None,
    fallback: dict | None = None,
) -> np.ndarray:
    """Set the Parameters and solve; when Clarabel only nearly meets the tight default
    tolerances, solve again with its own (``fallback``) before giving up."""
    import cvxpy as cp

    with _PROGRAM_LOCK:
        for name, value in values.items():
            getattr(program, name).value = value
        for attempt in (options, fallback):
            if attempt is None:
                break
            try:
                with warnings.catch_warnings():
                    # An inaccurate solve is reported below as a SolverError, not as a warning.
                    warnings.simplefilter("ignore", UserWarning)
                    # warm_start=False: a reused Clarabel instance would keep the settings of an earlier call.
                    program.problem.solve(solver=solver, warm_start=False, **attempt)
            except cp.error.SolverError as exc:
                raise SolverError(f"cvxpy could not solve the problem with {solver}: {exc}") from None
            except (TypeError, ValueError) as exc:
                raise SolverError(f"{solver} rejected solver_options {sorted(attempt)}: {exc}") from None
            if program.problem.status != cp.OPTIMAL_INACCURATE:
                break
        status = program.problem.status
        value = program.variable.value
        stats = program.problem.solver_stats
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        _raise_infeasible(fit, lmi)
    if status != cp.OPTIMAL or value is None:
        raise SolverError(
            f"cvxpy/{solver} ended with status {status!r} after {stats.num_iters} iterations; "
            "the result is not reliable (raise max_iter, loosen the tolerances, or check the data)"
        )
    return np.array(value, dtype=np.float64)


def _raise_infeasible(fit: _Fit, lmi: _LinearMatrixInequality | None) -> None:
    bounded = [fit.names[j] for j in np.flatnonzero(np.isfinite(fit.lower) | np.isfinite(fit.upper))]
    if lmi is None:
        raise BoundsError(f"the bounds on groups {bounded} are infeasible")
    if not bounded or not lmi.feasible_without_bounds():
        raise BoundsError(
            f"psd={lmi.eps:g}: no theta makes K_R(theta) >= {lmi.eps:g} I (lower eps, or check the groups)"
        )
    raise BoundsError(
        f"psd={lmi.eps:g} (K_R(theta) >= {lmi.eps:g} I) cannot hold within the bounds on groups {bounded}; "
        "widen those bounds, or lower eps"
    )


@dataclass(frozen=True)
class _Shape:
    """What fixes the structure of a compiled convex program."""

    p: int
    rows: int
    has_lower: tuple[bool, ...]
    has_upper: tuple[bool, ...]
    penalty: str | None
    lmi_size: int


class _Program:
    """A compiled, parameterized convex problem: re-solved without recompiling.

    With ``gram=None`` the data term is ``||R z - t||^2`` with ``R`` (``rows x p``)
    and ``t`` as Parameters; with a Gram matrix ``G`` it is
    ``z^T G z - 2 c^T z`` with the constant ``G`` and the Parameter ``c``.
    """

    def __init__(self, shape: _Shape, gram: np.ndarray | None = None) -> None:
        import cvxpy as cp

        p = shape.p
        z = self.variable = cp.Variable(p)
        self.factor = self.target = self.linear = self.lam = None
        self.lower = self.upper = self.lmi_slope = self.lmi_offset = None
        if gram is None:
            self.factor = cp.Parameter((shape.rows, p))
            self.target = cp.Parameter(shape.rows)
            objective = cp.sum_squares(self.factor @ z - self.target)
        else:
            self.linear = cp.Parameter(p)
            objective = cp.quad_form(z, cp.psd_wrap(gram)) - 2 * self.linear @ z
        self.l1_weights = None
        if shape.penalty == "tikhonov":
            self.lam = cp.Parameter(nonneg=True)
            objective = objective + self.lam * cp.sum_squares(z)
        elif shape.penalty == "l1":
            # lam is folded into the weights: lam * norm1(w * z) with both as Parameters is not DPP.
            self.l1_weights = cp.Parameter(p, nonneg=True)
            objective = objective + cp.norm1(cp.multiply(self.l1_weights, z))
        constraints = []
        lower_index = np.flatnonzero(shape.has_lower)
        upper_index = np.flatnonzero(shape.has_upper)
        if lower_index.size:
            self.lower = cp.Parameter(lower_index.size)
            constraints.append(z[lower_index] >= self.lower)
        if upper_index.size:
            self.upper = cp.Parameter(upper_index.size)
            constraints.append(z[upper_index] <= self.upper)
        if shape.lmi_size:
            size = shape.lmi_size
            self.lmi_slope = cp.Parameter((size * size, p))
            self.lmi_offset = cp.Parameter((size, size), symmetric=True)
            stiffness = cp.reshape(self.lmi_slope @ z, (size, size), order="F") + self.lmi_offset
            constraints.append((stiffness + stiffness.T) / 2 >> 0)
        self.problem = cp.Problem(cp.Minimize(objective), constraints)


@lru_cache(maxsize=16)
def _least_squares_program(shape: _Shape) -> _Program:
    return _Program(shape)


_GRAM_PROGRAMS: OrderedDict[tuple, _Program] = OrderedDict()


def _gram_program(shape: _Shape, gram: np.ndarray) -> _Program:
    """The QP form for many groups, cached for the last two Gram matrices (re-solves for lam, bounds)."""
    key = (shape, hashlib.blake2b(np.ascontiguousarray(gram).tobytes(), digest_size=16).hexdigest())
    with _PROGRAM_LOCK:
        program = _GRAM_PROGRAMS.get(key)
        if program is None:
            program = _GRAM_PROGRAMS[key] = _Program(shape, gram)
            while len(_GRAM_PROGRAMS) > 2:
                _GRAM_PROGRAMS.popitem(last=False)
        return program


@dataclass(frozen=True, eq=False)
class _LinearMatrixInequality:
    """``K_R(theta) = T^T K(theta) T >= eps I`` in the scaled unknowns, divided by ``||K_R(theta0)||``.

    ``K_R(theta0 + z / D) = K_R(theta0) + sum_j z_j K_jR / D_j`` (Eq. 12-13 for each group).
    """

    size: int
    slope: np.ndarray
    offset: np.ndarray
    eps: float
    scale: float
    reduced: tuple[np.ndarray, ...]
    fixed: np.ndarray

    @classmethod
    def build(cls, system: LinearSystem, fit: _Fit, eps: float) -> _LinearMatrixInequality:
        reduction, model = system.reduction, system.model
        groups = tuple(reduction.apply(group) for group in model.groups)
        fixed = reduction.apply(model.fixed)
        nominal = fixed + sum(value * group for value, group in zip(fit.theta0, groups, strict=True))
        scale = float(np.abs(nominal).max()) or 1.0
        size = fixed.shape[0]
        columns = [group.ravel(order="F") / (norm * scale) for group, norm in zip(groups, fit.norms, strict=True)]
        slope = np.column_stack(columns)
        offset = (nominal - eps * np.eye(size)) / scale
        return cls(size, slope, (offset + offset.T) / 2, eps, scale, groups, fixed)

    def smallest_eigenvalue(self, theta: np.ndarray) -> float:
        """Smallest eigenvalue of ``K_R(theta)``."""
        stiffness = self.fixed + sum(value * group for value, group in zip(theta, self.reduced, strict=True))
        return float(np.linalg.eigvalsh((stiffness + stiffness.T) / 2)[0])

    def feasible_without_bounds(self) -> bool:
        """Whether some ``theta`` meets the LMI when the bounds are dropped."""
        import cvxpy as cp

        z = cp.Variable(self.slope.shape[1])
        stiffness = cp.reshape(self.slope @ z, (self.size, self.size), order="F") + self.offset
        problem = cp.Problem(cp.Minimize(0), [(stiffness + stiffness.T) / 2 >> 0])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=cp.CLARABEL)
        return problem.status == cp.OPTIMAL


def l1_weights(norms: np.ndarray, theta0: np.ndarray) -> np.ndarray:
    """Weights ``w`` of ``lam sum_j w_j |z_j|`` that make the L1 penalty ``lam c ||s / theta0||_1``.

    ``w_j = c / (D_j |theta0_j|)`` with ``c`` normalizing the mean of ``w`` to 1, so
    that ``lam`` stays on the scale of the column-scaled problem; groups with
    ``theta0_j = 0`` get ``w_j = 1`` (their change counts in scaled units).
    """
    scale = norms * np.abs(theta0)
    relative = scale > 0
    weights = np.ones_like(norms)
    if relative.any():
        inverse = 1.0 / scale[relative]
        weights[relative] = inverse / inverse.mean()
    return weights


def _safe_norms(matrix: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(matrix, axis=0)
    return np.where(norms > 0, norms, 1.0)
