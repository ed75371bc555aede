"""The convex path: ``min ||L s - r||^2`` in cvxpy, solved by Clarabel, with bounds and penalties."""

from __future__ import annotations

import hashlib
import threading
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import cvxpy as cp
import numpy as np

from .._defaults import (
    CLARABEL_MAX_ITER,
    CLARABEL_PSD_TOLERANCES,
    CLARABEL_RETRY_TOLERANCES,
    CLARABEL_TOLERANCES,
    L1_ZERO_RTOL,
    PARAMETER_FACTOR_LIMIT,
    RHS_RANGE,
)
from ..errors import BoundsError, OptionError, SolverError
from ..system._linear_system import LinearSystem
from ._fit import Fit
from .regularization import l1_lam

# The compiled cvxpy problems are shared; one solve at a time sets their parameters.
_PROGRAM_LOCK = threading.Lock()


def solve_cvxpy(
    system: LinearSystem, fit: Fit, eps: float | None, options: dict[str, Any], known_scale: bool
) -> tuple[np.ndarray, float | None, dict | None, str, float | None]:
    """Pose ``min ||A z - b||^2 + lam P(z)`` with bounds (and the LMI) in cvxpy; solve with Clarabel.

    Up to :data:`PARAMETER_FACTOR_LIMIT` groups the objective is compressed
    exactly by the thin QR factorization ``A = Q R``:
    ``||A z - b||^2 = ||R z - Q^T b||^2 + const``, with ``R`` and ``Q^T b`` as
    Parameters; above it, the QP form with the Gram matrix ``A^T A`` as a constant.
    Returns ``z``, ``lam``, the lam curve, the message and the smallest
    eigenvalue of ``K_R(theta)`` (with ``psd``).
    """
    p = fit.matrix.shape[1]
    has_lower = np.isfinite(fit.lower)
    has_upper = np.isfinite(fit.upper)
    solver = str(options.pop("solver", cp.CLARABEL)).upper()
    options.pop("warm_start", None)
    given = frozenset(options)  # the user's own solver options (the tight defaults are added below)
    ladder = [options]
    if solver == cp.CLARABEL:
        tight = CLARABEL_TOLERANCES if eps is None else CLARABEL_PSD_TOLERANCES
        if not set(tight) & set(options):
            # The tight defaults first; if Clarabel cannot meet them, its own (1e-8), then looser ones.
            ladder = [{**tight, **options}, dict(options), {**CLARABEL_RETRY_TOLERANCES, **options}]
        else:
            ladder = [{**tight, **options}]
    lmi = None if eps is None else _LinearMatrixInequality.build(system, fit, eps)
    lmi_size = 0 if lmi is None else lmi.size
    shape = _Shape(p, min(fit.matrix.shape), tuple(has_lower), tuple(has_upper), fit.penalty, lmi_size)
    values: dict[str, np.ndarray] = {}
    # Clarabel's tolerances are partly absolute and its infeasibility test needs data of moderate
    # size: with ||b|| ~ 1e-6 (a large model) any point of a flat valley meets the tolerances, and
    # with ||b|| ~ 1e6 (stiffness in N/m) feasible bounds were declared infeasible. So the problem is
    # posed in units y = z / unit that bring ||b|| into [RHS_RANGE[0], RHS_RANGE[1]].
    # The LMI path keeps the data's units: its feasibility test and its conditioning depend on them
    # (the documentation's 'Checks and limits'), and rescaling moved which units it solves in rather than removing that.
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

    posed = {key: values[key] for key in ("factor", "target") if key in values}

    def run(lam: float) -> np.ndarray:
        if program.lam is not None:
            # Tikhonov: ||R z - t||^2 + lam ||z||^2 divided by max(1, lam), the same minimizer with
            # data the solver can pose (lam = 1e300, which keeps the nominal model, made Clarabel fail).
            shrink = max(1.0, float(lam)) if posed else 1.0
            values["lam"] = np.asarray(lam / shrink)
            values.update({key: value / np.sqrt(shrink) for key, value in posed.items()})
        if weights is not None:
            values["l1_weights"] = lam * weights / unit
        z, rung = _run(program, values, solver, ladder, fit, lmi, given)
        retried.append(rung)
        return unit * z

    retried: list[int] = []  # the rung of the tolerance ladder each solve ended on (0: the defaults)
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
        assert not isinstance(fit.regular.lam, float), "an automatic lam is a rule, not a number"
        lam, curve = l1_lam(evaluate, largest, fit.matrix.shape[0], fit.regular.lam, known_scale)
    z = run(lam)
    stats = program.problem.solver_stats
    message = (
        f"cvxpy status 'optimal' from {stats.solver_name} after {stats.num_iters} iterations"
        f" ({int(has_lower.sum())} lower and {int(has_upper.sum())} upper bounds"
        + ("" if fit.penalty is None else f", {fit.penalty} lam = {lam:.3g}")
        + ("" if lmi is None else f", K_R(theta) >= {eps:g} I")
        + ")"
        + _retry_note(ladder, retried)
    )
    smallest = None if lmi is None else lmi.smallest_eigenvalue(fit.theta0 + z / fit.norms)
    return z, (lam if fit.regular is not None else None), curve, message, smallest


