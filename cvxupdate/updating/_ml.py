"""Maximum-likelihood (weighted output-error) refinement of a fast estimate.

The submatrix fit is an equation-error estimator: the noisy shapes enter both
``L`` and ``r``. Under the Gaussian noise of a :class:`~cvxupdate.NoiseModel` the
maximum-likelihood estimate minimizes instead the noise-weighted output-error
residuals of :class:`~cvxupdate.system._fisher.OutputError` (eigenvalues, and
shapes at the test DOFs with an unknown scale per mode projected out), whose
Fisher information gives the Cramer-Rao bound. That objective is nonlinear
(one eigensolution per evaluation); it is minimized from the fast estimate by
the bounded Levenberg-Marquardt loop the sensitivity method also uses
(:func:`cvxupdate._linalg._gauss_newton.damped_gauss_newton`), with the safeguards
that keep it from running away:

- the model modes are paired with the measured ones by MAC at every evaluation;
- the parameters are scaled by ``max(|start|, |theta0|)``;
- a trust region ``ML_TRUST_RADIUS`` in those units caps every step;
- the bounds hold in every step, and a trial point where ``K(theta)`` is not
  positive definite is refused (the step is damped);
- the start is the better (lower objective) of the fast estimate, projected on
  the bounds, and the nominal values;
- when no step lowers the objective, the start is returned with a warning;
- it stops when a step no longer matters statistically: the Gauss-Newton step from the accepted point
  would lower the objective (a chi-square) by at most ``ML_DECREASE_ATOL`` (theta would move by at most
  1e-3 standard deviations), besides the step and decrease tests that an exact fit converges by.
"""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType
from typing import Any

import numpy as np

from .._defaults import (
    DAMPING_DECREASE,
    DAMPING_INCREASE,
    MIN_DAMPING,
    ML_CHI2_SIGMAS,
    ML_COST_RTOL,
    ML_DAMPING,
    ML_DECREASE_ATOL,
    ML_DECREASE_RTOL,
    ML_EXACT_COST,
    ML_MAX_DAMPING,
    ML_MAX_ITER,
    ML_STALL_RTOL,
    ML_STEP_TOL,
    ML_STUCK_FACTOR,
    ML_STUCK_RTOL,
    ML_STUCK_STEPS,
    ML_TRUST_RADIUS,
    SENSITIVITY_ACTIVE_RTOL,
    STEP_TEST_DAMPING,
    WEAK_GROUP_SD_RTOL,
)
from .._linalg._checks import is_choice, readonly
from .._linalg._gauss_newton import LevenbergMarquardt, damped_gauss_newton
from ..errors import OptionError, SolverError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ..result import MAX_ITER, OPTIMAL, STALLED, IterationRecord, UpdateResult, group_result, relative_change
from ..solvers.bounds import Bounds, resolve_bounds, snap_to_bounds, value_tolerance
from ..system._fisher import OutputError, OutputErrorState, bound_from_information, equation_error_covariance
from ..system._noise import NoiseModel, as_noise_model

__all__ = ["ML", "REFINEMENTS", "check_refine", "refine_ml", "with_noise_covariance"]

#: The method name of a maximum-likelihood refinement's result.
ML = "ml"
#: What ``cu.update(..., refine=...)`` accepts.
REFINEMENTS = (ML,)


def check_refine(refine: Any, noise: Any) -> NoiseModel | None:
    """Check ``refine`` and ``noise`` of :func:`cvxupdate.update`; return the noise model (None without one).

    Raises
    ------
    OptionError
        On an unknown ``refine``, or ``refine="ml"`` without a noise model.
    DataError
        On a malformed noise model.
    """
    if refine is not None and not is_choice(refine, REFINEMENTS):
        raise OptionError(f"unknown refine {refine!r}; choose None or one of {list(REFINEMENTS)}")
    if refine is not None and noise is None:
        raise OptionError("refine='ml' weighs the residuals by the measurement noise: give noise=cu.NoiseModel(...)")
    return None if noise is None else as_noise_model(noise)


