"""The maximum-likelihood refinement: cu.update(..., refine="ml", noise=...) (cvxupdate.updating._ml)."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.updating import _ml
from cvxupdate.updating._ml import refine_ml, with_bound_covariance, with_noise_covariance

NOISE = cu.NoiseModel(frequency=0.005, shapes=0.03)


def noisy(data, rng, level=0.03, frequency=0.005):
    peaks = np.abs(data.shapes).max(axis=0)
    shapes = data.shapes + level * peaks * rng.standard_normal(data.shapes.shape)
    omega = data.omega * (1.0 + frequency * rng.standard_normal(data.n_modes))
    return cu.ModalData.from_omega(shapes, omega, data.dofs)


@pytest.mark.parametrize("m", range(1, 9))
def test_problem_1_exact_data_give_exact_theta(kabe, m):
    data = kabe.exact_modes(m)
    result = cu.update(kabe.model, data, refine="ml", noise=NOISE)
    assert result.method == "ml" and result.converged
    np.testing.assert_allclose(result.theta, kabe.exact_theta, rtol=1e-8)
    # from a poor start (the fit of noisy data) the refinement reaches the exact values too
    start = cu.update(kabe.model, noisy(data, np.random.default_rng(m)), method="cvxpy", bounds=(0, None))
    refined = refine_ml(kabe.model, data, NOISE, start, bounds=(0, None))
    np.testing.assert_allclose(refined.theta, kabe.exact_theta, rtol=1e-6)


@pytest.mark.parametrize("m", [2, 3, 4, 5, 7, 8])
def test_problem_2_exact_data_give_exact_theta_from_the_guyan_start(tam, m):
    """Problem 2 (5 of 8 DOFs): the Guyan fit has a reduction error, the refinement removes it."""
    data = tam.exact_modes(m)
    fast = cu.update(tam.model, data)
    assert np.abs(fast.theta / tam.exact_theta - 1).max() > 1e-3  # the start is not exact
    result = cu.update(tam.model, data, refine="ml", noise=NOISE)
    assert result.converged, result.warnings
    np.testing.assert_allclose(result.theta, tam.exact_theta, rtol=1e-6)


def test_bounds_hold_in_every_step(kabe):
    rng = np.random.default_rng(4)
    lower, upper = 0.9 * kabe.exact_theta, 1.1 * kabe.exact_theta
    for _ in range(5):
        data = noisy(kabe.exact_modes(2), rng, level=0.1)
        result = cu.update(kabe.model, data, refine="ml", noise=NOISE, bounds=(lower, upper))
        steps = np.array([record.theta for record in result.history])
        assert np.all(result.theta >= lower) and np.all(result.theta <= upper)
        assert steps.size == 0 or (np.all(steps >= lower) and np.all(steps <= upper))


def test_reported_covariance_is_the_bound_at_the_solution(kabe):
    data = noisy(kabe.exact_modes(3), np.random.default_rng(0))
    result = cu.update(kabe.model, data, refine="ml", noise=NOISE, bounds=(0, None))
    bound = cu.crlb(kabe.model, data, NOISE, theta=result.theta)
    np.testing.assert_allclose(result.covariance, bound.covariance, rtol=1e-6)
    np.testing.assert_allclose(result.standard_errors, bound.bound, rtol=1e-6)
    assert result.details["start"].method == "normal"
    assert result.details["cost"] == pytest.approx(result.residual_norm**2)


def test_no_descent_returns_the_start_with_a_warning(kabe):
    data = noisy(kabe.exact_modes(3), np.random.default_rng(1))
    start = cu.update(kabe.model, data)
    # bounds that admit only the nominal values leave no step that lowers the objective
    nominal = np.array(kabe.model.nominal)
    result = refine_ml(kabe.model, data, NOISE, start, bounds=(nominal, nominal))
    assert result.details["fallback"] and result.converged
    np.testing.assert_array_equal(result.theta, nominal)
    assert any("no step that lowers" in warning for warning in result.warnings)


def test_the_fast_path_with_a_noise_model_reports_the_sandwich_covariance(kabe):
    data = kabe.exact_modes(3)
    plain = cu.update(kabe.model, data)
    with_noise = cu.update(kabe.model, data, noise=NOISE)
    np.testing.assert_array_equal(plain.theta, with_noise.theta)
    assert with_noise.method == "normal" and with_noise.standard_errors.shape == (6,)
    assert not np.allclose(plain.covariance, with_noise.covariance)
    regularized = cu.update(kabe.model, data, noise=NOISE, regularization="tikhonov", lam=1e-3)
    assert any("sandwich" in warning for warning in regularized.warnings)


def test_refine_options_are_checked(kabe):
    data = kabe.exact_modes(2)
    with pytest.raises(cu.OptionError, match="noise="):
        cu.update(kabe.model, data, refine="ml")
    with pytest.raises(cu.OptionError, match="unknown refine"):
        cu.update(kabe.model, data, refine="mle", noise=NOISE)
    with pytest.raises(cu.DataError, match="noise"):
        cu.update(kabe.model, data, refine="ml", noise="3 %")
    with pytest.raises(cu.BoundsError):
        cu.update(kabe.model, data, refine="ml", noise=NOISE, bounds=(0, [1, 2]))


@pytest.fixture(scope="module")
def incomplete_truss():
    """A 270-DOF truss measured at 20 DOFs (6 modes): 1 % noise on the shapes biases the equation-error fits."""
    model = cu.problems.space_truss(10, 2, 6)
    exact = model.nominal * (1.0 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=6)
    moving = np.flatnonzero(np.sum(modes.shapes**2, axis=1) > 1e-3 * np.sum(modes.shapes**2, axis=1).max())
    dofs = np.sort(np.random.default_rng(0).choice(moving, size=20, replace=False))
    data = modes.at_dofs(dofs)
    return model, exact, data, noisy(data, np.random.default_rng(2), level=0.01, frequency=0.0005)


def test_a_fast_fit_that_the_noise_model_refutes_says_so_and_the_refinement_does_not(incomplete_truss):
    model, exact, data, measured = incomplete_truss
    noise = cu.NoiseModel(frequency=0.0005, shapes=0.01)
    bound = cu.crlb(model, data, noise, theta=exact)
    fast = cu.update(model, measured, noise=noise)
    # The Guyan fit of the noisy shapes lies dozens of bounds off, and its chi-square says so.
    assert np.abs((fast.theta - exact) / bound.bound).max() > 20
    dof = fast.details["chi2_dof"]
    assert fast.details["chi2"] > dof + 5 * np.sqrt(2 * dof)
    assert any("not consistent with the noise model" in w and "refine='ml'" in w for w in fast.warnings)
    refined = cu.update(model, measured, noise=noise, refine="ml")
    assert np.abs((refined.theta - exact) / bound.bound).max() < 5
    assert refined.details["chi2"] <= dof + 5 * np.sqrt(2 * dof)
    assert not any("not consistent" in w or "chi-square" in w or "only weakly" in w for w in refined.warnings)
    # The start's warnings are kept, marked as the start's.
    assert fast.warnings and all(w.startswith("the 'normal' start: ") for w in refined.warnings)


def test_an_exact_fit_is_consistent_with_any_noise_model(incomplete_truss):
    model, exact, data, _ = incomplete_truss
    result = cu.update(model, data, noise=cu.NoiseModel(frequency=0.0005, shapes=0.01), reduction="dynamic")
    np.testing.assert_allclose(result.theta, exact, rtol=1e-8)
    assert result.details["chi2"] < 1e-6 and not result.warnings


def test_an_estimate_where_k_is_not_definite_is_warned_not_refused(kabe):
    result = cu.update(kabe.model, kabe.exact_modes(3))
    indefinite = replace(result, theta=-np.asarray(result.theta))
    for checked in (
        with_noise_covariance(indefinite, kabe.exact_modes(3), NOISE, True),
        with_bound_covariance(indefinite, kabe.exact_modes(3), NOISE),
    ):
        assert any("no modes to compare with the data" in w for w in checked.warnings)
        assert "chi2" not in checked.details


def test_weighted_and_dynamic_residual_fits_are_tested_and_no_dof_means_no_verdict(incomplete_truss, kabe):
    model, _, _, measured = incomplete_truss
    noise = cu.NoiseModel(frequency=0.0005, shapes=0.01)
    weighted = cu.update(model, measured, noise=noise, weights=np.full(measured.n_rows * measured.n_modes, 2.0))
    assert weighted.details["chi2"] > 0 and any("not consistent with the noise model" in w for w in weighted.warnings)
    residual = cu.update(kabe.model, kabe.exact_modes(3), method="dynamic-residual", noise=NOISE)
    assert residual.details["chi2"] < 1e-6 and residual.details["chi2_dof"] > 0
    # Eigenvalues alone, 3 of them, for 6 groups: no residual is left over the fit, so no test and no warning.
    frequencies = cu.update(kabe.model, kabe.exact_modes(3), noise=cu.NoiseModel(frequency=0.005))
    assert frequencies.details["chi2_dof"] == 0
    assert not any("not consistent" in w for w in frequencies.warnings)


def test_the_predicted_decrease_is_that_of_the_gauss_newton_step():
    rng = np.random.default_rng(4)
    jacobian, residual = rng.standard_normal((30, 4)), rng.standard_normal(30)
    step = np.linalg.lstsq(jacobian, residual, rcond=None)[0]
    expected = residual @ residual - np.sum((residual - jacobian @ step) ** 2)

    state = SimpleNamespace(jacobian=jacobian, residual=residual)  # the two fields it reads
    assert np.isclose(_ml._predicted_decrease(state), expected, rtol=1e-12)


def test_the_refinement_stops_once_no_step_can_matter(incomplete_truss, monkeypatch):
    """Stopped by the predicted decrease (1e-6 of a chi-square: at most 1e-3 standard deviations), it ends
    where the one without that rule ends, to a small fraction of the bound, in fewer eigensolutions."""
    model, exact, data, measured = incomplete_truss
    noise = cu.NoiseModel(frequency=0.0005, shapes=0.01)
    bound = cu.crlb(model, data, noise, theta=exact).bound
    refined = cu.update(model, measured, noise=noise, refine="ml")
    monkeypatch.setattr(_ml, "ML_DECREASE_ATOL", 0.0)
    without = cu.update(model, measured, noise=noise, refine="ml")
    assert refined.converged and without.converged
    assert np.abs((refined.theta - without.theta) / bound).max() < 1e-2
    assert refined.details["n_eigensolutions"] < without.details["n_eigensolutions"]


def test_a_covariance_far_wider_than_the_values_is_warned(incomplete_truss):
    """At 10 % shape noise the bound of some springs exceeds their values: the refinement names exactly the
    groups whose reported standard deviation is above 30 % of max(|theta|, |theta0|) (at 1 % noise none is
    named: the test above); the exact path held in bounds names none of the groups on them."""
    model, exact, data, _ = incomplete_truss
    noise = cu.NoiseModel(frequency=0.005, shapes=0.1)
    assert cu.crlb(model, data, noise, theta=exact).relative.max() > 1.0
    loud = noisy(data, np.random.default_rng(5), level=0.1, frequency=0.005)
    refined = cu.update(model, loud, noise=noise, refine="ml")
    scale = np.maximum(np.abs(refined.theta), np.abs(model.nominal))
    weak = np.sqrt(np.diag(refined.covariance)) / scale > 0.3
    assert weak.any()
    (warning,) = [w for w in refined.warnings if "only weakly" in w]
    np.testing.assert_array_equal([f"{name} (" in warning for name in model.names], weak)
    held = cu.update(model, loud, noise=noise, reduction="dynamic", bounds=(0.8 * model.nominal, 1.2 * model.nominal))
    on_bound = np.asarray(held.active_bounds) != 0
    assert on_bound.any() and np.all(np.diag(held.covariance)[on_bound] == 0)
    named = [any(f"{name} (" in w for w in held.warnings) for name in model.names]
    assert not np.any(np.asarray(named)[on_bound])


def test_the_weak_group_warning_judges_every_kind_of_variance():
    names = ("fine", "weak", "inf", "nan", "held", "zero")
    theta = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    nominal = np.array([1.0, 2.0, 1.0, 1.0, 1.0, 0.0])
    # sd 0.1 of 1; 0.8 of max(1, 2) = 40 %; infinite; NaN; zero (on a bound); scale zero (not judged)
    covariance = np.diag([0.01, 0.64, np.inf, np.nan, 0.0, 4.0])
    (warning,) = _ml._weakly_determined(covariance, theta, nominal, names, "bound")
    assert "weak (40%)" in warning and "nan (nan%)" in warning and "do not determine inf (" in warning
    assert not any(f"{name} (" in warning for name in ("fine", "held", "zero"))
    assert _ml._weakly_determined(np.diag([0.01, 0.0]), np.ones(2), np.ones(2), names[:2], "bound") == ()
