"""The one bounded, damped Gauss-Newton loop and its two dampings."""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from cvxupdate._defaults import BVLS_MAX_PARAMETERS
from cvxupdate._linalg._gauss_newton import (
    Backtracking,
    LevenbergMarquardt,
    bounded_gauss_newton_step,
    damped_gauss_newton,
    least_squares,
    projected_gradient,
    square_problem,
)
from cvxupdate.result import OPTIMAL
from cvxupdate.updating._dynamic_residual import bounded_descent

# A small nonlinear least-squares problem: e(theta) = (theta_0^2 - 4, theta_0 theta_1 - 6), zero at (2, 3).


def evaluate(theta):
    errors = np.array([theta[0] ** 2 - 4.0, theta[0] * theta[1] - 6.0])
    jacobian = np.array([[2 * theta[0], 0.0], [theta[1], theta[0]]])
    return errors, jacobian


FREE = (np.full(2, -np.inf), np.full(2, np.inf))


def newton_step(state, theta):
    return np.linalg.lstsq(state[1], -state[0], rcond=None)[0]


def backtracking(step=newton_step, max_halvings=30, bounds=FREE, **options):
    return Backtracking(
        step=step,
        cost=lambda state: float(state[0] @ state[0]),
        settled=lambda trial, theta: False,
        lower=bounds[0],
        upper=bounds[1],
        max_halvings=max_halvings,
        **options,
    )


def record(steps):
    def step_taken(iteration, previous, theta, state):
        steps.append((iteration, theta.copy()))
        return np.linalg.norm(theta - previous) <= 1e-12 * np.linalg.norm(theta)

    return step_taken


def test_backtracking_reaches_the_zero_of_the_residual():
    steps = []
    damping = backtracking()
    theta = np.array([1.0, 1.0])
    end = damped_gauss_newton(evaluate, theta, evaluate(theta), damping, max_iter=50, step_taken=record(steps))
    assert end.converged and not end.stalled and end.steps == len(steps)
    np.testing.assert_allclose(end.theta, [2.0, 3.0], rtol=1e-12)


def test_backtracking_stalls_when_no_halving_lowers_the_cost():
    calls = []

    def uphill(theta):
        calls.append(theta)
        return evaluate(theta)

    damping = backtracking(step=lambda state, theta: np.array([10.0, 10.0]), max_halvings=5)  # always uphill
    theta = np.array([2.0, 3.0])
    end = damped_gauss_newton(uphill, theta, evaluate(theta), damping, max_iter=10, step_taken=record([]))
    assert end.stalled and not end.converged and end.steps == 0 and len(calls) == 5
    np.testing.assert_array_equal(end.theta, theta)


def test_an_undefined_trial_point_is_stepped_back_from():
    def undefined_far_out(theta):
        return None if np.abs(theta).max() > 5 else evaluate(theta)

    damping = backtracking(step=lambda state, theta: 8 * newton_step(state, theta))
    theta = np.array([1.5, 2.5])
    end = damped_gauss_newton(undefined_far_out, theta, evaluate(theta), damping, max_iter=3, step_taken=record([]))
    assert end.steps >= 1 and np.abs(end.theta).max() <= 5


def levenberg_marquardt(lower, upper, damping):
    return LevenbergMarquardt(
        lambda state: state[1],
        lambda state: -state[0],
        lambda state: float(np.linalg.norm(state[0])),
        lower,
        upper,
        np.ones(2),
        damping=damping,
        schedule=(3.0, 4.0, 1e-8, 1e12),
    )


def test_levenberg_marquardt_stays_within_the_bounds_and_converges():
    steps = []
    # the zero (2, 3) is outside the box: the fit ends on the bound theta_1 = 2.5
    lm = levenberg_marquardt(np.array([0.0, 0.0]), np.array([10.0, 2.5]), damping=1e-3)
    theta = np.array([1.0, 1.0])
    end = damped_gauss_newton(evaluate, theta, evaluate(theta), lm, max_iter=200, step_taken=record(steps))
    assert end.theta[1] <= 2.5 and end.theta[0] >= 0 and end.steps == len(steps)
    assert np.isclose(end.theta[1], 2.5)


