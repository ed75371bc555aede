"""The modal dynamic residual: update from incomplete modes without a reduction.

The unmeasured components of every mode are unknowns beside ``theta``. With
the test DOFs ``a`` and the others ``d``, mode ``i`` has the measured part
``phi_a,i`` (fixed) and the unknown part ``u_i``; the method solves

    min over theta, u_1..u_m of  sum_i || (K(theta) - lambda_i M) psi_i ||^2,
    psi_i = [phi_a,i; u_i],

the residual of Eq. (2), which is linear in ``u_i`` for fixed ``theta`` and
linear in ``theta`` for fixed ``u_i`` (bilinear). Variable projection
eliminates the ``u_i``: for given ``theta`` each is a sparse linear least
squares problem, solved through the augmented system
``[[I, D_i], [D_i^T, 0]]`` with ``D_i = (K - lambda_i M)[:, d]``; the reduced
problem in ``theta`` alone is solved by Gauss-Newton with Kaufman's Jacobian
``P_i^perp K_j psi_i`` and a backtracking line search, with bounds on
``theta`` enforced in every step. The problem is not convex: when the fit
from the nominal values is not exact, Gauss-Newton starts again from
stacked-system estimates and the lowest residual is kept.

No test-analysis model is built, so no reduction error enters: with exact
modes the exact parameters make the residual zero. Each evaluation costs one
sparse factorization per mode.

References: G. H. Golub and V. Pereyra, "The differentiation of pseudo-inverses
and nonlinear least squares problems whose variables separate", SIAM J. Numer.
Anal. 10 (1973) 413-432; L. Kaufman, "A variable projection method for solving
separable nonlinear least squares problems", BIT 15 (1975) 49-57; the modal
dynamic residual of Y. Zhu, Y. Wang et al. for structural model updating.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import (
    CONDENSATION_ROUNDOFF_SPREAD,
    DIVERGED_FACTOR,
    DYNAMIC_RESIDUAL_ACTIVE_RTOL,
    EXACT_FIT_RTOL,
    MAX_HALVINGS,
    STARTS_APART_RTOL,
)
from .._linalg._checks import is_choice, readonly
from .._linalg._gauss_newton import Backtracking, bounded_gauss_newton_step, damped_gauss_newton
from .._linalg.factorization import SingularMatrixError, lu_solver
from ..errors import DataError, IdentifiabilityError, OptionError, ReductionError, SolverError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..result import (
    DYNAMIC_RESIDUAL,
    MAX_ITER,
    OPTIMAL,
    SKIPPED,
    STALLED,
    IterationRecord,
    UpdateResult,
    group_result,
    relative_change,
)
from ..solvers._solve import solve
from ..solvers.bounds import Bounds, resolve_bounds, snap_to_bounds, value_tolerance
from ..system._build import build_system
from ..system._identifiability import Identifiability, diagnose_matrix
from ..system.validation import collinear_warnings, unit_warnings
from .iterated import check_iteration

__all__ = ["StartRecord", "dynamic_residual", "dynamic_residual_jacobian"]


#: The starts: the nominal values, then one-shot stacked-system estimates through these reductions.
START_NAMES = ("nominal", "guyan", "irs", "serep")


#: Default starts: IRS and SEREP estimates (Eq. 22) after the nominal values, tried only when the
#: nominal start's fit is not exact.
DEFAULT_STARTS = ("nominal", "irs", "serep")


#: The status of a start whose parameters ran away (``details["starts"]``; such a run never wins).
DIVERGED = "diverged"


class _Residual:
    """The projected dynamic residual of one model and one data set, evaluated at any ``theta``."""

    def __init__(self, model: ParameterizedModel, data: ModalData) -> None:
        require_model(model)
        if not isinstance(data, ModalData):
            raise DataError(f"data must be a ModalData, got {type(data).__name__}")
        self.model = model
        self.data = data
        n = model.n_dof
        self.active = data.model_dofs(n)
        self.dependent = np.setdiff1d(np.arange(n), self.active)

    def evaluate(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the residual ``e`` (n m,), Kaufman's Jacobian ``J`` (n m, p) and the shapes ``psi`` (n, m)."""
        model, data = self.model, self.data
        n, d = model.n_dof, self.dependent
        stiffness = model.stiffness(theta)
        residuals, jacobians = [], []
        shapes = np.zeros((n, data.n_modes))
        shapes[self.active] = data.shapes
        for i, eigenvalue in enumerate(data.eigenvalues):
            dynamic = sp.csc_array(stiffness - eigenvalue * model.mass)
            measured = dynamic[:, self.active] @ data.shapes[:, i]
            if d.size == 0:
                effects = np.column_stack([group @ shapes[:, i] for group in model.groups])
                residuals.append(measured)
                jacobians.append(effects)
                continue
            block = dynamic[:, d]
            scale = float(abs(block).max()) or 1.0
            augmented = sp.block_array([[sp.eye_array(n), block / scale], [(block / scale).T, None]], format="csc")
            try:
                solve = lu_solver(augmented)
            except SingularMatrixError:
                raise IdentifiabilityError(
                    f"mode {i}: the unmeasured components are not determined at this eigenvalue "
                    f"({eigenvalue:.6g}): (K - lambda M) restricted to the unmeasured DOFs is rank-deficient; "
                    "measure more DOFs"
                ) from None
            solution = solve(np.concatenate([measured, np.zeros(d.size)]))
            residuals.append(solution[:n])
            shapes[d, i] = -solution[n:] / scale
            effects = np.column_stack([group @ shapes[:, i] for group in model.groups])
            jacobians.append(solve(np.vstack([effects, np.zeros((d.size, model.n_groups))]))[:n])
        return np.concatenate(residuals), np.vstack(jacobians), shapes

    def diagnose(self, jacobian: np.ndarray) -> Identifiability:
        return diagnose_matrix(
            jacobian,
            self.model.nominal,
            self.model.names,
            n_test_dofs=self.active.size,
            n_modes=self.data.n_modes,
            subject="J",
        )


