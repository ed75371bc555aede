"""The iterative elimination (``elimination="iterative"``): exact residuals by conjugate gradients, the static
adjoint's Jacobian with the exact gradient, refactored where theta has moved far from the factored values."""

import dataclasses
import functools

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.updating import _dynamic_condensation as condensation_module
from cvxupdate.updating import _iterative_condensation as iterative_module
from cvxupdate.updating._direct_condensation import _DirectCondensation
from cvxupdate.updating._iterative_condensation import IterativeCondensation, NotDefinite, block_conjugate_gradients
from tests.helpers import measured_at_few_dofs


def _truss_measured_at(r, m, noise=0.0):
    """A 1,080-DOF truss boom (6 groups) at r test DOFs where its six lowest modes move, its m lowest exact modes (with
    noise of ``noise`` times each mode's peak on every shape entry), and the exact theta."""
    model = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=6)  # the DOFs where the six lowest move
    energy = np.sum(modes.shapes**2, axis=1)
    moving = np.flatnonzero(energy > 1e-3 * energy.max())
    dofs = np.sort(np.random.default_rng(0).choice(moving, size=r, replace=False))
    shapes = modes.shapes[dofs][:, :m]
    if noise:
        rng = np.random.default_rng(5)
        shapes = shapes + noise * np.abs(shapes).max(axis=0) * rng.standard_normal(shapes.shape)
    return model, cu.ModalData(shapes, modes.eigenvalues[:m], dofs=dofs), exact


def test_problem_2_comes_back_exact(tam):
    """Problem 2 (DOFs 2, 5-8, exact modes 1-2): the exact values (Table 4's k1-k6 = 50, 40, 60, 20, 30, 10)
    to 1e-10, as the direct elimination."""
    data = tam.exact_modes(2)
    res = cu.update(tam.model, data, reduction="dynamic", elimination="iterative")
    direct = cu.update(tam.model, data, reduction="dynamic", elimination="direct")
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    np.testing.assert_allclose(res.theta, direct.theta, rtol=1e-10)
    assert res.converged and res.warnings == () and res.details["elimination"] == "iterative"
    assert res.details["factorizations"] == 1 + res.details["adjoint_refreshes"]
    assert res.details["solves"] > 0 and res.details["cg_iterations"] > 0
    assert "conjugate gradients" in res.message


def test_problem_2_without_element_data_comes_back_exact(tam):
    """The same without the model's element deformations (each group's adjoint through its rows of ``K_j``, the
    refined adjoint formed again once): Table 4's values to 1e-10."""
    model = dataclasses.replace(tam.model, deformations=None)
    res = cu.update(model, tam.exact_modes(2), reduction="dynamic", elimination="iterative")
    assert res.converged and res.details["adjoint_refreshes"] >= 1
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)


@pytest.mark.parametrize(("r", "m"), [(30, 4), (30, 6), (40, 6), (60, 4)])
def test_exact_modes_come_back_exact(r, m):
    """Exact modes at 30-60 of 1,080 DOFs: the exact values to 1e-9, converged."""
    model, data, exact = _truss_measured_at(r, m)
    res = cu.update(model, data, reduction="dynamic", elimination="iterative")
    assert res.converged, res.warnings
    np.testing.assert_allclose(res.theta, exact, rtol=1e-9)


def test_noisy_modes_end_where_the_exact_gradient_vanishes(monkeypatch):
    """With noise (0.1 % of each mode's peak) the steps end at the direct elimination's stationary point (exact
    Jacobian) to 1e-9; without the duals' correction of the gradient they end 2.8e-3 away (the chord's own
    fixed point, where the static adjoint's gradient vanishes)."""
    model, data, _ = _truss_measured_at(40, 4, noise=1e-3)
    direct = cu.update(model, data, reduction="dynamic", elimination="direct")
    res = cu.update(model, data, reduction="dynamic", elimination="iterative")
    assert direct.converged and res.converged
    np.testing.assert_allclose(res.theta, direct.theta, rtol=1e-9)
    monkeypatch.setattr(iterative_module, "CONDENSATION_DUAL_ROUNDOFF", np.inf)
    plain = cu.update(model, data, reduction="dynamic", elimination="iterative")
    assert np.abs(plain.theta / direct.theta - 1).max() > 1e-4