def test_levenberg_marquardt_with_a_damping_above_its_maximum_stalls():
    # 0.1's loop: a step accepted while mu stays above the maximum ends the run as stalled, untaken.
    lm = levenberg_marquardt(*FREE, damping=1e13)
    theta = np.array([1.0, 1.0])
    end = damped_gauss_newton(evaluate, theta, evaluate(theta), lm, max_iter=5, step_taken=record([]))
    assert end.stalled and end.steps == 0
    np.testing.assert_array_equal(end.theta, theta)


# The bounded step: the free step when it is feasible, else the bounded least-squares minimizer.


def _bounded_reference(jacobian, errors, theta, lower, upper):
    """The bounded step from BVLS on the uncompressed, unscaled problem."""
    return scipy.optimize.lsq_linear(jacobian, -errors, bounds=(lower - theta, upper - theta), method="bvls").x


def test_bounded_step_is_the_free_step_when_it_is_feasible():
    rng = np.random.default_rng(3)
    jacobian, errors, theta = rng.standard_normal((40, 5)), rng.standard_normal(40), np.ones(5)
    free = np.linalg.lstsq(jacobian, -errors, rcond=None)[0]
    step = bounded_gauss_newton_step(jacobian, errors, theta, theta - 10 * np.abs(free), theta + 10 * np.abs(free))
    np.testing.assert_allclose(step, free, rtol=1e-10, atol=1e-12)


def test_bounded_step_holds_active_bounds_on_a_tall_jacobian():
    rng = np.random.default_rng(4)
    jacobian = rng.standard_normal((60, 6)) * np.logspace(0, 4, 6)  # badly scaled columns
    errors, theta = rng.standard_normal(60), np.zeros(6)
    free = np.linalg.lstsq(jacobian, -errors, rcond=None)[0]
    lower, upper = -0.5 * np.abs(free), 0.5 * np.abs(free)  # every free step component is cut
    step = bounded_gauss_newton_step(jacobian, errors, theta, lower, upper)
    assert np.all(step >= lower - 1e-15) and np.all(step <= upper + 1e-15)
    np.testing.assert_allclose(step, _bounded_reference(jacobian, errors, theta, lower, upper), rtol=1e-8, atol=1e-12)


def test_bounded_step_with_many_parameters_uses_a_method_that_scales():
    rng = np.random.default_rng(5)
    p = BVLS_MAX_PARAMETERS + 20
    jacobian, errors, theta = rng.standard_normal((3 * p, p)), rng.standard_normal(3 * p), np.zeros(p)
    free = np.linalg.lstsq(jacobian, -errors, rcond=None)[0]
    lower, upper = np.full(p, -np.inf), np.where(np.arange(p) % 2 == 0, 0.5 * np.abs(free), np.inf)
    step = bounded_gauss_newton_step(jacobian, errors, theta, lower, upper)
    assert np.all(step <= upper + 1e-12)
    reference = _bounded_reference(jacobian, errors, theta, lower, upper)
    cost = lambda s: float(np.sum((jacobian @ s + errors) ** 2))  # noqa: E731
    assert cost(step) <= cost(reference) * (1 + 1e-8)


# A large-residual problem near its minimum, with the cost's round-off made visible: the cost is reported with
# a rise of `noise` on every trial point (what a cancelling residual does in double precision), the gradient
# exactly. e(theta) = (theta - 1, theta + 1, 3): minimum at theta = 0, cost 11.
def flat(theta, noise=0.0):
    errors = np.array([theta[0] - 1.0, theta[0] + 1.0, 3.0])
    return errors, np.array([[1.0], [1.0], [0.0]]), noise


def judged_by_the_gradient(roundoff=None):
    """Backtracking on ``flat``, judged by the gradient within ``roundoff`` (by the cost alone without one)."""
    judge = (
        {}
        if roundoff is None
        else {"gradient": lambda state: state[1].T @ state[0], "roundoff": lambda state: roundoff}
    )
    return Backtracking(
        step=newton_step,
        cost=lambda state: float(state[0] @ state[0]) + state[2],
        settled=lambda trial, theta: False,
        lower=np.full(1, -np.inf),
        upper=np.full(1, np.inf),
        max_halvings=3,
        **judge,
    )