def _run(
    program: _Program,
    values: dict[str, np.ndarray],
    solver: str,
    ladder: list[dict[str, Any]],
    fit: Fit,
    lmi: _LinearMatrixInequality | None,
    given: frozenset[str] = frozenset(),
) -> tuple[np.ndarray, int]:
    """Set the Parameters and solve with the first options of ``ladder``; when the solver fails or
    only nearly meets them, solve again with the next (looser) ones before giving up.

    Returns the solution and the index of the options that solved it.
    """
    failures: list[_Failure] = []
    with _PROGRAM_LOCK:
        for name, array in values.items():
            getattr(program, name).value = array
        for rung, attempt in enumerate(ladder):
            try:
                # warm_start=False: a reused Clarabel instance would keep the settings of an earlier call.
                solve_problem(program.problem, solver=solver, warm_start=False, **attempt)
            except SolverError as exc:
                failures.append(_Failure(attempt, str(exc)))
                continue
            except Exception as exc:  # whatever else the solver raises (Clarabel: "Bad settings: ...")
                if given:  # the user gave solver options; without any, the failure is the solver's own
                    raise OptionError(f"{solver} rejected solver_options {sorted(attempt)}: {exc}") from None
                raise SolverError(f"cvxpy could not solve the problem with {solver}: {exc}") from None
            status = program.problem.status
            if status == cp.OPTIMAL and program.variable.value is not None:
                return np.array(program.variable.value, dtype=np.float64), rung
            if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
                _raise_infeasible(fit, lmi)
            iterations = program.problem.solver_stats.num_iters
            failures.append(_Failure(attempt, f"status {status!r} after {iterations} iterations", iterations))
    raise SolverError(_failure_message(solver, failures))


def solve_problem(problem: cp.Problem, **options: Any) -> None:
    """``problem.solve(**options)``: the one place the package calls a cvxpy solver.

    The solver's failures become :class:`~cvxupdate.SolverError`, also a panic
    of a compiled solver (Clarabel's ``pyo3_runtime.PanicException``, a
    ``BaseException`` that ``except Exception`` does not catch); cvxpy's
    warnings of an inaccurate solve are left to the caller's status check.
    """
    try:
        with warnings.catch_warnings():
            # An inaccurate solve is reported by its status (a SolverError), not as a warning.
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(**options)
    except cp.error.SolverError as exc:
        raise SolverError(f"cvxpy could not solve the problem with {options.get('solver')}: {exc}") from None
    except Exception:
        raise  # the callers' to judge (a TypeError from solver_options, ...)
    except BaseException as exc:
        if isinstance(exc, (KeyboardInterrupt, SystemExit, GeneratorExit)):
            raise
        # A panic of the compiled solver (Rust), which only a BaseException handler would catch.
        first_line = (str(exc).splitlines() or [""])[0]
        raise SolverError(
            f"the solver {options.get('solver')} crashed ({type(exc).__name__}: {first_line}); the problem's "
            "numbers are probably too large or too small for double precision (check the units, the bounds and psd=)"
        ) from None


def _tolerance_label(options: dict[str, Any]) -> str:
    """The tolerances of one rung of the ladder, for messages."""
    tolerances = sorted((key, value) for key, value in options.items() if key.startswith("tol_"))
    if not tolerances:
        return "the solver's default tolerances"
    return "tolerances " + ", ".join(f"{key}={value:g}" for key, value in tolerances)


def _retry_note(ladder: list[dict[str, Any]], retried: list[int]) -> str:
    """What the message says when some solve needed looser tolerances than the defaults (empty otherwise)."""
    final = retried[-1] if retried else 0
    looser = sum(rung > 0 for rung in retried)
    if not looser:
        return ""
    where = f" ({looser} of the {len(retried)} solves)" if len(retried) > 1 else ""
    return (
        f"; the default {_tolerance_label(ladder[0])} could not be met{where}, "
        f"so the solver was run again with {_tolerance_label(ladder[final])}"
    )


class _Failure(NamedTuple):
    """One rung of the tolerance ladder that did not solve the problem."""

    options: dict[str, Any]
    what: str
    iterations: int | None = None  # None: the solver raised instead of returning a status


def _failure_message(solver: str, failures: list[_Failure]) -> str:
    """Why no rung of the ladder solved the problem, and only advice that could help.

    ``max_iter`` is advised only when a solve used up its iterations (Clarabel's
    default ``CLARABEL_MAX_ITER`` unless given), looser tolerances only when the
    user's own were the only ones tried.
    """
    tried = "; ".join(f"{_tolerance_label(failure.options)}: {failure.what}" for failure in failures)
    advice = []

    def ran_out(failure: _Failure) -> bool:
        default = CLARABEL_MAX_ITER if solver == cp.CLARABEL else None
        most = failure.options.get("max_iter", default)
        return failure.iterations is not None and most is not None and failure.iterations >= int(most)

    if any(ran_out(failure) for failure in failures):
        advice.append("raise max_iter in solver_options")
    elif any(f.iterations is not None and "time_limit" in f.options and cp.USER_LIMIT in f.what for f in failures):
        advice.append("raise time_limit in solver_options")
    if len(failures) == 1:
        advice.append("loosen the tolerances in solver_options (tol_gap_abs, tol_gap_rel, tol_feas)")
    advice.append("check the data (units, scaling, bounds)")
    return f"cvxpy/{solver} did not solve the problem ({tried}); the result would not be reliable: " + ", or ".join(
        advice
    )


def _raise_infeasible(fit: Fit, lmi: _LinearMatrixInequality | None) -> None:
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
    def build(cls, system: LinearSystem, fit: Fit, eps: float) -> _LinearMatrixInequality:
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

        z = cp.Variable(self.slope.shape[1])
        stiffness = cp.reshape(self.slope @ z, (self.size, self.size), order="F") + self.offset
        problem = cp.Problem(cp.Minimize(0), [(stiffness + stiffness.T) / 2 >> 0])
        try:
            solve_problem(problem, solver=cp.CLARABEL)
        except SolverError:
            return False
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