def refine_ml(
    model: ParameterizedModel,
    data: ModalData,
    noise: NoiseModel,
    start: UpdateResult,
    *,
    bounds: Bounds = None,
    max_iter: int = ML_MAX_ITER,
    n_modes: int | None = None,
) -> UpdateResult:
    """Refine ``start`` to the maximum-likelihood estimate of theta under ``noise``.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model (its nominal values are the second start).
    data : ModalData
        The measured modes, at every DOF or at test DOFs.
    noise : NoiseModel
    start : UpdateResult
        The fast estimate (the submatrix fit or the dynamic residual).
    bounds : None, (lower, upper), cu.bounds.relative(...) or cu.bounds.physical()
        Held in every step.
    max_iter : int
        At most this many accepted steps.
    n_modes : int, optional
        Model modes per eigensolution for the MAC pairing.

    Returns
    -------
    UpdateResult
        ``method="ml"``; ``covariance`` is the Cramer-Rao bound at the solution
        (the inverse Fisher information of the free groups; zero for groups on
        a bound); ``residual_norm`` the weighted output-error norm;
        ``history`` one record per accepted step. ``details``: ``"start"``
        (the fast result), ``"start_theta"`` (where the iteration began),
        ``"cost"`` (``||residual||^2``, twice the negative log-likelihood up to a
        constant), ``"pairs"``, ``"mac"``, ``"scales"``, ``"n_eigensolutions"``,
        ``"fallback"`` (True when no step lowered the objective), ``"uncertainty"``
        (``"crlb"``: where the covariance comes from), ``"chi2"`` and
        ``"chi2_dof"`` (the cost and its degrees of freedom; a cost above
        ``dof + ML_CHI2_SIGMAS sqrt(2 dof)`` is warned). The start's warnings
        are kept, each prefixed by the start's method: they describe it.

    Raises
    ------
    SolverError
        If ``K(theta)`` is not positive definite at either start.
    """
    assert start.theta is not None
    lower, upper = resolve_bounds(bounds, model.nominal, model.names)
    problem = OutputError(model, data, noise, n_modes)
    nominal = np.clip(np.array(model.nominal, dtype=np.float64), lower, upper)
    fast = np.array(start.theta, dtype=np.float64)
    outside = (fast < lower) | (fast > upper)
    candidates = [np.clip(fast, lower, upper), np.where(outside, nominal, fast), nominal]
    starts: list[tuple[np.ndarray, OutputErrorState]] = []
    for candidate in candidates:
        if any(np.array_equal(candidate, seen) for seen, _ in starts):
            continue
        evaluated = problem.evaluate(candidate, reject_failure=True)
        if evaluated is not None:
            starts.append((candidate, evaluated))
    if not starts:
        raise SolverError(
            "the maximum-likelihood refinement cannot start: K(theta) is not positive definite at the fast "
            "estimate (projected on the bounds) nor at the nominal values; give bounds such as cu.bounds.physical()"
        )
    starts.sort(key=lambda pair: pair[1].cost)
    theta, state = starts[0]
    first_cost = state.cost
    reference = np.maximum(np.abs(theta), np.abs(model.nominal))
    scale = np.where(reference > 0, reference, 1.0)
    # A fit far worse than the noise explains (the chi-square of its degrees of freedom) is a local
    # minimum: the other starts are tried, until one is plausible, and the lowest end is kept.
    limit = chi_square_limit(max(degrees_of_freedom(state, model, data, noise), 1))
    runs = [_descend(problem, theta, state, lower, upper, scale, int(max_iter), limit)]
    for other, other_state in starts[1:]:
        if min(run[0].state.cost for run in runs) <= limit:
            break
        runs.append(_descend(problem, other, other_state, lower, upper, scale, int(max_iter), limit))
    end, history, start_theta = min(runs, key=lambda run: run[0].state.cost)
    if end.state.cost > limit and data.n_modes > 1:
        # Still implausible (typically two model modes in the wrong order near the start): continue from the
        # fit of the lowest half of the modes, whose pairing is unambiguous, to all of them.
        lowest = sorted(np.argsort(data.eigenvalues)[: (data.n_modes + 1) // 2].tolist())
        partial_start = replace(start, theta=readonly(end.theta.copy()))
        partial = refine_ml(
            model, data.select(lowest), noise.select(lowest), partial_start, bounds=bounds, max_iter=max_iter
        )
        assert partial.theta is not None
        continued = problem.evaluate(np.array(partial.theta, dtype=np.float64), reject_failure=True)
        if continued is not None:
            run = _descend(problem, np.array(partial.theta, dtype=np.float64), continued, lower, upper, scale, max_iter)
            if run[0].state.cost < end.state.cost:
                end, history, start_theta = run
    theta, state = end.theta, end.state
    fallback = end.steps == 0 and not end.converged
    warnings: tuple[str, ...] = ()
    if fallback:
        warnings = (
            f"the maximum-likelihood refinement found no step that lowers its objective {first_cost:.6g} from the "
            "start; the starting estimate is returned",
        )
    elif end.stalled:
        warnings = (
            f"the maximum-likelihood refinement stalled after {end.steps} steps (objective {state.cost:.6g}); "
            "no damped step lowers it further",
        )
    elif not end.converged:
        warnings = (f"the maximum-likelihood refinement did not meet its stopping rule in {max_iter} steps",)
    if state.macs.min() < 0.5:
        warnings += (f"a measured mode pairs with MAC {state.macs.min():.3f} < 0.5; check the pairing",)
    consistency, inconsistent = _consistency(state, model, data, noise)
    if inconsistent:
        warnings += (
            f"the maximum-likelihood fit {inconsistent}: the noise model understates the noise, the model "
            "cannot reproduce the data (model-form error), or the refinement ended in a local minimum",
        )
    theta, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, SENSITIVITY_ACTIVE_RTOL, scale))
    covariance = _free_bound(state, theta, active == 0, model.names, data)
    warnings += _weakly_determined(covariance, theta, model.nominal, model.names, "Cramer-Rao bound at the solution")
    status = OPTIMAL if (end.converged or fallback) else (STALLED if end.stalled else MAX_ITER)
    return group_result(
        model,
        theta,
        method=ML,
        message=(
            f"maximum-likelihood refinement of the {start.method!r} estimate: {end.steps} Levenberg-Marquardt "
            f"steps, {problem.eigensolutions} eigensolutions, objective {first_cost:.6g} -> {state.cost:.6g}"
        ),
        residual_norm=state.norm,
        active_bounds=active,
        details={
            "start": start,
            "start_theta": readonly(start_theta),
            "cost": state.cost,
            "pairs": readonly(state.partners.copy()),
            "mac": readonly(state.macs.copy()),
            "scales": readonly(state.scales.copy()),
            "n_eigensolutions": problem.eigensolutions,
            "fallback": fallback,
            "uncertainty": "crlb",
            **consistency,
        },
        status=status,
        covariance=readonly(covariance),
        history=tuple(history),
        converged=bool(end.converged or fallback),
        # The fast estimate's warnings describe the start (its reduction error, its iteration), not this result.
        warnings=tuple(f"the {start.method!r} start: {warning}" for warning in start.warnings) + warnings,
    )