def test_a_step_the_cost_cannot_resolve_is_taken_where_the_gradient_falls():
    theta = np.array([1e-7])
    damping = judged_by_the_gradient(roundoff=1e-12)
    damping.begin(flat(theta), theta)
    trial = damping.propose(flat(theta), theta)
    assert abs(trial[0]) < 1e-15
    # The cost rose by its round-off (5e-13 over the 1e-14 the step lowers it by), the gradient fell to zero.
    assert damping.acceptable(flat(trial, noise=5e-13), flat(theta))


def test_a_rise_above_the_round_off_is_refused_whatever_the_gradient():
    theta = np.array([1e-7])
    damping = judged_by_the_gradient(roundoff=1e-13)
    damping.begin(flat(theta), theta)
    trial = damping.propose(flat(theta), theta)
    assert not damping.acceptable(flat(trial, noise=5e-13), flat(theta))


def test_a_rise_within_the_round_off_is_refused_where_the_gradient_does_not_fall():
    theta = np.array([1e-7])
    damping = judged_by_the_gradient(roundoff=1e-12)
    damping.begin(flat(theta), theta)
    damping.propose(flat(theta), theta)
    # A trial state farther out (theta = 2e-7, as a wrong step would give): its gradient is the larger.
    assert not damping.acceptable(flat(np.array([2e-7]), noise=5e-13), flat(theta))


def test_without_a_gradient_only_the_cost_decides():
    theta = np.array([1e-7])
    damping = judged_by_the_gradient()
    damping.begin(flat(theta), theta)
    trial = damping.propose(flat(theta), theta)
    assert not damping.acceptable(flat(trial, noise=5e-13), flat(theta))


def test_the_gradient_judge_needs_both_callbacks():
    with pytest.raises(ValueError, match="both gradient and roundoff"):
        Backtracking(
            step=newton_step,
            cost=lambda state: 0.0,
            settled=lambda trial, theta: False,
            lower=FREE[0],
            upper=FREE[1],
            max_halvings=3,
            gradient=lambda state: state[1].T @ state[0],
        )


def test_the_projected_gradient_drops_the_components_that_push_out_of_the_bounds():
    lower, upper = np.array([0.0, 0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0, 1.0])
    theta = np.array([0.0, 0.0, 1.0, 0.5])
    gradient = np.array([2.0, -2.0, -3.0, 4.0])  # descent -g: out at the lower bound, in, out at the upper, free
    np.testing.assert_array_equal(projected_gradient(gradient, theta, lower, upper), [0.0, -2.0, 0.0, 4.0])


# At round-off: e(theta) = A theta - b plus a jitter of at most 1e-10 a component that changes with theta (the
# evaluation's round-off, as in the exact path's residual), and a part along A's left null vector that no step
# removes; zero at theta = (1, 2) but for those.
JITTER = 1e-10
A_ROUNDOFF = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
B_ROUNDOFF = A_ROUNDOFF @ np.array([1.0, 2.0])
UNREACHABLE = np.array([1.0, 1.0, -1.0]) / np.sqrt(3.0)  # A^T UNREACHABLE = 0
FLOOR = 4 * JITTER**2  # above the jitter's largest cost, 3 JITTER^2
SPREAD = 10.0


def jittered(counter, offset=0.0):
    """The residual at round-off with ``offset`` times UNREACHABLE added, counting its evaluations in
    ``counter``."""

    def evaluate(theta):
        counter.append(theta.copy())
        seed = int.from_bytes(np.asarray(theta, dtype=float).tobytes()[:8], "little") % 2**32
        jitter = JITTER * np.random.default_rng(seed).uniform(-1.0, 1.0, 3)
        return A_ROUNDOFF @ theta - B_ROUNDOFF + jitter + offset * UNREACHABLE, A_ROUNDOFF

    return evaluate


def linear_model(state, step):
    return float(np.sum((state[0] + state[1] @ step) ** 2))