def dynamic_residual_jacobian(model: ParameterizedModel, data: ModalData, theta: Any = None) -> Identifiability:
    """Diagnose the Jacobian of the modal dynamic residual at ``theta`` (nominal when None).

    The local counterpart of the stacked system's diagnosis: its rank tells
    whether the data determine every group once the unmeasured mode
    components are unknowns too. See :func:`cvxupdate.identifiability`.
    """
    residual = _Residual(model, data)
    _, jacobian, _ = residual.evaluate(model.parameters(theta))
    return residual.diagnose(jacobian)


def dynamic_residual(
    model: ParameterizedModel,
    data: ModalData,
    *,
    bounds: Bounds = None,
    tol: float = 1e-10,
    max_iter: int = 50,
    starts: Sequence[str] = DEFAULT_STARTS,
) -> UpdateResult:
    """Update ``theta`` by the modal dynamic residual, keeping the unmeasured mode components as unknowns.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model; the iteration starts from its nominal values
        (moved into the bounds).
    data : ModalData
        Measured shapes at the test DOFs and their eigenvalues; any subset of
        DOFs, no reduction needed. The measured part is kept as given, so the
        shapes' scale (mass-normalized or not) only weights the modes.
    bounds : None or (lower, upper)
        Bounds on ``theta``, enforced in every Gauss-Newton step; e.g.
        ``(0, None)`` keeps every group value non-negative.
    tol : float, default 1e-10
        Stop when the relative change of theta falls to ``tol`` or below.
    max_iter : int, default 50
        At most this many Gauss-Newton steps (per start).
    starts : sequence of str, default ("nominal", "irs", "serep")
        Where Gauss-Newton starts: ``"nominal"`` (always first), then the
        one-shot submatrix estimates (Eq. 22) through the named reductions
        (``"guyan"``, ``"irs"``, ``"serep"``), moved into the bounds. The
        later starts run only when the nominal start's fit is not exact, and
        the lowest residual wins; a start whose estimate cannot be formed
        (rank-deficient stacked system, failed reduction) is skipped.
        ``("nominal",)`` runs once.

    Returns
    -------
    UpdateResult
        ``method="dynamic-residual"``, ``system=None``; ``residual_norm`` is
        the dynamic residual ``sqrt(sum_i ||(K - lambda_i M) psi_i||^2)``;
        ``history`` has one :class:`~cvxupdate.iterated.IterationRecord` per
        step; ``details["expanded"]`` is the :class:`~cvxupdate.ModalData` of
        the shapes ``psi_i`` at every DOF (the measured part and the fitted
        unmeasured part), ``details["identifiability"]`` the diagnosis of the
        Jacobian at the solution, ``details["iterations"]`` the step count
        and ``details["starts"]`` one :class:`StartRecord` per start tried.
        A run that stops at ``max_iter`` has ``status="max_iter"``, one whose
        line search cannot reduce the residual ``status="stalled"``; both have
        ``converged=False`` and a warning. Starts that end at different
        stationary points give a warning too, and so does an inexact fit
        whose later starts could not be formed.

    Raises
    ------
    DataError, ModelError, BoundsError, OptionError
        On bad input, before any work (OptionError for ``tol``, ``max_iter``
        or ``starts``); DataError also for the same mode twice
        (see :func:`cvxupdate.validation.check_modes`, whose warnings land in
        ``warnings``).
    IdentifiabilityError
        If the Jacobian at the start is rank-deficient (too few modes, or
        groups the data cannot separate), or the unmeasured components of a
        mode are not determined by the measured ones.

    Notes
    -----
    The objective is not convex in ``theta``: Gauss-Newton finds a stationary
    point near its start, and a model a factor 2 off can sit in the basin of
    a local minimum. On a 4-DOF truss bay with one group (nominal 1, exact 2,
    modes 1-2 at DOFs 0 and 1) the residual is 0.315 at the nominal value,
    has a local minimum 0.225 at theta = 1.179, a ridge 0.38 near 1.6 and
    is zero at 2: the nominal start converges to 1.179, the SEREP start to 2.
    The extra starts catch most such cases (on 1,117 generated structures
    the nominal start alone ended silently at a local minimum in 22, the
    default starts in 1; ``benchmarks/survey_dynamic_residual_starts.py``),
    but none is a guarantee: a residual well above the data's noise, or a
    warning that the problem is not convex, calls for better starts
    (``bounds``, a closer model).

    Examples
    --------
    Paper Problem 2, exact modes 1 and 2 at DOFs 2, 5, 6, 7, 8: no reduction
    error is left.

    >>> import cvxupdate as cu
    >>> tam = cu.problems.kabe_tam()
    >>> res = cu.methods.dynamic_residual(tam.model, tam.exact_modes(2))
    >>> res.theta.round(8).tolist(), res.converged
    ([50.0, 40.0, 60.0, 20.0, 30.0, 10.0], True)
    """
    residual = _Residual(model, data)
    tol, max_iter = check_iteration(tol, max_iter)
    names = _check_starts(starts)
    lower, upper = resolve_bounds(bounds, model.nominal, model.names)
    start = np.clip(model.nominal, lower, upper)
    first = _Run("nominal", start)
    errors, jacobian, shapes = residual.evaluate(start)
    # The measured modes checked at the start's fitted shapes, as build_system checks the expanded ones
    # (DataError for the same mode twice); their unit is checked at the solution's shapes (below).
    notes = collinear_warnings(data, shapes, model)
    residual.diagnose(jacobian).require()
    runs = [first]
    first.finish(*_gauss_newton(residual, start, (errors, jacobian, shapes), lower, upper, tol, max_iter))
    first.check_divergence(model)
    # Not an exact fit: the objective is not convex, so the stacked-system estimates are starts too.
    for name in names[1:]:
        if any(run.exact(model) for run in runs if run.theta is not None):
            break
        runs.append(_Run(name, None))
        try:
            theta0 = np.clip(_stacked_estimate(model, data, name), lower, upper)
            runs[-1].theta0 = theta0
            runs[-1].finish(*_gauss_newton(residual, theta0, None, lower, upper, tol, max_iter))
            runs[-1].check_divergence(model)
        except (DataError, IdentifiabilityError, ReductionError, SolverError) as error:
            # SolverError: the normal equations refused the estimate's stacked system (a start, skipped)
            runs[-1].note = str(error)
    finished = [run for run in runs if run.theta is not None and run.status != DIVERGED]
    if not finished:
        raise SolverError(
            "the dynamic residual diverged from every start ("
            + "; ".join(run.note for run in runs if run.status == DIVERGED)
            + "): the residual only falls as parameters grow without bound, so it has no minimum there; "
            "give bounds (e.g. bounds=(0, None)), measure more DOFs or check the data"
        )
    best = min(finished, key=lambda run: run.residual_norm)
    result = _result(residual, best, lower, upper, tol, runs)
    assert best.shapes is not None, "a finished run has its shapes"
    notes += unit_warnings(data, best.shapes, model)  # the fitted shapes reproduce the data: units judged there
    return dataclasses.replace(result, warnings=notes + result.warnings) if notes else result