def scaled_step_record(
    iteration: int, previous: np.ndarray, theta: np.ndarray, state: Any, scale: np.ndarray, damping: float
) -> tuple[IterationRecord, float]:
    """The record of one Levenberg-Marquardt step of an output-error fit (the ML refinement, the sensitivity peer).

    ``state`` has the residual's ``norm`` and the paired modes' ``macs``; the
    step is measured in the units of ``scale`` (the parameter scaling), and
    returned beside the record.
    """
    step_norm = float(np.linalg.norm((theta - previous) / scale))
    record = IterationRecord(
        iteration,
        readonly(theta.copy()),
        relative_change(theta, previous),
        state.norm,
        step_norm=step_norm,
        damping=damping,
        min_mac=float(state.macs.min()),
    )
    return record, step_norm


def with_bound_covariance(result: UpdateResult, data: ModalData, noise: NoiseModel) -> UpdateResult:
    """The exact incomplete-DOF result with the Cramer-Rao bound at its solution as covariance.

    The exact path (``reduction="dynamic"``) carries no reduction error but is
    not the maximum-likelihood estimator: the bound at its solution is the
    covariance it would have if it were efficient (``refine="ml"`` makes it
    so). ``details["uncertainty"]`` is ``"bound at the solution"``;
    ``details["chi2"]`` and ``details["chi2_dof"]`` the output-error cost at the
    solution and its degrees of freedom, and a cost that the noise model
    cannot explain (the estimate is biased by the shape noise) is warned,
    naming ``refine="ml"``.
    """
    if result.theta is None or result.model is None:
        return result
    model, theta = result.model, np.array(result.theta, dtype=np.float64)
    tested, state = _tested(result, model, theta, data, noise)
    if state is None:
        return tested
    covariance = _free_bound(state, theta, np.asarray(result.active_bounds) == 0, model.names, data)
    details = MappingProxyType({**tested.details, "uncertainty": "bound at the solution"})
    weak = _weakly_determined(covariance, theta, _nominal(result), model.names, "Cramer-Rao bound at the solution")
    return replace(tested, covariance=readonly(covariance), details=details, warnings=(*tested.warnings, *weak))