def test_refined_noisy_modes_end_where_the_exact_gradient_vanishes(monkeypatch):
    """Refined (the first-order term and the refreshes, forced here at p = 6 < r = 40), the noisy steps too end at
    the direct elimination's stationary point to 1e-9: the refreshed adjoint changes the path, not the end."""
    model, data, _ = _truss_measured_at(40, 4, noise=1e-3)
    direct = cu.update(model, data, reduction="dynamic", elimination="direct")
    refined = functools.partial(IterativeCondensation, refined=True)
    monkeypatch.setattr(condensation_module, "IterativeCondensation", refined)
    far = model.with_nominal(model.nominal * (1 + 0.1 * np.cos(np.arange(model.n_groups))))
    res = cu.update(far, data, reduction="dynamic", elimination="iterative")
    assert res.converged and res.details["adjoint_refreshes"] >= 1
    np.testing.assert_allclose(res.theta, direct.theta, rtol=1e-9)


@pytest.mark.parametrize("element_data", [True, False])
def test_the_gradient_is_the_exact_one_where_the_duals_are_solved(element_data):
    """At a theta where the residual is not zero, J^T e of the iterative elimination's Jacobian (the static
    adjoint's, corrected) equals the direct elimination's exact J^T e to 1e-8; its J alone does not. With the
    elements' deformations (the forces ``diag(k_j) B_j psi``) and without them (``K_j``'s rows)."""
    model, data, exact = _truss_measured_at(40, 4, noise=1e-3)
    if not element_data:
        model = dataclasses.replace(model, deformations=None)
    theta = exact * 0.97
    problem = IterativeCondensation(model, data, model.nominal, "auto")
    problem._norm = 0.0  # the residual did not fall: the duals are solved
    errors, jacobian, _ = problem.evaluate(theta)
    exact_errors, exact_jacobian, _ = _DirectCondensation(model, data, "auto").evaluate(theta)
    np.testing.assert_allclose(errors, exact_errors, rtol=1e-9, atol=1e-9 * np.abs(exact_errors).max())
    gradient = exact_jacobian.T @ exact_errors
    np.testing.assert_allclose(jacobian.T @ errors, gradient, rtol=1e-8, atol=1e-10 * np.abs(gradient).max())
    problem._norm = np.inf  # falling: no duals, the static adjoint's gradient
    _, static, _ = problem.evaluate(theta)
    assert np.abs(static.T @ errors - gradient).max() > 1e-4 * np.abs(gradient).max()


def test_bounds_hold_in_every_step(tam):
    """A box that excludes the exact values: every iterate inside it, the bound active at the end."""
    data = tam.exact_modes(2)
    lower, upper = 0.5 * tam.model.nominal, 2.0 * tam.model.nominal
    lower[1] = 1.1 * tam.exact_theta[1]
    res = cu.update(tam.model, data, reduction="dynamic", bounds=(lower, upper), elimination="iterative")
    for record in res.history:
        assert np.all(record.theta >= lower - 1e-12) and np.all(record.theta <= upper + 1e-12)
    assert res.theta[1] == pytest.approx(lower[1]) and res.active_bounds[1] == -1


def test_poles_in_the_band_are_refused_with_the_cause():
    """Two eigenvalues of the model with the test DOFs fixed below the highest measured one: D_dd is not
    definite, and the error says so and names the other eliminations."""
    model, data, _ = measured_at_few_dofs()
    with pytest.raises(NotDefinite, match=r"not positive definite.*elimination='direct' or 'subspace'"):
        cu.update(model, data, reduction="dynamic", elimination="iterative")
    assert issubclass(NotDefinite, cu.ReductionError)