@dataclasses.dataclass
class _Run:
    """One Gauss-Newton run of the dynamic residual from one start."""

    start: str
    theta0: np.ndarray | None
    theta: np.ndarray | None = None
    errors: np.ndarray | None = None
    jacobian: np.ndarray | None = None
    shapes: np.ndarray | None = None
    history: list[IterationRecord] = dataclasses.field(default_factory=list)
    status: str = SKIPPED
    note: str = ""

    def finish(self, theta, errors, jacobian, shapes, history, status) -> None:
        self.theta, self.errors, self.jacobian, self.shapes = theta, errors, jacobian, shapes
        self.history, self.status = history, status

    @property
    def residual_norm(self) -> float:
        assert self.errors is not None, "only a run that finished (theta is not None) has a residual"
        return float(np.linalg.norm(self.errors))

    def check_divergence(self, model: ParameterizedModel) -> None:
        """A run whose parameters ran away (by ``DIVERGED_FACTOR``) ended at no minimum: mark it, never optimal."""
        if self.theta is None:
            return
        scale = np.maximum(np.abs(model.nominal), np.abs(self.theta0 if self.theta0 is not None else model.nominal))
        scale = np.where(scale > 0, scale, 1.0)
        runaway = np.flatnonzero(~np.isfinite(self.theta) | (np.abs(self.theta) > DIVERGED_FACTOR * scale))
        if runaway.size:
            j = int(runaway[np.argmax(np.abs(self.theta[runaway]) / scale[runaway])])
            self.note = (
                f"the {self.start} start diverged: {model.names[j]} ran to {self.theta[j]:.3g} "
                f"(from {model.nominal[j]:.3g})"
            )
            self.status = DIVERGED

    def exact(self, model: ParameterizedModel) -> bool:
        """Whether the fit is exact to round-off (no start can lower the residual)."""
        forces = model.stiffness(self.theta) @ self.shapes
        return self.residual_norm <= EXACT_FIT_RTOL * float(np.linalg.norm(forces))

    def record(self) -> StartRecord:
        theta0 = None if self.theta0 is None else readonly(self.theta0.copy())
        theta = None if self.theta is None else readonly(self.theta.copy())
        norm = float("nan") if self.theta is None else self.residual_norm
        return StartRecord(self.start, theta0, theta, norm, self.status, len(self.history), self.note)