def with_noise_covariance(result: UpdateResult, data: ModalData, noise: NoiseModel, plain: bool) -> UpdateResult:
    """The stacked-system result with its covariance from the noise model (the sandwich form).

    ``plain``: the fit was unweighted and unregularized, so that the estimate
    is the least-squares map of Eq. 22 whose first-order sandwich
    :func:`~cvxupdate.system._fisher.equation_error_covariance` is; otherwise the
    result keeps its covariance, with a warning. ``details["uncertainty"]`` is
    ``"sandwich"`` when the covariance is replaced. Every estimate, weighted,
    regularized or from the dynamic residual too, is tested against the noise
    model as in :func:`with_bound_covariance` (one eigensolution): a sandwich
    covariance describes the spread of a fit, not its bias, which noisy
    shapes make large.
    """
    model = result.system.model if result.system is not None else result.model
    if result.theta is None or model is None:
        return result
    theta = np.array(result.theta, dtype=np.float64)
    tested, _ = _tested(result, model, theta, data, noise)
    if result.system is None:  # the dynamic residual: tested, no sandwich
        return tested
    if not plain:
        note = (
            "the noise model's covariance is the sandwich of the plain least-squares fit; this fit is weighted or "
            "regularized, so its covariance is left as the solver's"
        )
        return replace(tested, warnings=(*tested.warnings, note))
    free = np.asarray(result.active_bounds) == 0
    system = result.system
    covariance = equation_error_covariance(model, data, noise, system.reduction, theta, free, system.matrix)
    details = MappingProxyType({**tested.details, "uncertainty": "sandwich"})
    weak = _weakly_determined(covariance, theta, model.nominal, model.names, "sandwich covariance")
    return replace(tested, covariance=covariance, details=details, warnings=(*tested.warnings, *weak))


def _free_bound(
    state: OutputErrorState, theta: np.ndarray, free: np.ndarray, names: tuple[str, ...], data: ModalData
) -> np.ndarray:
    """The Cramer-Rao bound at ``theta`` over the ``free`` groups; a group held on a bound has none (zero)."""
    covariance = np.zeros((theta.size, theta.size))
    if free.any():
        kept = tuple(name for name, keep in zip(names, free, strict=True) if keep)
        covariance[np.ix_(free, free)] = bound_from_information(
            state.information[:, free], theta[free], kept, data
        ).covariance
    return covariance


def _nominal(result: UpdateResult) -> np.ndarray:
    """The analytical model's values: ``theta - s`` (a result's ``model`` is the updated one; theta without s)."""
    theta = np.asarray(result.theta, dtype=np.float64)
    return theta if result.s is None else theta - np.asarray(result.s, dtype=np.float64)