def test_auto_takes_it_with_many_columns_and_falls_back_where_it_cannot_run(monkeypatch):
    """With ``p m > r`` on a model above CONDENSATION_DIRECT_MAX_DOFS (lowered here) ``"auto"`` takes the iterative
    elimination; where a measured eigenvalue lies above the lowest fixed-interface one it runs the subspace and
    says why in ``details["iterative_attempt"]`` and the message."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    model, data, exact = _truss_measured_at(30, 6)  # p m = 36 > r = 30; fixed-interface ratio 1.44
    res = cu.update(model, data, reduction="dynamic")
    assert res.details["elimination"] == "iterative" and res.converged
    np.testing.assert_allclose(res.theta, exact, rtol=1e-9)
    model, data, _ = _truss_measured_at(24, 6)  # ratio 0.97: D_dd is not definite for the highest mode
    res = cu.update(model, data, reduction="dynamic")
    assert res.details["elimination"] == "subspace"
    # the highest mode's conjugate gradients meet a negative curvature, or first run past the auto limit
    why = res.details["iterative_attempt"]["message"]
    assert "not positive definite" in why or "conjugate gradients took more than" in why
    assert "the iterative elimination did not converge or could not run first" in res.message


def test_auto_keeps_an_iterative_result_whose_data_are_not_reproduced(monkeypatch):
    """Noise of 1 % of each mode's peak on 40 of 1,080 DOFs leaves a relative residual of about 2 %, the run
    not converged; with the residual limit below that (CONDENSATION_FALLBACK_RESIDUAL, 1e-4), ``"auto"``
    returns the iterative result (warned) and does not run the subspace after it; above it, the subspace runs
    and the attempt is kept."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    model, data, _ = _truss_measured_at(40, 6, noise=1e-2)  # p m = 36 < r: the iterative elimination forced in
    chosen = condensation_module.choose_elimination
    monkeypatch.setattr(
        condensation_module, "choose_elimination", lambda e, *shape: "iterative" if e == "auto" else chosen(e, *shape)
    )
    forced = cu.update(model, data, reduction="dynamic", elimination="iterative", max_iter=3)
    assert not forced.converged and forced.details["relative_residual"] > 1e-3
    kept = cu.update(model, data, reduction="dynamic", max_iter=3)
    assert kept.details["elimination"] == "iterative" and "iterative_attempt" not in kept.details
    assert kept.warnings[:-1] == forced.warnings  # and one more: why the subspace did not run, how to ask
    assert "the subspace was not run after the iterative elimination" in kept.warnings[-1]
    assert "elimination='subspace' runs it" in kept.warnings[-1]
    monkeypatch.setattr(condensation_module, "CONDENSATION_FALLBACK_RESIDUAL", 1.0)
    fallen = cu.update(model, data, reduction="dynamic", max_iter=3)
    assert fallen.details["elimination"] != "iterative" and "iterative_attempt" in fallen.details


