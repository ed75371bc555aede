"""Weights of the equations and the first-order covariance of theta."""

import dataclasses

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.solvers import solve_parameters


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
def test_uniform_weights_change_nothing(kabe, method):
    data = kabe.simulated
    plain = cu.update(kabe.model, data, method=method)
    for weights in (np.full(16, 3.0), cu.weights.per_mode([2.0, 2.0]), cu.weights.per_dof(np.ones(8))):
        res = cu.update(kabe.model, data, method=method, weights=weights)
        np.testing.assert_allclose(res.theta, plain.theta, rtol=1e-6)


def test_a_confident_mode_counts_more(kabe):
    data = kabe.simulated
    first_only = cu.update(kabe.model, data.select([0]), method="lstsq")
    both = cu.update(kabe.model, data, method="lstsq")
    heavy = cu.update(kabe.model, data, method="lstsq", weights=cu.weights.per_mode([1e6, 1.0]))
    assert np.linalg.norm(heavy.theta - first_only.theta) < np.linalg.norm(both.theta - first_only.theta)
    assert heavy.details["weights"] == "per mode"


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
def test_diagonal_covariance_equals_inverse_variance_weights(kabe, method):
    rng = np.random.default_rng(1)
    variance = rng.uniform(0.5, 2.0, 16)
    by_weights = cu.update(kabe.model, kabe.simulated, method=method, weights=1.0 / variance)
    by_covariance = cu.update(
        kabe.model, kabe.simulated, method=method, weights=cu.weights.covariance(np.diag(variance))
    )
    np.testing.assert_allclose(by_covariance.theta, by_weights.theta, rtol=1e-6)


def test_per_dof_weights_follow_the_rows(tam):
    data = tam.exact_modes(3)
    weights = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    by_dof = cu.update(tam.model, data, weights=cu.weights.per_dof(weights))
    by_row = cu.update(tam.model, data, weights=np.tile(weights, 3))
    np.testing.assert_allclose(by_dof.theta, by_row.theta, rtol=1e-12)


@pytest.mark.parametrize(
    ("weights", "match"),
    [
        (np.ones(5), "needs 16"),
        (cu.weights.per_mode([1.0, 1.0, 1.0]), "needs 2"),
        (np.ones((16, 16)), "per_mode"),
        (cu.weights.covariance(-np.eye(16)), "not positive definite"),
        (cu.weights.covariance(np.eye(3)), "q = 16"),
    ],
)
def test_weights_that_do_not_fit(kabe, weights, match):
    with pytest.raises(cu.DataError, match=match):
        cu.update(kabe.model, kabe.simulated, weights=weights)


@pytest.mark.parametrize(
    ("make", "value"),
    [
        (cu.weights.per_mode, [1.0, -1.0]),
        (cu.weights.per_mode, [0.0, 0.0]),
        (cu.weights.per_equation, [1.0, np.nan]),
        (cu.weights.covariance, [[1.0, 2.0], [0.0, 1.0]]),
    ],
)
def test_bad_weights(make, value):
    with pytest.raises(cu.DataError):
        make(value)


def test_first_order_covariance_is_the_weighted_least_squares_one(kabe):
    """sigma^2 (L^T W L)^{-1}, with sigma^2 estimated from the residual."""
    res = cu.update(kabe.model, kabe.simulated, method="lstsq")
    matrix, q, p = res.system.matrix, 16, 6
    sigma2 = res.residual_norm**2 / (q - p)
    np.testing.assert_allclose(res.covariance, sigma2 * np.linalg.inv(matrix.T @ matrix), rtol=1e-8)


def test_covariance_predicts_the_spread_of_noise_in_r(kabe):
    """With errors only in r and their covariance given, the spread of theta matches (400 draws)."""
    base = cu.build_system(kabe.model, kabe.exact_modes(2))
    sigma = 0.05 * np.abs(base.rhs).max()
    weights = cu.weights.covariance(sigma**2 * np.eye(base.n_equations))
    rng = np.random.default_rng(5)
    samples = []
    for _ in range(400):
        system = dataclasses.replace(base, rhs=base.rhs + sigma * rng.standard_normal(base.n_equations))
        samples.append(solve_parameters(system, "normal", weights=weights, covariance=False).theta)
    predicted = cu.solve(base, "normal", weights=weights).covariance
    # the standard deviation of a 400-sample estimate is ~3.5 %: 15 % is four of those
    np.testing.assert_allclose(np.std(samples, axis=0), np.sqrt(np.diag(predicted)), rtol=0.15)


def test_covariance_with_active_bounds_and_tikhonov(kabe):
    data = kabe.simulated.select([0])
    res = cu.update(kabe.model, data, method="cvxpy", bounds=(0, None))
    assert res.active_bounds[5] == -1
    assert np.all(res.covariance[5] == 0) and np.all(np.diag(res.covariance)[:5] > 0)
    known = cu.weights.covariance(np.eye(16))  # the same sigma for both
    tik = cu.update(kabe.model, kabe.simulated, regularization="tikhonov", lam=1.0, weights=known)
    plain = cu.update(kabe.model, kabe.simulated, weights=known)
    assert np.all(np.diag(tik.covariance) < np.diag(plain.covariance))  # regularization lowers the variance


def test_no_covariance_without_spare_equations(tam):
    res = cu.update(tam.model, tam.exact_modes(1), regularization="l1", method="cvxpy", lam=1.0)
    assert res.covariance is None  # not first-order estimable for L1


def test_measurement_noise_weights(kabe, tam):
    data = kabe.exact_modes(2)
    weights = cu.weights.measurement_noise(data, shapes=0.01, frequencies=0.005)
    res = cu.update(kabe.model, data, weights=weights)
    np.testing.assert_allclose(res.theta, kabe.exact_theta, rtol=1e-6)  # exact data: the exact fit
    assert res.details["weights"] == "measurement noise"
    with pytest.raises(cu.DataError, match="other modes"):
        cu.update(kabe.model, kabe.exact_modes(3), weights=weights)
    reduced = tam.exact_modes(3)  # through a Guyan TAM: the covariance is on the test DOFs
    res = cu.update(tam.model, reduced, weights=cu.weights.measurement_noise(reduced, 0.01))
    assert res.covariance is not None and np.all(np.diag(res.covariance) > 0)


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
def test_weights_that_remove_equations_are_judged_on_the_weighted_system(kabe, method):
    """Issue 18, class 9: L has full rank, W^(1/2) L (5 of 8 equations weighted 0) does not; every path refuses."""
    one = kabe.simulated.select([0])
    weights = np.zeros(8)
    weights[:3] = 1.0
    with pytest.raises(cu.IdentifiabilityError, match=r"5 of the 8 equations have weight 0") as caught:
        cu.update(kabe.model, one, method=method, weights=weights)
    assert "W^(1/2) L" in str(caught.value)
    cu.update(kabe.model, one, method=method, weights=np.ones(8))  # the same data unweighted are identifiable


def test_zero_weights_with_regularization_are_noted(kabe):
    weights = np.zeros(8)
    weights[:3] = 1.0
    res = cu.update(kabe.model, kabe.simulated.select([0]), method="cvxpy", weights=weights, regularization="l1")
    assert len(res.warnings) == 1 and "of rank" in res.warnings[0]
    assert res.details["identifiability"].rank < 6