def _weakly_determined(
    covariance: np.ndarray, theta: np.ndarray, nominal: np.ndarray, names: tuple[str, ...], source: str
) -> tuple[str, ...]:
    """A warning naming the groups whose standard deviation is infinite (not determined) or exceeds
    WEAK_GROUP_SD_RTOL of ``max(|theta|, |theta0|)``, NaN counted as such; none when every group is
    determined closer than that. A group whose scale is zero (theta and theta0 both 0) has no relative
    spread to judge and is skipped; so is one with zero variance (held on a bound)."""
    scale = np.maximum(np.abs(theta), np.abs(np.asarray(nominal, dtype=np.float64)))
    variance = np.diag(covariance)
    with np.errstate(invalid="ignore", divide="ignore"):
        relative = np.sqrt(np.abs(variance)) / scale
    judged = (scale > 0) & (variance != 0)
    undetermined = judged & np.isposinf(variance)
    weak = judged & ~undetermined & ~(relative <= WEAK_GROUP_SD_RTOL)
    if not (weak.any() or undetermined.any()):
        return ()
    parts = []
    if weak.any():
        order = np.flatnonzero(weak)[np.argsort(-np.nan_to_num(relative[weak], nan=np.inf))]
        shown = ", ".join(f"{names[j]} ({relative[j]:.0%})" for j in order[:5])
        more = f" and {order.size - 5} more" if order.size > 5 else ""
        parts.append(
            f"the data determine {shown}{more} only weakly: the {source} gives a standard deviation above "
            f"{WEAK_GROUP_SD_RTOL:.0%} of max(|estimate|, |nominal|)"
        )
    if undetermined.any():
        listed = ", ".join(names[j] for j in np.flatnonzero(undetermined)[:5])
        more = f" and {int(undetermined.sum()) - 5} more" if undetermined.sum() > 5 else ""
        parts.append(f"the data do not determine {listed}{more} (the {source} is infinite)")
    return (
        "; ".join(parts) + ": so wide, that first-order covariance need not describe the estimate's spread, "
        "and neither the estimate nor its uncertainty should be trusted there (more modes, or test DOFs "
        "where these groups strain the structure, less noise, or merging them with a neighbouring group)",
    )


def _tested(
    result: UpdateResult, model: ParameterizedModel, theta: np.ndarray, data: ModalData, noise: NoiseModel
) -> tuple[UpdateResult, OutputErrorState | None]:
    """``result`` with the chi-square test of its estimate (details and, where it fails, a warning), and the
    output-error state at the estimate (None where there is none: warned)."""
    state = OutputError(model, data, noise).evaluate(theta, reject_failure=True)
    if state is None:
        return replace(result, warnings=(*result.warnings, _NO_STATE)), None
    consistency, inconsistent = _consistency(state, model, data, noise)
    warnings = result.warnings + ((_biased(inconsistent),) if inconsistent else ())
    return replace(result, details=MappingProxyType({**result.details, **consistency}), warnings=warnings), state


#: The warning of a fast estimate with no output-error state (``K(theta)`` not positive definite, or no eigensolution).
_NO_STATE = (
    "the model at the estimate has no modes to compare with the data (K(theta) is not positive definite there, or "
    "its eigensolution failed), so it cannot be the structure the data come from; an equation-error fit of noisy "
    "shapes is biased so (the group values shrink): refine='ml' gives the maximum-likelihood estimate"
)


def degrees_of_freedom(state: OutputErrorState, model: ParameterizedModel, data: ModalData, noise: NoiseModel) -> int:
    """The output-error residuals less the fitted group values and shape scales (zero or less: no test)."""
    return state.residual.size - model.n_groups - (data.n_modes if noise.uses_shapes else 0)


def chi_square_limit(dof: int) -> float:
    """The largest output-error cost an estimate within the noise plausibly has: ML_CHI2_SIGMAS above the mean."""
    return dof + ML_CHI2_SIGMAS * np.sqrt(2.0 * dof)


def _consistency(
    state: OutputErrorState, model: ParameterizedModel, data: ModalData, noise: NoiseModel
) -> tuple[dict[str, float], str]:
    """The chi-square test of an estimate against the noise model.

    At the true values the whitened output-error residuals are standard
    normal, so their cost ``||residual||^2`` is about ``chi2(dof)``
    (``dof`` the residuals less the fitted values and scales). Returns
    ``details`` entries ``"chi2"`` and ``"chi2_dof"``, and a description of
    the misfit when the cost exceeds :func:`chi_square_limit` ("" otherwise).
    """
    dof = degrees_of_freedom(state, model, data, noise)
    cost = state.cost
    entries = {"chi2": cost, "chi2_dof": float(max(dof, 0))}
    if dof <= 0 or cost <= chi_square_limit(dof):  # no residual left over the fitted values: nothing to test
        return entries, ""
    return entries, (
        f"leaves an output-error chi-square of {cost:.3g} where the noise model explains {dof} +- "
        f"{np.sqrt(2.0 * dof):.3g} ({cost / dof:.3g} times)"
    )


def _biased(inconsistent: str) -> str:
    """The warning of a fast estimate that the noise model refutes."""
    return (
        f"the estimate is not consistent with the noise model: it {inconsistent}. The causes: noisy shapes bias an "
        "equation-error fit (the group values shrink), a reduction error (reduction_error), a noise model that "
        "understates the noise, or a model-form error; refine='ml' (the maximum-likelihood estimate, on the full "
        "model) removes the first two"
    )