def at_round_off(floor=0.0, predicted=True, step=newton_step, bounds=FREE):
    return backtracking(step, bounds=bounds, predicted=linear_model if predicted else None, floor=floor, spread=SPREAD)


NEAR = np.array([1.0, 2.0]) * (1 + 1e-13)  # a real error of 1e-13, far below the jitter
OFF = np.array([1.0, 2.0]) + 1.633e-10  # a real error whose residual, 4e-10, is above the jitter's


def test_a_step_whose_predicted_gain_is_round_off_is_not_tried():
    """The cost is above its floor (by the part no step removes, 5 floors) but the step's gain is round-off:
    with the floor the loop ends converged without evaluating a trial point; without it the trials are
    evaluated (each as costly as a factorization per mode on the exact path)."""
    offset = np.sqrt(5 * FLOOR)
    plain: list = []
    evaluate = jittered(plain, offset)
    damped_gauss_newton(evaluate, NEAR, evaluate(NEAR), at_round_off(), max_iter=3, step_taken=record([]))
    assert len(plain) >= 2
    floored: list = []
    evaluate = jittered(floored, offset)
    state = evaluate(NEAR)
    assert FLOOR < float(state[0] @ state[0]) <= SPREAD * FLOOR  # stopping at cost <= floor would not end it
    end = damped_gauss_newton(evaluate, NEAR, state, at_round_off(FLOOR), max_iter=3, step_taken=record([]))
    assert len(floored) == 1 and end.converged and not end.stalled and end.steps == 0
    np.testing.assert_array_equal(end.theta, NEAR)


def test_a_step_with_a_gain_above_round_off_is_tried():
    state = jittered([])(OFF)
    damping = at_round_off(FLOOR)
    damping.begin(state, OFF)
    assert float(state[0] @ state[0]) <= SPREAD * FLOOR  # the cost alone would not tell
    assert not damping.at_floor(state, OFF)


def test_the_floor_is_not_applied_to_a_cost_far_above_it():
    """Noisy data: a residual that no step removes, far above the floor; the steps are left to the cost (and
    the gradient) however small their predicted gain."""
    state = jittered([], offset=1e-6)(NEAR)
    for damping in (at_round_off(FLOOR), at_round_off(FLOOR, predicted=False)):
        damping.begin(state, NEAR)
        assert not damping.at_floor(state, NEAR)


def test_a_halved_step_whose_gain_falls_to_round_off_ends_the_loop():
    state = jittered([])(OFF)
    damping = at_round_off(FLOOR)
    damping.begin(state, OFF)
    halvings = 0
    while not damping.at_floor(state, OFF):
        damping.propose(state, OFF)
        assert damping.rejected()
        halvings += 1
    assert 0 < halvings < 10


def test_levenberg_marquardt_has_no_floor():
    state = jittered([])(NEAR)
    assert not levenberg_marquardt(*FREE, damping=1e-3).at_floor(state, NEAR)


def test_a_step_cut_by_a_bound_is_not_judged_at_the_floor():
    """A trust region's edge (a bound here) cuts the step from OFF to a hundredth: its gain is round-off, but
    the full step's is not, so the floor does not end the loop (a longer step would gain)."""
    state = jittered([])(OFF)
    full = newton_step(state, OFF)
    reach = 0.01 * np.abs(full)
    lower, upper = OFF - reach, OFF + reach

    def cut(state, theta):
        return np.clip(newton_step(state, theta), lower - theta, upper - theta)

    damping = at_round_off(FLOOR, step=cut, bounds=(lower, upper))
    damping.begin(state, OFF)
    assert float(state[0] @ state[0]) - linear_model(state, cut(state, OFF)) <= FLOOR  # the cut step's gain
    assert not damping.at_floor(state, OFF)


