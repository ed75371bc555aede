"""Tikhonov regularization toward the nominal model, and the rules that choose lam."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.solvers._convex import _least_squares_program, _Shape
from cvxupdate.solvers.regularization import lcurve_corner, tikhonov_curve


def noisy_kabe(kabe, level=0.03, modes=2, seed=3):
    rng = np.random.default_rng(seed)
    data = kabe.exact_modes(modes)
    peaks = np.abs(data.shapes).max(axis=0)
    return cu.ModalData(data.shapes + level * peaks * rng.standard_normal(data.shapes.shape), data.eigenvalues)


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
def test_tikhonov_small_lam_equals_the_unbounded_fit(kabe, method):
    data = kabe.simulated
    plain = cu.update(kabe.model, data, method="lstsq")
    for lam in (0.0, 1e-12):
        res = cu.update(kabe.model, data, method=method, regularization="tikhonov", lam=lam)
        np.testing.assert_allclose(res.theta, plain.theta, rtol=1e-6)
        assert res.lam == lam


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
def test_tikhonov_large_lam_approaches_the_nominal_model(kabe, method):
    data = noisy_kabe(kabe)
    theta0 = kabe.model.nominal
    changes = []
    for lam in (1e2, 1e4, 1e6):
        res = cu.update(kabe.model, data, method=method, regularization="tikhonov", lam=lam)
        changes.append(np.abs(res.theta / theta0 - 1).max())
    assert changes[0] > changes[1] > changes[2]
    assert changes[2] < 1e-4


def test_methods_agree_for_a_fixed_lam(kabe):
    data = noisy_kabe(kabe)
    fits = [cu.update(kabe.model, data, method=m, regularization="tikhonov", lam=0.05) for m in cu.METHODS]
    for fit in fits[1:]:
        np.testing.assert_allclose(fit.theta, fits[0].theta, rtol=1e-6)


def test_gcv_picks_an_intermediate_lam_on_noisy_data(kabe):
    data = noisy_kabe(kabe)
    res = cu.update(kabe.model, data, method="normal", regularization="tikhonov", lam="gcv")
    curve = res.details["lam_curve"]
    assert curve["lam"][0] < res.lam < curve["lam"][-1]
    best = int(np.argmin(curve["gcv"]))
    assert 0 < best < curve["lam"].size - 1  # a proper interior minimum of the GCV function
    # shallow toward lam -> 0 (GCV(0) / GCV(lam) ~ 1.0003 here), steep toward the nominal model
    assert curve["gcv"][0] > curve["gcv"][best] and curve["gcv"][-1] > 100 * curve["gcv"][best]
    assert 1e6 * curve["lam"][0] < res.lam < 1e-3 * curve["lam"][-1]
    plain = cu.update(kabe.model, data, method="lstsq")
    scale = np.linalg.norm(res.system.matrix, axis=0)  # D: the penalty is lam ||D s||^2
    # between the free fit and the nominal model
    assert 0.5 * np.linalg.norm(scale * plain.s) < np.linalg.norm(scale * res.s) < np.linalg.norm(scale * plain.s)
    assert res.details["lam_rule"] == "gcv"


def test_gcv_agrees_between_methods(kabe):
    data = noisy_kabe(kabe)
    fits = [cu.update(kabe.model, data, method=m, regularization="tikhonov", lam="gcv") for m in cu.METHODS]
    assert fits[0].lam == fits[1].lam == fits[2].lam
    np.testing.assert_allclose(fits[2].theta, fits[0].theta, rtol=1e-6)


def test_lcurve_corner_of_a_known_curve():
    t = np.linspace(-3, 3, 61)
    residual, solution = np.exp(np.where(t < 0, 0.05 * t, t)), np.exp(np.where(t < 0, -t, -0.05 * t))
    assert abs(t[lcurve_corner(residual, solution)]) <= 0.2


def test_lcurve_rule(kabe):
    res = cu.update(kabe.model, noisy_kabe(kabe), method="cvxpy", regularization="tikhonov", lam="lcurve")
    curve = res.details["lam_curve"]
    assert curve["lam"][0] < res.lam < curve["lam"][-1]


def test_discrepancy_principle_meets_the_noise_level(kabe):
    data = noisy_kabe(kabe)
    system = cu.build_system(kabe.model, data)
    sigma = 0.5 * np.linalg.norm(
        cu.solve(system, "normal", regularization="tikhonov", lam=1e3).details["weighted_residual_norm"]
    )
    sigma /= np.sqrt(system.n_equations)
    rule = cu.regularization.discrepancy(sigma)
    res = cu.solve(system, "normal", regularization="tikhonov", lam=rule)
    assert res.details["weighted_residual_norm"] == pytest.approx(sigma * np.sqrt(system.n_equations), rel=1e-6)


def test_discrepancy_needs_a_noise_level(kabe):
    with pytest.raises(cu.SolverError, match="noise level"):
        cu.update(kabe.model, kabe.simulated, regularization="tikhonov", lam="discrepancy")


def test_tikhonov_closed_form_matches_a_direct_solve():
    rng = np.random.default_rng(0)
    matrix, rhs = rng.standard_normal((12, 5)), rng.standard_normal(12)
    lam = 0.3
    z = np.linalg.solve(matrix.T @ matrix + lam * np.eye(5), matrix.T @ rhs)
    curve = tikhonov_curve(matrix, rhs, np.array([lam]))
    assert curve["residual_norm"][0] == pytest.approx(np.linalg.norm(matrix @ z - rhs))
    assert curve["solution_norm"][0] == pytest.approx(np.linalg.norm(z))
    influence = matrix @ np.linalg.solve(matrix.T @ matrix + lam * np.eye(5), matrix.T)
    assert curve["df"][0] == pytest.approx(np.trace(influence))


def test_regularized_fit_does_not_need_identifiability(tam):
    data = tam.exact_modes(1)  # q = 5 < p = 6: plain least squares refuses
    with pytest.raises(cu.IdentifiabilityError):
        cu.update(tam.model, data)
    with pytest.raises(cu.SolverError, match="lam='gcv' needs more equations than groups"):
        cu.update(tam.model, data, regularization="tikhonov", lam="gcv")  # GCV is flat without spare equations
    res = cu.update(tam.model, data, regularization="tikhonov", lam="lcurve")
    assert np.all(np.isfinite(res.theta)) and res.lam > 0
    with pytest.raises(cu.IdentifiabilityError):  # lam = 0 is plain least squares again
        cu.update(tam.model, data, regularization="tikhonov", lam=0.0)


@pytest.mark.parametrize(
    ("regularization", "lam", "match"),
    [
        ("ridge", 1.0, "unknown regularization"),
        ("tikhonov", -1.0, ">= 0"),
        ("tikhonov", "aic", "unknown lam rule"),
        (None, 1.0, "needs regularization"),
        ("tikhonov", float("nan"), "finite"),
    ],
)
def test_bad_regularization_options(kabe, regularization, lam, match):
    with pytest.raises(cu.SolverError, match=match):
        cu.update(kabe.model, kabe.simulated, regularization=regularization, lam=lam)


@pytest.mark.parametrize("penalty", [None, "tikhonov", "l1"])
@pytest.mark.parametrize("lmi", [0, 3])
def test_programs_are_dpp(penalty, lmi):
    """Every cached program re-solves with new Parameters, without recompiling."""
    shape = _Shape(4, 4, (True, False, True, False), (False, False, False, True), penalty, lmi)
    assert _least_squares_program(shape).problem.is_dpp()


def test_resolving_reuses_the_compiled_program(kabe):
    data = noisy_kabe(kabe)
    first = cu.update(kabe.model, data, method="cvxpy", regularization="tikhonov", lam=0.1, bounds=(0, None))
    hits = _least_squares_program.cache_info().hits
    second = cu.update(
        kabe.model, noisy_kabe(kabe, seed=4), method="cvxpy", regularization="tikhonov", lam=0.2, bounds=(0, None)
    )
    assert _least_squares_program.cache_info().hits == hits + 1
    assert not np.allclose(first.theta, second.theta)


def test_gcv_refuses_a_system_without_spare_equations():
    """With q <= p the GCV function is flat at round-off; choosing lam by it would mean nothing."""
    kabe = cu.problems.kabe_8dof()
    data = kabe.exact_modes(1).at_dofs([0, 1, 2, 3, 4, 5])  # q = 6 equations for p = 6 groups
    with pytest.raises(cu.SolverError, match="lam='gcv' needs more equations than groups"):
        cu.update(kabe.model, data, regularization="tikhonov", lam="gcv")


@pytest.mark.parametrize(
    "options",
    [
        {"method": "cvxpy", "regularization": "l1"},
        {"method": "cvxpy", "regularization": "l1", "lam": 1.0},
        {"regularization": "tikhonov", "lam": 0.1},
        {"method": "lstsq", "regularization": "tikhonov", "lam": "lcurve"},
    ],
)
def test_regularization_that_chose_theta_says_so(tam, options):
    """Issue 18, class 17: q = 5 < p = 6 (one mode at 5 test DOFs): the penalty chose theta, and the result says so."""
    res = cu.update(tam.model, tam.exact_modes(1), **options)
    (note,) = [w for w in res.warnings if "reduction error" not in w]  # the TAM's own warning aside
    assert "5 equations of rank 5 for 6 groups" in note
    assert f"{options['regularization']} regularization" in note and "chose the answer" in note
    assert "the data do not determine theta (rank 5 < 6 groups)" in res.message
    diagnosis = res.details["identifiability"]
    assert (diagnosis.rank, diagnosis.n_parameters, diagnosis.identifiable) == (5, 6, False)


def test_regularization_of_identifiable_data_adds_no_note(kabe):
    res = cu.update(kabe.model, kabe.simulated, method="cvxpy", regularization="l1")
    assert res.warnings == () and "identifiability" not in res.details
    assert "do not determine" not in res.message


@pytest.mark.parametrize("lam", [1e6, 1e100, 1e300])
def test_cvxpy_tikhonov_with_a_huge_lam_keeps_the_nominal_model(kabe, lam):
    """Issue 18, class 16's rule: a well-posed convex problem must not fail (lam = 1e100 made Clarabel fail)."""
    direct = cu.update(kabe.model, kabe.simulated, method="lstsq", regularization="tikhonov", lam=lam)
    res = cu.update(kabe.model, kabe.simulated, method="cvxpy", regularization="tikhonov", lam=lam, bounds=(0, None))
    np.testing.assert_allclose(res.s, direct.s, rtol=1e-6, atol=1e-9 * float(np.abs(kabe.model.nominal).max()))
    assert np.abs(res.s).max() <= 1e-3 * float(np.abs(kabe.model.nominal).max())