def _predicted_decrease(state: OutputErrorState) -> float:
    """How much the (unbounded) Gauss-Newton step from ``state`` would lower its objective: ``||P_J r||^2``,
    the residual's part in the range of the Jacobian (the square of the step's length in the Fisher metric).
    Never less than the decrease a bounded or rank-deficient step can give (a plain QR spans at least the
    range), so the test it serves can only stop later, never too early."""
    if state.residual.size == 0:
        return 0.0
    orthogonal = np.linalg.qr(state.jacobian)[0]
    return float(np.sum((orthogonal.T @ state.residual) ** 2))


def _resolved(state: OutputErrorState) -> bool:
    """Whether no step from ``state`` can matter: the Gauss-Newton step would lower the objective by at most
    ML_DECREASE_ATOL (it would move each value by at most 1e-3 of its standard deviation) and by at most
    ML_DECREASE_RTOL of it (an exact fit of exact data goes on to round-off)."""
    decrease = _predicted_decrease(state)
    return decrease <= ML_DECREASE_ATOL and decrease <= ML_DECREASE_RTOL * state.cost


def _descend(
    problem: OutputError,
    theta: np.ndarray,
    state: OutputErrorState,
    lower: np.ndarray,
    upper: np.ndarray,
    scale: np.ndarray,
    max_iter: int,
    implausible: float = np.inf,
) -> tuple[Any, list[IterationRecord], np.ndarray]:
    """One bounded, trust-region Levenberg-Marquardt descent; returns its end, history and start.

    A descent that after ``ML_STUCK_STEPS`` steps is still above ``ML_STUCK_FACTOR x implausible``
    and has lowered its objective by less than ``ML_STUCK_RTOL`` of it over its last ``ML_STUCK_STEPS // 2`` steps
    is in a wrong basin (a local minimum of swapped modes): it is given up (ended as stalled), so that
    the next start is tried sooner.
    """
    stuck: list[bool] = []
    lm = LevenbergMarquardt(
        lambda s: s.jacobian * scale,
        lambda s: s.residual,
        lambda s: s.norm,
        lower,
        upper,
        scale,
        damping=ML_DAMPING,
        schedule=(DAMPING_DECREASE, DAMPING_INCREASE, MIN_DAMPING, ML_MAX_DAMPING),
        radius=ML_TRUST_RADIUS,
    )
    history: list[IterationRecord] = []
    costs = [state.cost]

    def step_taken(iteration: int, previous: np.ndarray, theta: np.ndarray, state: OutputErrorState) -> bool:
        record, step_norm = scaled_step_record(iteration, previous, theta, state, scale, lm.mu)
        history.append(record)
        drop = costs[-1] - state.cost
        costs.append(state.cost)
        if iteration >= ML_STUCK_STEPS and state.cost > ML_STUCK_FACTOR * implausible:
            if costs[-1 - ML_STUCK_STEPS // 2] - state.cost < ML_STUCK_RTOL * state.cost:
                stuck.append(True)
                return True
        small = step_norm <= ML_STEP_TOL * max(1.0, float(np.linalg.norm(theta / scale))) and lm.mu <= STEP_TEST_DAMPING
        # like the step, the decrease counts only for a (nearly) undamped step
        flat = drop <= ML_COST_RTOL * max(state.cost, 1e-300) and lm.mu <= STEP_TEST_DAMPING
        return small or flat or _resolved(state)

    end = damped_gauss_newton(
        lambda trial: problem.evaluate(trial, reject_failure=True),
        theta,
        state,
        lm,
        max_iter=max_iter,
        step_taken=step_taken,
    )
    if stuck:
        end = replace(end, converged=False, stalled=True)
        return end, history, theta.copy()
    # A stall at an exact fit, or right after a step that lowered the objective by a negligible fraction
    # (round-off left to reduce), has met the stopping rule.
    exact = end.state.cost <= ML_EXACT_COST * max(end.state.residual.size, 1)
    settled = len(costs) > 1 and costs[-2] - costs[-1] <= ML_STALL_RTOL * costs[-1]
    if end.stalled and (exact or settled):
        end = replace(end, converged=True, stalled=False)
    return end, history, theta.copy()