def test_the_exact_paths_descent_ends_at_the_floor_without_a_trial_point():
    """``bounded_descent`` (the exact path's loop) with finite bounds that do not cut the step: started at
    round-off, it evaluates nothing more and ends optimal where it started."""
    counter: list = []
    evaluate = jittered(counter, np.sqrt(5 * FLOOR))
    theta, _, status = bounded_descent(
        evaluate, NEAR, evaluate(NEAR), np.zeros(2), np.full(2, 10.0), 1e-14, 5, [], floor=FLOOR
    )
    assert status == OPTIMAL and len(counter) == 1
    np.testing.assert_array_equal(theta, NEAR)
    counter.clear()
    evaluate = jittered(counter, np.sqrt(5 * FLOOR))
    bounded_descent(evaluate, NEAR, evaluate(NEAR), np.zeros(2), np.full(2, 10.0), 1e-14, 5, [], floor=0.0)
    assert len(counter) > 1  # without the floor the trial points are evaluated


def test_least_squares_by_back_substitution_matches_lstsq_on_a_tall_well_conditioned_matrix(monkeypatch):
    rng = np.random.default_rng(3)
    matrix = rng.standard_normal((90, 30)) * np.logspace(0, -5, 30)
    rhs = rng.standard_normal(90)
    substituted = []
    original = scipy.linalg.solve_triangular
    monkeypatch.setattr(scipy.linalg, "solve_triangular", lambda *a, **k: substituted.append(1) or original(*a, **k))
    square, reduced, solution = least_squares(matrix, rhs)
    assert substituted, "the well-conditioned triangle was not solved by back substitution"
    assert square.shape == (30, 30) and reduced.shape == (30,)
    expected = np.linalg.lstsq(matrix, rhs, rcond=None)[0]
    np.testing.assert_allclose(solution, expected, rtol=1e-9)


def test_least_squares_of_a_rank_deficient_matrix_is_the_minimum_norm_one():
    rng = np.random.default_rng(4)
    matrix = rng.standard_normal((90, 30))
    matrix[:, 7] = matrix[:, 3]  # two equal columns: the triangle is singular
    rhs = rng.standard_normal(90)
    solution = least_squares(matrix, rhs)[2]
    expected = np.linalg.lstsq(matrix, rhs, rcond=None)[0]
    np.testing.assert_allclose(solution, expected, rtol=1e-8, atol=1e-10)
    assert solution[3] == pytest.approx(solution[7], rel=1e-8)


def test_a_square_problem_keeps_the_singular_values_and_the_residual_of_the_tall_one():
    rng = np.random.default_rng(5)
    matrix, rhs = rng.standard_normal((70, 20)), rng.standard_normal(70)
    square, reduced = square_problem(matrix, rhs)
    np.testing.assert_allclose(np.linalg.svd(square, compute_uv=False), np.linalg.svd(matrix, compute_uv=False))
    x = rng.standard_normal(20)
    # ||A x - b||^2 = ||R x - Q^T b||^2 + const: differences between two x agree.
    y = rng.standard_normal(20)
    tall = np.sum((matrix @ x - rhs) ** 2) - np.sum((matrix @ y - rhs) ** 2)
    reduced_difference = np.sum((square @ x - reduced) ** 2) - np.sum((square @ y - reduced) ** 2)
    assert reduced_difference == pytest.approx(tall, rel=1e-10)
    wide = rng.standard_normal((20, 30))
    assert square_problem(wide, rhs[:20])[0] is wide


def test_an_ill_conditioned_triangle_is_left_to_lstsq(monkeypatch):
    """Below the threshold (here a condition number of about 1e14) the triangle goes to lstsq; given the whole
    matrix's cutoff (``rcond``, as the prior's release test passes it) the fit is lstsq's on the whole matrix."""
    rng = np.random.default_rng(6)
    q, _ = np.linalg.qr(rng.standard_normal((90, 30)))
    matrix = q * np.logspace(0, -14, 30)
    rhs = rng.standard_normal(90)
    calls = []
    original = np.linalg.lstsq
    monkeypatch.setattr(np.linalg, "lstsq", lambda *a, **k: calls.append(1) or original(*a, **k))
    solution = least_squares(matrix, rhs, rcond=np.finfo(float).eps * 90)[2]
    assert calls, "the ill-conditioned triangle was solved by back substitution"
    expected = original(matrix, rhs, rcond=None)[0]
    np.testing.assert_allclose(matrix @ solution, matrix @ expected, rtol=1e-6, atol=1e-8)
