"""One bounded, damped Gauss-Newton loop for the iterative methods.

The loop is the same wherever a nonlinear least-squares residual ``e(theta)``
is minimized within bounds ``lower <= theta <= upper``: propose a step from
the current Jacobian, shorten or damp it until the trial point is acceptable,
take it, and stop when the caller's stopping rule is met, when ``max_iter``
steps are taken, or when no acceptable step is left (stalled). What differs
between methods is how a step is damped, so that is a :class:`Damping`:

- :class:`Backtracking`: the bounded Gauss-Newton step, halved until the cost
  does not rise (the modal dynamic residual and the exact path), and, given
  the cost's round-off, no step at all where the step's own linear model
  predicts less gain than that (converged at round-off);
- :class:`LevenbergMarquardt`: the Levenberg-Marquardt step
  ``min ||J d - e||^2 + mu ||diag(J^T J)^(1/2) d||^2`` with ``mu`` raised until
  the cost falls and lowered after each success (sensitivity updating).

The states a method evaluates are opaque here: the loop only passes them back
to the method's own callbacks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, Protocol, TypeVar

import numpy as np
import scipy.linalg
import scipy.optimize

from .._defaults import BVLS_MAX_PARAMETERS, LSTSQ_TRIANGLE_MARGIN
from ._scaling import safe_column_norms

__all__ = [
    "Backtracking",
    "Damping",
    "GaussNewtonEnd",
    "LevenbergMarquardt",
    "bounded_gauss_newton_step",
    "damped_gauss_newton",
    "least_squares",
    "levenberg_marquardt_step",
    "projected_gradient",
    "square_problem",
]

State = TypeVar("State")
State_contra = TypeVar("State_contra", contravariant=True)


class Damping(Protocol[State_contra]):
    """How a step is proposed, judged, and shortened or damped when it is not acceptable."""

    def begin(self, state: State_contra, theta: np.ndarray) -> None:
        """Prepare the proposals of one iteration from the current point."""

    def at_floor(self, state: State_contra, theta: np.ndarray) -> bool:
        """Whether the step as now damped can lower the cost by no more than the cost's round-off: the loop
        then ends there, converged, without evaluating it."""

    def propose(self, state: State_contra, theta: np.ndarray) -> np.ndarray:
        """The trial point (within the bounds) at the current damping."""

    def acceptable(self, trial: State_contra, state: State_contra) -> bool:
        """Whether the evaluated trial point may replace the current one."""

    def accepted(self) -> bool:
        """A trial point is acceptable: update the damping; False when the loop must stop (stalled) all the same."""

    def rejected(self) -> bool:
        """A trial point was refused or undefined: damp further; False when no step is left."""


@dataclass(frozen=True)
class GaussNewtonEnd(Generic[State]):
    """Where :func:`damped_gauss_newton` stopped.

    Attributes
    ----------
    theta : (p,) numpy.ndarray
        The last accepted point.
    state : object
        The method's evaluation at ``theta``.
    steps : int
        Accepted steps.
    converged : bool
        The stopping rule was met.
    stalled : bool
        No acceptable step was left (``converged`` is False then).
    """

    theta: np.ndarray
    state: State
    steps: int
    converged: bool
    stalled: bool


def damped_gauss_newton(
    evaluate: Callable[[np.ndarray], State | None],
    theta: np.ndarray,
    state: State,
    damping: Damping[State],
    *,
    max_iter: int,
    step_taken: Callable[[int, np.ndarray, np.ndarray, State], bool],
) -> GaussNewtonEnd[State]:
    """Run the bounded, damped Gauss-Newton loop from ``theta`` (evaluated as ``state``).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(theta)`` returns the method's state at a trial point, or
        None where the residual is undefined (the step is then damped).
    theta : (p,) numpy.ndarray
        The start, within the bounds.
    state : object
        ``evaluate(theta)`` at the start.
    damping : Damping
        :class:`Backtracking` or :class:`LevenbergMarquardt`.
    max_iter : int
        At most this many accepted steps.
    step_taken : callable
        ``step_taken(iteration, previous_theta, theta, state)`` after every
        accepted step (1-based ``iteration``): records it and returns whether
        the stopping rule is met.

    Returns
    -------
    GaussNewtonEnd
    """
    for iteration in range(1, max_iter + 1):
        damping.begin(state, theta)
        while True:
            if damping.at_floor(state, theta):
                return GaussNewtonEnd(theta, state, iteration - 1, converged=True, stalled=False)
            trial_theta = damping.propose(state, theta)
            trial = evaluate(trial_theta)
            if trial is not None and damping.acceptable(trial, state):
                if not damping.accepted():
                    return GaussNewtonEnd(theta, state, iteration - 1, converged=False, stalled=True)
                break
            if not damping.rejected():
                return GaussNewtonEnd(theta, state, iteration - 1, converged=False, stalled=True)
        previous, theta, state = theta, trial_theta, trial
        if step_taken(iteration, previous, theta, state):
            return GaussNewtonEnd(theta, state, iteration, converged=True, stalled=False)
    return GaussNewtonEnd(theta, state, max_iter, converged=False, stalled=False)


class Backtracking:
    """The bounded Gauss-Newton step, halved until the cost does not rise.

    Near a minimum with a residual that is not zero (noisy data), the cost
    stops resolving the steps long before the gradient does: its change is
    ``2 e^T J d``-small against its own round-off, which is ``2 ||e||`` times
    the residual's. With ``gradient`` and ``roundoff`` given, a trial point
    whose cost rose by no more than that round-off is judged by the gradient
    instead: acceptable where its projected gradient is the smaller. Without
    them (or where the Jacobian is not exact, so its gradient is not either)
    only the cost decides.

    With ``predicted`` and a ``floor``, where the cost is at most ``spread``
    times ``floor`` (a residual of round-off, whose size the floor estimates
    only to that factor), a step (full or halved) whose linear model lowers
    the cost by at most ``floor`` is not tried: no evaluation can tell its
    gain from the cost's round-off, so the loop ends there, converged
    (:meth:`at_floor`). Not where the cost is larger (noisy data): there the
    gradient still resolves the steps that the cost cannot. Nor where a bound
    cuts the full step (a trust region's edge, say): a longer step might gain
    more. Elsewhere this subsumes stopping at ``cost <= floor`` (the model
    never predicts more gain than the whole cost).

    Parameters
    ----------
    step : callable
        ``step(state, theta)``: the full Gauss-Newton step from ``theta``.
    cost : callable
        ``cost(state)``: the squared residual norm.
    settled : callable
        ``settled(trial_theta, theta)``: whether the full step is below the
        stopping tolerance; such a step is taken as it is (its change of the
        cost is round-off).
    lower, upper : (p,) numpy.ndarray
        The bounds (trial points are clipped to them).
    max_halvings : int
        How many trial points one iteration may evaluate.
    gradient : callable, optional
        ``gradient(state)``: the cost's exact gradient ``J^T e`` (any positive
        multiple of it) at a state.
    roundoff : callable, optional
        ``roundoff(state)``: the round-off of ``cost(state)``; both this and
        ``gradient`` or neither.
    predicted : callable, optional
        ``predicted(state, step)``: the cost after ``step`` by the linear model
        at ``state`` (``||e + J step||^2``).
    floor : float, default 0
        The cost's round-off below which a predicted gain is not tried (no
        effect unless positive and ``predicted`` is given).
    spread : float, default 1
        The floor applies only where the cost is at most ``spread * floor``
        (the factor to which ``floor`` estimates the cost's round-off).
    """

    def __init__(
        self,
        step: Callable[[Any, np.ndarray], np.ndarray],
        cost: Callable[[Any], float],
        settled: Callable[[np.ndarray, np.ndarray], bool],
        lower: np.ndarray,
        upper: np.ndarray,
        max_halvings: int,
        gradient: Callable[[Any], np.ndarray] | None = None,
        roundoff: Callable[[Any], float] | None = None,
        predicted: Callable[[Any, np.ndarray], float] | None = None,
        floor: float = 0.0,
        spread: float = 1.0,
    ) -> None:
        if (gradient is None) != (roundoff is None):
            raise ValueError("Backtracking takes both gradient and roundoff, or neither")
        self._step_of, self._cost, self._settled = step, cost, settled
        self._predicted, self._floor, self._spread = predicted, floor, spread
        self._lower, self._upper, self._max_halvings = lower, upper, max_halvings
        self._gradient, self._roundoff = gradient, roundoff
        self._step = np.zeros(0)
        self._theta = self._trial = np.zeros(0)
        self._attempts = 0
        self._is_settled = self._interior = False

    def begin(self, state: Any, theta: np.ndarray) -> None:
        self._step = self._step_of(state, theta)
        self._theta = theta
        self._is_settled = self._settled(np.clip(theta + self._step, self._lower, self._upper), theta)
        self._attempts = 0
        # Only a step that no bound cuts is the linear model's whole gain: one cut short by a bound (in the
        # exact path a trust region's edge) says nothing about the gain of a longer one.
        full = theta + self._step
        self._interior = bool(np.all((full > self._lower) & (full < self._upper)))

    def at_floor(self, state: Any, theta: np.ndarray) -> bool:
        if self._predicted is None or self._floor <= 0.0 or not self._interior:
            return False
        cost = self._cost(state)
        if cost > self._spread * self._floor:
            return False
        return cost - self._predicted(state, self._step) <= self._floor

    def propose(self, state: Any, theta: np.ndarray) -> np.ndarray:
        self._attempts += 1
        self._trial = np.clip(theta + self._step, self._lower, self._upper)
        return self._trial

    def acceptable(self, trial: Any, state: Any) -> bool:
        if self._is_settled:
            return True
        rise = self._cost(trial) - self._cost(state)
        if rise <= 0.0:
            return True
        if self._gradient is None or self._roundoff is None or rise > self._roundoff(state):
            return False
        # The cost does not resolve this step; the exact gradient does.
        here = projected_gradient(self._gradient(state), self._theta, self._lower, self._upper)
        there = projected_gradient(self._gradient(trial), self._trial, self._lower, self._upper)
        return bool(np.linalg.norm(there) < np.linalg.norm(here))

    def accepted(self) -> bool:
        return True

    def rejected(self) -> bool:
        self._step = self._step / 2.0
        return self._attempts < self._max_halvings


def projected_gradient(gradient: np.ndarray, theta: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The gradient with the components that push ``theta`` out of its bounds set to zero (zero at a bounded
    minimum: a first-order stationarity measure)."""
    outward = ((theta <= lower) & (gradient > 0)) | ((theta >= upper) & (gradient < 0))
    return np.where(outward, 0.0, gradient)


class LevenbergMarquardt:
    """The Levenberg-Marquardt step within bounds, in scaled units ``theta = theta0 + scale * d``.

    Parameters
    ----------
    jacobian, residual : callable
        ``jacobian(state)`` (with respect to the scaled units) and ``residual(state)``.
    norm : callable
        ``norm(state)``: the residual norm; a trial point must lower it.
    lower, upper : (p,) numpy.ndarray
        The bounds on ``theta``.
    scale : (p,) numpy.ndarray
        The units of the step.
    damping : float
        The starting ``mu``.
    schedule : (decrease, increase, minimum, maximum) of float
        ``mu`` is divided by ``decrease`` after a success, multiplied by
        ``increase`` (and raised to at least ``minimum``) after a failure; past
        ``maximum`` no step is left.
    radius : float, optional
        A trust region: every step is also held to ``|d_j| <= radius`` in the
        scaled units (no limit when None).
    """

    def __init__(
        self,
        jacobian: Callable[[Any], np.ndarray],
        residual: Callable[[Any], np.ndarray],
        norm: Callable[[Any], float],
        lower: np.ndarray,
        upper: np.ndarray,
        scale: np.ndarray,
        *,
        damping: float,
        schedule: tuple[float, float, float, float],
        radius: float | None = None,
    ) -> None:
        self._jacobian, self._residual, self._norm = jacobian, residual, norm
        self._radius = radius
        self._lower, self._upper, self._scale = lower, upper, scale
        self.mu = float(damping)
        self._decrease, self._increase, self._minimum, self._maximum = schedule

    def begin(self, state: Any, theta: np.ndarray) -> None:
        pass

    def at_floor(self, state: Any, theta: np.ndarray) -> bool:
        return False

    def propose(self, state: Any, theta: np.ndarray) -> np.ndarray:
        box = ((self._lower - theta) / self._scale, (self._upper - theta) / self._scale)
        if self._radius is not None:
            box = (np.maximum(box[0], -self._radius), np.minimum(box[1], self._radius))
        step = levenberg_marquardt_step(self._jacobian(state), self._residual(state), self.mu, *box)
        return np.clip(theta + step * self._scale, self._lower, self._upper)

    def acceptable(self, trial: Any, state: Any) -> bool:
        return self._norm(trial) < self._norm(state)

    def accepted(self) -> bool:
        self.mu /= self._decrease
        return self.mu <= self._maximum  # a damping still above the maximum stalls (as a rejected step would)

    def rejected(self) -> bool:
        self.mu = max(self.mu * self._increase, self._minimum)
        return self.mu <= self._maximum


def bounded_gauss_newton_step(
    jacobian: np.ndarray, errors: np.ndarray, theta: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """The Gauss-Newton step ``argmin ||J step + e||`` within the bounds, with J's columns equilibrated.

    The unconstrained step is :func:`least_squares`'s (J's columns equilibrated). It is taken
    when it stays within the bounds (it is then the bounded problem's
    minimizer too); otherwise the bounded problem is solved, by BVLS up to
    ``BVLS_MAX_PARAMETERS`` unknowns and by SciPy's trust-region reflective
    method above that (BVLS's active-set loop grows with their square).
    """
    norms = safe_column_norms(jacobian)
    scaled, rhs, step = least_squares(jacobian / norms, -errors)
    step = step / norms
    if np.all(theta + step >= lower) and np.all(theta + step <= upper):
        return step
    # In units of the residual's size: trust-region reflective's stopping tests are absolute.
    size = float(np.linalg.norm(rhs)) or 1.0
    box = ((lower - theta) * norms / size, (upper - theta) * norms / size)
    method = "bvls" if scaled.shape[1] <= BVLS_MAX_PARAMETERS else "trf"
    return scipy.optimize.lsq_linear(scaled, rhs / size, bounds=box, method=method).x * size / norms


def least_squares(
    matrix: np.ndarray, rhs: np.ndarray, rcond: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``argmin ||matrix x - rhs||`` (the minimum-norm minimizer where ``matrix`` is rank-deficient), with the
    square problem it was solved from.

    A tall ``matrix`` (more than twice as many rows as columns) is first reduced
    to its triangular factor (``matrix = Q R``: the same minimizers, from a square
    problem; ``Q`` is never formed, ``Q^T rhs`` is the last column of the triangular
    factor of ``[matrix, rhs]``). That triangle is solved by back substitution where
    LAPACK's estimate of its reciprocal condition number is above
    ``LSTSQ_TRIANGLE_MARGIN p^2 eps`` (where no singular value is near the
    ``p eps`` below which ``numpy.linalg.lstsq`` on the triangle would drop one,
    so the solution is the same to round-off), else by ``numpy.linalg.lstsq``
    with ``rcond`` (its default where None). On a 3,000 x 1,000 Jacobian the
    back substitution took 1 ms where lstsq on the triangle took 0.12 s, and the QR
    0.13 s where lstsq on the whole matrix took 0.24 s (the exact path's steps with
    many groups; RESULTS.md, "The adjoint's series by the fixed-interface gap").

    Returns
    -------
    matrix, rhs : numpy.ndarray
        The square problem (the triangle and ``Q^T rhs``), or the inputs where ``matrix`` is not tall.
    solution : numpy.ndarray
    """
    square, reduced = square_problem(matrix, rhs)
    p = matrix.shape[1]
    if square is not matrix and p and np.all(np.isfinite(square)) and np.all(np.isfinite(reduced)):
        estimate, info = scipy.linalg.lapack.dtrcon(square, norm="1", uplo="U", diag="N")
        if info == 0 and estimate > LSTSQ_TRIANGLE_MARGIN * p**2 * np.finfo(float).eps:
            return square, reduced, scipy.linalg.solve_triangular(square, reduced, check_finite=False)
    return square, reduced, np.linalg.lstsq(square, reduced, rcond=rcond)[0]


def square_problem(matrix: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The triangle ``R`` and ``Q^T rhs`` of ``matrix = Q R`` where ``matrix`` has more than twice as many rows
    as columns (the same least-squares minimizers, singular values and right singular vectors), else the inputs
    themselves."""
    p = matrix.shape[1]
    if matrix.shape[0] <= 2 * p:
        return matrix, rhs
    triangle = np.asarray(np.linalg.qr(np.column_stack([matrix, rhs]), mode="r"))  # R alone (an array)
    return triangle[:p, :p], triangle[:p, p]


def levenberg_marquardt_step(
    jacobian: np.ndarray, residual: np.ndarray, mu: float, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """The Levenberg-Marquardt step ``min ||J d - r||^2 + mu ||diag(J^T J)^1/2 d||^2``, ``lower <= d <= upper``."""
    p = jacobian.shape[1]
    matrix = np.vstack([jacobian, np.sqrt(mu) * np.diag(np.linalg.norm(jacobian, axis=0))])
    rhs = np.concatenate([residual, np.zeros(p)])
    if np.all(np.isinf(lower)) and np.all(np.isinf(upper)):
        return np.linalg.lstsq(matrix, rhs, rcond=None)[0]
    lower = np.minimum(lower, 0.0)
    upper = np.maximum(upper, 0.0)
    fixed = upper <= lower  # a group held on equal bounds does not move (lsq_linear needs lower < upper)
    if fixed.any():
        step = np.zeros(p)
        if not fixed.all():
            free = ~fixed
            step[free] = levenberg_marquardt_step(jacobian[:, free], residual, mu, lower[free], upper[free])
        return step
    method = "bvls" if p <= BVLS_MAX_PARAMETERS else "trf"
    return scipy.optimize.lsq_linear(matrix, rhs, bounds=(lower, upper), method=method).x