def test_auto_gives_it_up_where_the_conjugate_gradients_take_too_long(monkeypatch):
    """Under ``"auto"`` a mode's conjugate gradients past CONDENSATION_CG_AUTO_ITER iterations (set to 0 here)
    hand the run to the subspace, with the reason; asked for by name the run goes on."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    monkeypatch.setattr(condensation_module, "CONDENSATION_CG_AUTO_ITER", 0)
    model, data, exact = _truss_measured_at(30, 6)
    res = cu.update(model, data, reduction="dynamic")
    assert res.details["elimination"] == "subspace"
    assert "conjugate gradients took more than 0 iterations" in res.details["iterative_attempt"]["message"]
    named = cu.update(model, data, reduction="dynamic", elimination="iterative")
    assert named.converged and named.details["elimination"] == "iterative"
    np.testing.assert_allclose(named.theta, exact, rtol=1e-9)


def test_choose_elimination_by_columns():
    large = 10**5
    assert condensation_module.choose_elimination("auto", 100, 300, large, 10) == "iterative"
    assert condensation_module.choose_elimination("auto", 6, 300, large, 10) == "subspace"
    # Many groups: the iterative elimination from three times as many as test DOFs, with or without the modes'
    # count; between r and 3 r the direct elimination.
    assert condensation_module.choose_elimination("auto", 300, 300, large, 10) == "direct"
    assert condensation_module.choose_elimination("auto", 899, 300, large, 10) == "direct"
    assert condensation_module.choose_elimination("auto", 900, 300, large, 10) == "iterative"
    assert condensation_module.choose_elimination("auto", 1000, 300, large) == "iterative"
    assert condensation_module.choose_elimination("auto", 100, 300, 1000, 10) == "direct"
    assert condensation_module.choose_elimination("iterative", 6, 300, 1000, 10) == "iterative"
    above = condensation_module.CONDENSATION_ITERATIVE_MAX_DOFS + 1  # the 998,400-DOF truss: the subspace
    assert condensation_module.choose_elimination("auto", 100, 300, above, 10) == "subspace"
    assert condensation_module.choose_elimination("auto", 1000, 300, above, 10) == "direct"


def test_auto_takes_it_with_many_groups_and_falls_back_to_the_direct_elimination(tam, monkeypatch):
    """With ``p >= r`` (CONDENSATION_ITERATIVE_GROUPS_RATIO set to 1) on a model above CONDENSATION_DIRECT_MAX_DOFS
    (lowered here) ``"auto"`` takes the iterative elimination (Problem 2: p = 6, r = 5; Table 4's values to 1e-10);
    where it cannot run (6 test DOFs of the 1,080-DOF truss, p = 6: the model with them fixed has an eigenvalue in
    the band) the direct elimination, not the subspace, and the result says why."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    monkeypatch.setattr(condensation_module, "CONDENSATION_ITERATIVE_GROUPS_RATIO", 1)
    res = cu.update(tam.model, tam.exact_modes(2), reduction="dynamic")
    assert res.details["elimination"] == "iterative" and res.converged
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    model, data, exact = _truss_measured_at(6, 6)
    res = cu.update(model, data, reduction="dynamic")
    assert res.details["elimination"] == "direct" and res.converged
    np.testing.assert_allclose(res.theta, exact, rtol=1e-9)
    assert "not positive definite" in res.details["iterative_attempt"]["message"]
    assert "the iterative elimination did not converge or could not run first" in res.message


def _noisy_problem_2(tam):
    """Problem 2's exact modes 1-2 (DOFs 2, 5-8) with noise of 0.1 % of each mode's peak on the shapes."""
    data = tam.exact_modes(2)
    shapes = np.asarray(data.shapes)
    noisy = shapes + 1e-3 * np.abs(shapes).max(axis=0) * np.random.default_rng(3).standard_normal(shapes.shape)
    return cu.ModalData(noisy, data.eigenvalues, dofs=data.dofs)


def test_a_result_is_checked_against_the_exact_gradient(tam, monkeypatch):
    """A converged iterative result above round-off (noisy modes, p >= r) carries the move of a Gauss-Newton step with
    the exact gradient there, ``details["stationarity_step"]``: below CONDENSATION_CHORD_STATIONARY at the direct
    elimination's stationary point (to 1e-9); with ``tol=1e-3`` the limit is the tol. Where the step would move a
    group by half its value (forced here), the result says it did not converge, and ``"auto"`` goes on with the
    direct elimination from its theta, saying why."""
    data = _noisy_problem_2(tam)
    direct = cu.update(tam.model, data, reduction="dynamic", elimination="direct")
    res = cu.update(tam.model, data, reduction="dynamic", elimination="iterative")
    assert res.converged and res.details["relative_residual"] > 1e-6
    assert 0 <= res.details["stationarity_step"] <= condensation_module.CONDENSATION_CHORD_STATIONARY
    np.testing.assert_allclose(res.theta, direct.theta, rtol=1e-9)
    # A loose tol is not held to the check's own limit: the result is as converged as that tol asks.
    loose = cu.update(tam.model, tam.exact_modes(2), reduction="dynamic", elimination="iterative", tol=1e-3)
    assert loose.converged
    monkeypatch.setattr(IterativeCondensation, "stationarity_step", lambda self, theta, lower, upper: 0.5)
    flagged = cu.update(tam.model, data, reduction="dynamic", elimination="iterative")
    assert not flagged.converged and flagged.status == "stalled"
    assert "settled where the exact gradient does not vanish" in flagged.warnings[-1]
    monkeypatch.setattr(condensation_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    monkeypatch.setattr(condensation_module, "CONDENSATION_ITERATIVE_GROUPS_RATIO", 1)
    fallen = cu.update(tam.model, data, reduction="dynamic")
    assert fallen.details["elimination"] == "direct" and fallen.details["start"] == "iterative"
    assert "not stationary" in fallen.details["iterative_attempt"]["message"]
    np.testing.assert_allclose(fallen.theta, direct.theta, rtol=1e-9)


def test_the_first_order_term_and_the_refresh_bring_the_jacobian_to_the_exact_one(monkeypatch):
    """Refined (by default where p >= r), the shift's adjoint to first order in ``lambda_i - sigma`` is closer to
    the exact Jacobian (the direct elimination's) than its zeroth order alone by about ``|lambda_i - sigma| /
    (mu_1 - sigma)``, at most 0.05 here (the fixed-interface ratio is 11.2; measured 0.035); at a theta 10 % off
    the factored values a first Jacobian is formed after refactoring there (one refresh), to the same accuracy;
    where the residual then fell more than fivefold (at the exact values) the adjoint is kept, however far theta
    moved. Not refined (p < r, the default here), the adjoint stays at the nominal values. (The term is forced:
    this truss's bound, 0.047, is below the threshold that takes it by default; the next test.)"""
    monkeypatch.setattr(iterative_module, "CONDENSATION_ADJOINT_SERIES_RTOL", 0.0)
    model, data, exact = _truss_measured_at(60, 4)
    direct = _DirectCondensation(model, data, "auto")

    def error(problem, theta):
        exact_jacobian = direct.evaluate(theta)[1]
        return np.linalg.norm(problem.evaluate(theta)[1] - exact_jacobian) / np.linalg.norm(exact_jacobian)

    problem = IterativeCondensation(model, data, model.nominal, "auto", refined=True)  # p = 6 < r: not by default
    first_order = error(problem, model.nominal)
    problem._adjoint_terms = []
    zeroth_order = error(problem, model.nominal)
    assert first_order < 0.05 * zeroth_order, (first_order, zeroth_order)
    assert problem.refreshes == 0 and problem.factorizations == 1
    far = model.nominal * (1 + 0.1 * np.cos(np.arange(model.n_groups)))
    problem = IterativeCondensation(model, data, model.nominal, "auto", refined=True)
    assert error(problem, far) < 10 * first_order and problem.refreshes == 1
    problem.evaluate(exact)  # the residual at round-off: contracted, no refresh
    assert problem.refreshes == 1 and np.abs(exact / far - 1).max() > 0.01
    # With fewer groups than test DOFs, by default: neither, and the zeroth order's error where theta has moved.
    plain = IterativeCondensation(model, data, model.nominal, "auto")
    assert not plain.refined and plain._adjoint_terms == []
    assert error(plain, far) > 10 * first_order and plain.refreshes == 0 and plain.factorizations == 1


def test_the_first_order_term_is_taken_where_the_fixed_interface_gap_calls_for_it(monkeypatch):
    """The zeroth-order term's error bound ``max_i |lambda_i - sigma| / (mu_1 - sigma)`` is formed from LOBPCG's
    lowest Ritz value at the nominal values (the eigensolution's ratio 11.2 here: 0.047), recorded, and the
    first-order term taken only where it is above CONDENSATION_ADJOINT_SERIES_RTOL; either way the steps end at
    the exact values."""
    model, data, exact = _truss_measured_at(60, 4)
    lam = np.asarray(data.eigenvalues)
    exact_ratios, _ = _DirectCondensation(model, data, "auto").fixed_interface(model.nominal, 3.0)
    sigma = iterative_module.CONDENSATION_CG_SHIFT * lam.max()
    expected = np.max(np.abs(lam - sigma)) / (exact_ratios[0] * lam.max() - sigma)
    results = {}
    for threshold in (iterative_module.CONDENSATION_ADJOINT_SERIES_RTOL, 0.5 * expected):
        monkeypatch.setattr(iterative_module, "CONDENSATION_ADJOINT_SERIES_RTOL", threshold)
        problem = IterativeCondensation(model, data, model.nominal, "auto", refined=True)
        assert problem.series_bound == pytest.approx(expected, rel=1e-3)
        results[threshold] = len(problem._adjoint_terms)
        monkeypatch.setattr(
            condensation_module, "IterativeCondensation", functools.partial(IterativeCondensation, refined=True)
        )
        result = cu.update(model, data, reduction="dynamic", elimination="iterative")
        assert result.details["series_bound"] == pytest.approx(expected, rel=1e-3)
        assert result.details["adjoint_order"] == results[threshold]
        np.testing.assert_allclose(result.theta, exact, rtol=1e-9)
    assert list(results.values()) == [0, 1]


def test_a_fixed_interface_estimate_that_missed_its_tolerance_is_not_trusted_near_the_threshold(monkeypatch):
    """Where LOBPCG's lowest value missed its tolerance (forced: one iteration, tolerance 0) the report takes the
    eigensolution unless that upper bound is at least twice the threshold, and no series bound is formed (the
    first-order term is taken)."""
    model, data, _ = _truss_measured_at(60, 4)  # ratio 11.2
    theta = model.nominal
    exact_ratios, _ = _DirectCondensation(model, data, "auto").fixed_interface(theta, 3.0)
    monkeypatch.setattr(iterative_module, "CONDENSATION_FIXED_INTERFACE_LOBPCG_ITER", 1)
    monkeypatch.setattr(iterative_module, "CONDENSATION_FIXED_INTERFACE_LOBPCG_RTOL", 0.0)
    problem = IterativeCondensation(model, data, theta, "auto", refined=True)
    assert problem.series_bound is None and len(problem._adjoint_terms) == 1
    problem._ritz_vectors = None  # a cold start, as the report's without a start's vectors
    near, _ = problem.fixed_interface(theta, 0.7 * exact_ratios[0])  # below < estimate < 2 below
    np.testing.assert_allclose(near[0], exact_ratios[0], rtol=1e-10)
    problem._ritz_vectors = None
    far, _ = problem.fixed_interface(theta, 0.3 * exact_ratios[0])
    assert far[0] >= exact_ratios[0] * (1 - 1e-9) and far[0] != pytest.approx(exact_ratios[0], rel=1e-10)


def test_the_fixed_interface_report_matches_the_eigensolution():
    """Above the band the report is LOBPCG's lowest Ritz value: the direct elimination's exact eigenvalue to
    1e-3 (and at least it: an upper bound)."""
    model, data, _ = _truss_measured_at(60, 4)  # ratio 11.2
    theta = model.nominal
    ratios, dofs = IterativeCondensation(model, data, theta, "auto").fixed_interface(theta, 3.0)
    exact_ratios, _ = _DirectCondensation(model, data, "auto").fixed_interface(theta, 3.0)
    assert exact_ratios[0] * (1 - 1e-9) <= ratios[0] <= exact_ratios[0] * (1 + 1e-3)
    assert dofs.size == 0


def test_block_conjugate_gradients_solves_each_column():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((40, 40))
    matrix = a @ a.T + 40 * np.eye(40)
    rhs = rng.standard_normal((40, 3))
    diagonal = np.diag(matrix)[:, None]
    x, iterations = block_conjugate_gradients(lambda v, _: matrix @ v, lambda v: v / diagonal, rhs, 0 * rhs, 1e-12)
    np.testing.assert_allclose(matrix @ x, rhs, atol=1e-9)
    assert 0 < iterations <= 40
    # a zero column stays zero, and a solution given as the start returns at once
    half = np.c_[rhs[:, :1], 0 * rhs[:, :1]]
    x0, _ = block_conjugate_gradients(lambda v, _: matrix @ v, lambda v: v, half, 0 * half, 1e-12)
    assert np.all(x0[:, 1] == 0)
    assert block_conjugate_gradients(lambda v, _: matrix @ v, lambda v: v, rhs, x, 1e-6)[1] == 0


def test_block_conjugate_gradients_drop_the_columns_that_have_converged():
    """A column that has converged is neither applied nor preconditioned again, and the others still converge:
    here an eigenvector's column converges in one iteration, a random one takes more."""
    rng = np.random.default_rng(2)
    a = rng.standard_normal((30, 30))
    matrix = a @ a.T + 30 * np.eye(30)
    eigenvector = np.linalg.eigh(matrix)[1][:, :1]
    rhs = np.c_[eigenvector, rng.standard_normal((30, 2))]
    shifts = np.array([0.0, 5.0, 10.0])  # each column its own operator, matrix - shift I, as each mode's D_dd
    applied, preconditioned = [], []

    def apply(vectors, columns):
        applied.append(columns.tolist())
        return matrix @ vectors - vectors * shifts[columns]

    def precondition(vectors):
        preconditioned.append(vectors.shape[1])
        return vectors

    x, iterations = block_conjugate_gradients(apply, precondition, rhs, 0 * rhs, 1e-12)
    for column, shift in enumerate(shifts):
        np.testing.assert_allclose((matrix - shift * np.eye(30)) @ x[:, column], rhs[:, column], atol=1e-9)
    assert iterations > 2 and applied[:2] == [[0, 1, 2], [0, 1, 2]] and [0] not in applied[2:]
    assert all(0 not in columns for columns in applied[2:]) and preconditioned[:2] == [3, 3]
    assert max(preconditioned[2:]) <= 2


def test_block_conjugate_gradients_refuses_an_indefinite_operator_and_a_short_budget():
    matrix = sp.diags([1.0, 2.0, -1.0, 3.0]).tocsr()
    rhs = np.ones((4, 1))
    assert block_conjugate_gradients(lambda v, _: matrix @ v, lambda v: v, rhs, 0 * rhs, 1e-12) is None
    spd = sp.diags(np.arange(1.0, 21.0)).tocsr()
    rhs = np.ones((20, 1))
    assert block_conjugate_gradients(lambda v, _: spd @ v, lambda v: v, rhs, 0 * rhs, 1e-12, max_iter=3) is None


def test_an_adjoint_that_would_not_fit_is_refused_before_any_factorization(tam, monkeypatch):
    """Above the exact path's memory limit (set to zero here) the error says so and names the subspace."""
    monkeypatch.setattr(iterative_module, "subspace_memory_limit", lambda: 0.0)
    monkeypatch.setattr(iterative_module, "factorize", None)  # never reached
    with pytest.raises(NotDefinite, match=r"memory limit; use elimination='subspace'"):
        cu.update(tam.model, tam.exact_modes(2), reduction="dynamic", elimination="iterative")