@dataclasses.dataclass(frozen=True)
class StartRecord:
    """What one start of :func:`dynamic_residual` gave (``details["starts"]``).

    ``start`` is ``"nominal"`` or the stacked-system estimate's reduction;
    ``theta0`` the start (None when its estimate could not be formed, ``note``
    then says why), ``theta`` and ``residual_norm`` where its Gauss-Newton run
    ended, ``status`` ("optimal", "max_iter", "stalled" or SKIPPED) and
    ``iterations`` its steps.
    """

    start: str
    theta0: np.ndarray | None
    theta: np.ndarray | None
    residual_norm: float
    status: str
    iterations: int
    note: str = ""


def _check_starts(starts: Any) -> tuple[str, ...]:
    names = (starts,) if isinstance(starts, str) else tuple(starts) if isinstance(starts, (list, tuple)) else ()
    if not names or names[0] != "nominal" or not all(is_choice(name, START_NAMES) for name in names):
        raise OptionError(
            f"starts must be 'nominal' followed by any of {START_NAMES[1:]} (stacked-system estimates), got {starts!r}"
        )
    return names


def _stacked_estimate(model: ParameterizedModel, data: ModalData, reduction: str) -> np.ndarray:
    """The one-shot submatrix estimate through ``reduction`` (Eq. 22), a start for the dynamic residual."""
    system = build_system(model, data, reduction, check=False)
    return np.asarray(solve(system, "normal").theta)


def _gauss_newton(
    residual: _Residual,
    theta: np.ndarray,
    evaluated: tuple | None,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    max_iter: int,
) -> tuple:
    """Gauss-Newton with backtracking from ``theta``; returns theta, e, J, psi, the history and the status."""
    state = evaluated if evaluated is not None else residual.evaluate(theta)
    history: list[IterationRecord] = []

    def evaluate(trial: np.ndarray) -> tuple | None:
        try:
            return residual.evaluate(trial)
        except IdentifiabilityError:
            return None  # (K - lambda M)[:, d] loses rank there: the residual is undefined, step back

    end_theta, end_state, status = bounded_descent(evaluate, theta, state, lower, upper, tol, max_iter, history)
    errors, jacobian, shapes = end_state
    return end_theta, errors, jacobian, shapes, history, status


def residual_cost(state: tuple) -> float:
    """``||e||^2`` of a state ``(e, J, ...)``: what the bounded descent lowers."""
    return float(state[0] @ state[0])


def bounded_descent(
    evaluate: Callable[[np.ndarray], tuple | None],
    theta: np.ndarray,
    state: tuple,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    max_iter: int,
    history: list[IterationRecord],
    floor: float = 0.0,
    exact_jacobian: bool = False,
) -> tuple[np.ndarray, tuple, str]:
    """Gauss-Newton with backtracking on the bounded step, for residuals whose state is ``(e, J, ...)``.

    The dynamic residual and the exact path share it: each accepted step is
    appended to ``history`` (numbered on from its length) and the descent
    stops when the relative change of theta is at most ``tol``, or when the
    cost ``||e||^2`` is at most CONDENSATION_ROUNDOFF_SPREAD times ``floor``
    (the round-off of its evaluation) and the linear model of a step that no
    bound cuts lowers it by at most ``floor`` (no evaluation can show that
    gain; the :class:`Backtracking` floor), or when the cost itself is at most
    ``floor``. Returns theta, the state there and the status (optimal, stalled
    or max_iter).

    With ``exact_jacobian`` (``J`` is the residual's exact Jacobian) and a
    ``floor``, a trial point whose cost rose by no more than the cost's
    round-off, ``2 sqrt(floor) ||e|| + floor``, is taken where the projected
    gradient ``J^T e`` is smaller there (:class:`Backtracking`): with noisy
    data the cost stops resolving the steps well before stationarity, and
    halving them until the cost falls by chance ended runs 1e-6 short of it.
    """
    if residual_cost(state) <= floor:
        return theta, state, OPTIMAL

    def step_taken(iteration: int, previous: np.ndarray, theta: np.ndarray, state: tuple) -> bool:
        change = relative_change(theta, previous)
        record = IterationRecord(len(history) + 1, readonly(theta.copy()), change, float(np.linalg.norm(state[0])))
        history.append(record)
        return change <= tol or residual_cost(state) <= floor

    damping = Backtracking(
        step=lambda state, theta: bounded_gauss_newton_step(state[1], state[0], theta, lower, upper),
        cost=residual_cost,
        settled=lambda trial, theta: relative_change(trial, theta) <= tol,
        lower=lower,
        upper=upper,
        max_halvings=MAX_HALVINGS,
        predicted=lambda state, step: residual_cost((state[0] + state[1] @ step,)),
        floor=floor,
        spread=CONDENSATION_ROUNDOFF_SPREAD,
        **(_gradient_judge(floor) if exact_jacobian and floor > 0 else {}),
    )
    end = damped_gauss_newton(evaluate, theta, state, damping, max_iter=max_iter, step_taken=step_taken)
    status = OPTIMAL if end.converged else (STALLED if end.stalled else MAX_ITER)
    return end.theta, end.state, status


def _gradient_judge(floor: float) -> dict[str, Callable[[tuple], Any]]:
    """:class:`Backtracking`'s ``gradient`` and ``roundoff`` for states ``(e, J, ...)`` whose cost's floor is
    ``floor`` (the squared round-off of ``e``)."""
    return {
        "gradient": lambda state: state[1].T @ state[0],
        "roundoff": lambda state: 2.0 * np.sqrt(floor * residual_cost(state)) + floor,
    }


def _result(
    residual: _Residual,
    run: _Run,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    runs: list[_Run],
) -> UpdateResult:
    model = residual.model
    assert run.theta is not None and run.jacobian is not None, "the best run is one that finished"
    theta, history, status = run.theta, run.history, run.status
    theta, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, DYNAMIC_RESIDUAL_ACTIVE_RTOL))
    converged = status == OPTIMAL
    steps = len(history)
    last = history[-1].relative_change if history else float("nan")
    message = (
        f"variable-projection Gauss-Newton from the {run.start} start, {steps} step(s), last relative change {last:.3g}"
    )
    warnings: tuple[str, ...] = ()
    if status == MAX_ITER:
        warnings = (f"the dynamic residual did not settle within max_iter = {steps} steps (tol = {tol:g})",)
    elif status == STALLED:
        warnings = ("the line search could not reduce the dynamic residual; theta is the last accepted step",)
    diverged = [other for other in runs if other.status == DIVERGED]
    if diverged:
        warnings += (
            "; ".join(other.note for other in diverged)
            + ": the residual falls there only as a parameter runs away (no minimum); the dynamic residual is "
            f"not convex and the result, the lowest stationary point found (from the {run.start} start), may be a "
            "local minimum; bounds (e.g. bounds=(0, None)) keep such starts physical",
        )
    others = [other for other in runs if other is not run and other.theta is not None and other.status != DIVERGED]
    apart = [
        other
        for other in others
        if other.theta is not None and relative_change(other.theta, run.theta) > STARTS_APART_RTOL
    ]
    if len(runs) > 1 and not others and not diverged and not run.exact(model):
        warnings += (
            "only the nominal start ran (no stacked-system estimate could be formed, see details['starts']): "
            "the dynamic residual is not convex, and a residual norm above the data's noise may be a local minimum",
        )
    if apart and not run.exact(model):
        ends = ", ".join(f"{other.start}: {other.residual_norm:.3g}" for other in [run, *apart])
        warnings += (
            "the starts ended at different stationary points of the dynamic residual (residual norms "
            f"{ends}): it is not convex and the lowest found, from the {run.start} start, may still be a local "
            "minimum",
        )
    details = {
        "expanded": ModalData(run.shapes, residual.data.eigenvalues),
        "identifiability": residual.diagnose(run.jacobian),
        "iterations": steps,
        "starts": tuple(each.record() for each in runs),
    }
    return group_result(
        model,
        theta,
        method=DYNAMIC_RESIDUAL,
        message=message,
        residual_norm=run.residual_norm,
        active_bounds=active,
        details=details,
        status=status,
        system=None,
        history=tuple(history),
        converged=converged,
        warnings=warnings,
    )
