"""The exact path without a subspace (``reduction="dynamic", elimination="direct"``) and its regularized steps."""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate._defaults import (
    CONDENSATION_DIRECT_MAX_DOFS,
    CONDENSATION_FIXED_INTERFACE_MODES,
    CONDENSATION_FIXED_INTERFACE_RTOL,
    CONDENSATION_ITERATIVE_MAX_DOFS,
    CONDENSATION_NEAR_BAND,
    CONDENSATION_PRIOR_DECAY,
)
from cvxupdate._linalg._iterative_regularization import IterativeRegularization
from cvxupdate._linalg.factorization import available_backends
from cvxupdate.result import IterationRecord
from cvxupdate.updating import _direct_condensation as direct_module
from cvxupdate.updating import _dynamic_condensation as dynamic_module
from cvxupdate.updating._condensation_warnings import fixed_interface_warnings
from cvxupdate.updating._direct_condensation import _DirectCondensation, steps_at_roundoff
from cvxupdate.updating._dynamic_condensation import choose_elimination
from cvxupdate.updating._subspace import SubspaceCondensation
from tests.helpers import assert_jacobian_by_central_differences, measured_at_few_dofs


def test_problem_2_comes_back_exact(tam):
    """Problem 2 (DOFs 2, 5-8, exact modes 1-2): the exact values to 1e-10, the exact model's modes expanded."""
    data = tam.exact_modes(2)
    res = cu.update(tam.model, data, reduction="dynamic", elimination="direct")
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    assert res.converged and res.status == "optimal" and res.method == "dynamic-condensation"
    assert res.details["elimination"] == "direct" and res.warnings == ()
    assert res.details["factorizations"] >= 2 * len(res.history)  # two modes, at least one evaluation per step
    np.testing.assert_allclose(
        res.details["expanded"].shapes, cu.normal_modes(tam.exact_model, n_modes=2).shapes, atol=1e-9
    )


def test_the_residual_and_jacobian_are_the_subspace_paths_with_every_direction(tam):
    """With a subspace holding every unmeasured direction the Galerkin residual is exact: both paths agree."""
    data = tam.exact_modes(2)
    theta = tam.model.nominal * np.linspace(0.8, 1.2, tam.model.n_groups)
    subspace = SubspaceCondensation(tam.model, data, tam.model.nominal, "auto")
    subspace.grow(np.eye(subspace.d.size))
    errors, jacobian, _ = subspace.evaluate(theta)
    direct_errors, direct_jacobian, _ = _DirectCondensation(tam.model, data, "auto").evaluate(theta)
    np.testing.assert_allclose(direct_errors, errors, rtol=1e-9, atol=1e-12 * np.abs(errors).max())
    np.testing.assert_allclose(direct_jacobian, jacobian, rtol=1e-9, atol=1e-12 * np.abs(jacobian).max())


def test_the_jacobian_is_exact(tam):
    """The adjoint Jacobian against central differences of the residual."""
    problem = _DirectCondensation(tam.model, tam.exact_modes(2), "auto")
    theta = tam.model.nominal * np.linspace(1.2, 0.8, tam.model.n_groups)
    _, jacobian, _ = problem.evaluate(theta)
    assert_jacobian_by_central_differences(lambda t: problem.evaluate(t, jacobian=False)[0], jacobian, theta)


@pytest.mark.parametrize(
    "matrix",
    [np.diag([2.0, -1.0, 3.0]) + 0.1, np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 3.0]])],
    ids=["negative-diagonal", "positive-diagonal"],
)
def test_an_indefinite_block_is_factored_by_lu(tam, matrix):
    """Above the lowest fixed-interface eigenvalue ``K_dd - lambda M_dd`` is indefinite: LU solves it, after one
    failed attempt at most (no diagnosis of the moving rows)."""
    problem = _DirectCondensation(tam.model, tam.exact_modes(2), "auto")
    matrix = sp.csc_array(matrix)
    solve = problem._solver(matrix)
    rhs = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(matrix @ solve(rhs), rhs, atol=1e-12)
    assert problem.factorizations <= 2
    assert problem._solver(sp.csc_array(np.zeros((2, 2)) + 1.0)) is None  # singular: a pole, refused


def test_an_unknown_backend_is_refused(tam):
    with pytest.raises(cu.ReductionError, match="unknown factorization backend"):
        cu.update(tam.model, tam.exact_modes(2), reduction="dynamic", elimination="direct", backend="bogus")


def test_a_group_at_zero_moves_off_it(tam):
    """A nominal value of zero (and theta there) still gives the trust region a size: the group moves."""
    nominal = tam.model.nominal.copy()
    nominal[5] = 0.0
    res = cu.update(tam.model.with_nominal(nominal), tam.exact_modes(2), reduction="dynamic", elimination="direct")
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-9)
    assert res.converged


def test_bounds_hold_in_every_step(tam):
    """A box that excludes the exact values: every iterate inside it, the bound active at the end."""
    data = tam.exact_modes(2)
    lower = 0.5 * tam.model.nominal
    lower[1] = 1.1 * tam.exact_theta[1]  # k2 cannot fall to its exact value 40 from its nominal 50
    upper = 2.0 * tam.model.nominal
    res = cu.update(tam.model, data, reduction="dynamic", elimination="direct", bounds=(lower, upper))
    for record in res.history:
        assert np.all(record.theta >= lower - 1e-12) and np.all(record.theta <= upper + 1e-12)
    assert res.theta[1] == pytest.approx(lower[1]) and res.active_bounds[1] == -1


def test_a_far_start_is_regularized_and_still_comes_back_exact(tam):
    """From nominal values three times the exact ones the first step would leave the trust region: the steps
    are pulled toward the nominal values, and the pull, falling each step and dropped once the plain step is
    short, leaves no bias."""
    model = tam.model.with_nominal(3.0 * tam.exact_theta)
    res = cu.update(model, tam.exact_modes(2), reduction="dynamic", elimination="direct")
    assert res.details["prior_weight"] > 0
    assert res.history[0].damping == pytest.approx(res.details["prior_weight"])
    assert res.history[1].damping == pytest.approx(CONDENSATION_PRIOR_DECAY * res.details["prior_weight"])
    weights = [record.damping for record in res.history]
    released = weights.index(None)  # plain Gauss-Newton from there on: the run ends only without the prior
    assert 1 < released < len(weights) and all(weight is None for weight in weights[released:])
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-9)
    assert res.converged


def test_noisy_modes_end_where_the_exact_gradient_vanishes():
    """With 1 % shape noise the residual is not zero at the answer, and near it the cost stops resolving the
    steps (its round-off, about 1e-12 of it here, against changes of 1e-13): the steps are then judged by the
    exact gradient. Halving them until the cost fell by chance had ended this case, reported converged, where
    one more exact Gauss-Newton step was 3.2e-6 of theta (benchmarks/bench_noisy_subspace.py's fourth case)."""
    model = cu.problems.space_truss(20, 1, 3)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, model.n_groups + 1)))
    dofs = np.arange(0, model.n_dof, model.n_dof // 80)[:80]
    data = cu.normal_modes(model.with_nominal(exact), n_modes=4).at_dofs(dofs)
    noisy = cu.ModalData(
        data.shapes * (1 + 0.01 * np.random.default_rng(0).standard_normal(data.shapes.shape)),
        data.eigenvalues,
        dofs=data.dofs,
    )
    res = cu.update(model, noisy, reduction="dynamic", elimination="direct")
    errors, jacobian, _ = _DirectCondensation(model, noisy, "auto").evaluate(res.theta)
    step = np.linalg.lstsq(jacobian, -errors, rcond=None)[0]
    assert res.converged
    assert np.max(np.abs(step / res.theta)) < 1e-9


def test_the_option_is_checked(tam):
    data = tam.exact_modes(2)
    with pytest.raises(cu.OptionError, match="elimination must be one of"):
        cu.update(tam.model, data, reduction="dynamic", elimination="dense")
    with pytest.raises(cu.OptionError, match="elimination='direct' is an option of the exact path"):
        cu.update(tam.model, data, elimination="direct")


def test_auto_takes_the_direct_elimination_with_more_groups_than_test_dofs_or_few_dofs(tam, monkeypatch):
    """``elimination="auto"`` (the default): direct where the model is small (Problem 2: p = 6, r = 5), where
    r <= p < 3 r, or where p >= 3 r above the iterative elimination's size limit; the subspace where p < r on a
    large model (the same model measured at 7 DOFs, with the size limit set to zero) unless p m > r (then the
    iterative elimination, as for p >= 3 r); an explicit choice is kept; the result says which ran."""
    large = CONDENSATION_DIRECT_MAX_DOFS + 1
    # p >= 3 r: the iterative elimination first up to its size limit, the direct one above it; r <= p < 3 r: direct.
    assert choose_elimination("auto", 1000, 300, large) == "iterative"
    assert choose_elimination("auto", 300, 300, large) == choose_elimination("auto", 899, 300, large) == "direct"
    assert choose_elimination("auto", 1000, 300, CONDENSATION_ITERATIVE_MAX_DOFS + 1) == "direct"
    assert choose_elimination("auto", 299, 300, large) == choose_elimination("auto", 100, 300, large) == "subspace"
    assert choose_elimination("subspace", 1000, 300, large) == "subspace"
    assert choose_elimination("direct", 6, 300, large) == "direct"
    # A small model: the direct elimination whatever p.
    assert choose_elimination("auto", 6, 300, CONDENSATION_DIRECT_MAX_DOFS) == "direct"
    assert choose_elimination("subspace", 6, 300, CONDENSATION_DIRECT_MAX_DOFS) == "subspace"
    data = tam.exact_modes(2)
    assert cu.update(tam.model, data, reduction="dynamic").details["elimination"] == "direct"
    forced = cu.update(tam.model, data, reduction="dynamic", elimination="subspace")
    assert forced.details["elimination"] == "subspace" and forced.details["subspace"]
    modes = cu.normal_modes(tam.exact_model, n_modes=2)
    seven = modes.at_dofs(np.array([0, 1, 2, 4, 5, 6, 7]))
    res = cu.update(tam.model, seven, reduction="dynamic")
    assert res.details["elimination"] == "direct"
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    monkeypatch.setattr(dynamic_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    res = cu.update(tam.model, seven, reduction="dynamic")
    assert res.details["elimination"] == "iterative"  # p m = 12 > r = 7 (test_iterative_condensation.py)
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    one = cu.ModalData(seven.shapes[:, :1], seven.eigenvalues[:1], dofs=seven.dofs)  # p m = 6 < r = 7
    res = cu.update(tam.model, one, reduction="dynamic")
    assert res.details["elimination"] == "subspace"
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)


@pytest.mark.parametrize("dense_limit", [None, 0], ids=["dense", "shift-invert"])
def test_the_fixed_interface_eigenvalues_are_reported_exactly(monkeypatch, dense_limit):
    """details["fixed_interface"] is the lowest eigenvalue of (K_dd(theta), M_dd) over the highest measured one
    (dense, or by shift-invert about zero where the unmeasured DOFs are many); the DOFs listed are unmeasured
    DOFs where the modes below CONDENSATION_NEAR_BAND times the band move most."""
    if dense_limit is not None:
        monkeypatch.setattr(direct_module, "DENSE_EIGEN_LIMIT", dense_limit)
    model, data, exact = measured_at_few_dofs()
    res = cu.update(model, data, reduction="dynamic", elimination="direct")
    assert res.converged
    np.testing.assert_allclose(res.theta, exact, rtol=1e-8)
    d = np.setdiff1d(np.arange(model.n_dof), data.dofs)
    stiffness, mass = model.stiffness(res.theta).toarray()[np.ix_(d, d)], model.mass.toarray()[np.ix_(d, d)]
    last = CONDENSATION_FIXED_INTERFACE_MODES - 1
    true = scipy.linalg.eigh(stiffness, mass, eigvals_only=True, subset_by_index=[0, last]) / data.eigenvalues.max()
    assert res.details["fixed_interface"] == pytest.approx(true[0], rel=CONDENSATION_FIXED_INTERFACE_RTOL)
    dofs = res.details["fixed_interface_dofs"]
    assert 1 <= len(dofs) <= np.count_nonzero(true < CONDENSATION_NEAR_BAND)
    assert not set(dofs) & set(data.dofs.tolist()) and len(set(dofs)) == len(dofs)
    assert not res.warnings  # converged: nothing to explain


@pytest.mark.parametrize("backend", available_backends())
def test_an_indefinite_k_dd_is_reported_as_such(monkeypatch, backend):
    """At a theta where K_dd is indefinite (a group at -5 times its value) the dense eigensolution's lowest
    ratio is negative; shift-invert about zero would find the eigenvalues nearest zero instead, so beyond the
    dense size the failed factorization reports -inf; both warn that K_dd is not positive definite."""
    model, data, exact = measured_at_few_dofs()
    theta = exact.copy()
    theta[2] *= -5.0
    problem = _DirectCondensation(model, data, backend)
    dense, _ = problem.fixed_interface(theta, CONDENSATION_NEAR_BAND)
    assert dense[0] < 0
    monkeypatch.setattr(direct_module, "DENSE_EIGEN_LIMIT", 0)
    ratios, dofs = problem.fixed_interface(theta, CONDENSATION_NEAR_BAND)
    assert ratios.tolist() == [-np.inf] and dofs.size == 0
    for reported in (dense, ratios):
        (warning,) = fixed_interface_warnings(reported, dofs)
        assert "K_dd(theta) is not positive definite" in warning


@pytest.mark.parametrize("dense_limit", [None, 0], ids=["dense", "shift-invert"])
def test_massless_unmeasured_dofs_still_give_the_fixed_interface_eigenvalues(monkeypatch, dense_limit):
    """A semi-definite M_dd (every 50th unmeasured DOF massless): the dense generalized eigensolution needs M_dd
    definite and gives way to shift-invert, which needs it semi-definite only; the lowest eigenvalues are
    the inverses of the largest of (M_dd, K_dd)."""
    if dense_limit is not None:
        monkeypatch.setattr(direct_module, "DENSE_EIGEN_LIMIT", dense_limit)
    model, data, exact = measured_at_few_dofs()
    problem = _DirectCondensation(model, data, "auto")
    keep = np.ones(problem.d.size)
    keep[::50] = 0.0
    problem.m_dd = sp.csc_array(sp.diags_array(keep) @ problem.m_dd @ sp.diags_array(keep))
    ratios, _ = problem.fixed_interface(exact, CONDENSATION_NEAR_BAND)
    k_dd = model.stiffness(exact).toarray()[np.ix_(problem.d, problem.d)]
    inverse = scipy.linalg.eigh(problem.m_dd.toarray(), k_dd, eigvals_only=True)[::-1]  # 1 / lambda, largest first
    expected = 1.0 / inverse[:CONDENSATION_FIXED_INTERFACE_MODES] / data.eigenvalues.max()
    np.testing.assert_allclose(ratios, expected, rtol=1e-6)


def test_test_dofs_outside_the_model_are_refused_by_name_whichever_elimination(tam):
    data = tam.exact_modes(2)
    outside = cu.ModalData(data.shapes, data.eigenvalues, dofs=[1, 4, 5, 6, 99])
    for elimination in ("auto", "direct", "subspace"):
        with pytest.raises(cu.DataError, match=r"dofs \[99\] are out of range"):
            cu.update(tam.model, outside, reduction="dynamic", elimination=elimination)


def test_complete_data_need_no_elimination(tam):
    """Every DOF measured: the residual is linear in theta, no elimination runs, and the result says so."""
    complete = cu.normal_modes(tam.exact_model, n_modes=2)
    for elimination in ("auto", "direct", "subspace"):
        res = cu.update(tam.model, complete, reduction="dynamic", elimination=elimination)
        assert res.details["elimination"] == "none" and res.converged
        np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)


class TestIterativeRegularization:
    """The prior term: its first weight, its decay, and the rows it adds."""

    def setup_method(self):
        rng = np.random.default_rng(0)
        self.jacobian = rng.standard_normal((12, 4)) @ np.diag([1.0, 1.0, 1e-3, 1e-4])
        self.center = np.array([1.0, 2.0, 3.0, 4.0])

    def start(self, errors, theta=None):
        theta = self.center if theta is None else theta
        return IterativeRegularization.start(
            self.jacobian, errors, theta, self.center, max_step=0.25, decay=0.1, floor=1e-18
        )

    def test_no_prior_where_the_plain_step_is_short(self):
        short = -self.jacobian @ (0.01 * self.center)  # the Gauss-Newton step moves each value by 1 %
        assert self.start(short) is None

    def test_the_first_weight_holds_the_step_within_the_trust_region(self):
        rng = np.random.default_rng(1)
        errors = rng.standard_normal(12)  # along the weak columns the plain step is huge
        prior = self.start(errors)
        assert prior is not None and prior.weight > 0
        augmented = prior.augment(self.center, (errors, self.jacobian, None))
        step = np.linalg.lstsq(augmented[1], -augmented[0], rcond=None)[0]
        assert np.abs(step / self.center).max() == pytest.approx(0.25, rel=1e-2)
        # the smallest such weight: a tenth of it lets the step out
        weaker = IterativeRegularization(prior.center, prior.scale, 0.1 * prior.weight, prior.reference, 0.1, 1e-18)
        augmented = weaker.augment(self.center, (errors, self.jacobian, None))
        assert np.abs(np.linalg.lstsq(augmented[1], -augmented[0], rcond=None)[0] / self.center).max() > 0.25

    def test_the_prior_is_released_where_the_plain_step_is_short(self):
        prior = IterativeRegularization(self.center, self.center, 1.0, 1.0, 0.1, 1e-18, release=0.01)
        assert prior.released(self.jacobian, -self.jacobian @ (0.005 * self.center), self.center)
        assert not prior.released(self.jacobian, -self.jacobian @ (0.05 * self.center), self.center)

    def test_the_weight_decays_and_is_dropped_below_its_floor(self):
        prior = IterativeRegularization(self.center, self.center, 1e-3, 1.0, 0.1, 1e-5)
        assert prior.decayed().weight == pytest.approx(1e-4) and prior.decayed().relative == pytest.approx(1e-4)
        assert prior.decayed().decayed().decayed() is None

    def test_augment_and_strip_are_inverse(self):
        prior = IterativeRegularization(self.center, self.center, 4.0, 1.0, 0.1, 1e-18)
        errors, theta = np.arange(12.0), 2 * self.center
        augmented = prior.augment(theta, (errors, self.jacobian, "rest"))
        np.testing.assert_allclose(augmented[0][12:], 2.0 * (theta - self.center) / self.center)
        np.testing.assert_allclose(augmented[1][12:], np.diag(2.0 / self.center))
        stripped = prior.strip(augmented)
        np.testing.assert_array_equal(stripped[0], errors)
        np.testing.assert_array_equal(stripped[1], self.jacobian)
        assert stripped[2] == "rest"
        assert prior.augment(theta, (errors, None))[1] is None


def _history(changes, norms):
    return [
        IterationRecord(k + 1, np.ones(2), change, norm)
        for k, (change, norm) in enumerate(zip(changes, norms, strict=True))
    ]


def test_steps_that_stop_shrinking_on_a_flat_residual_are_at_round_off():
    """The 3,000-DOF truss boom's noisy run (bench_elimination_size.py): steps of 5e-8 and then no smaller,
    the residual norm the same to 13 digits."""
    flat = [3.254693356069e-03] * 6
    assert steps_at_roundoff(_history([1.2e-7, 8.0e-8, 5.3e-8, 7.1e-8, 8.3e-8, 5.6e-8], flat))
    # still shrinking (linear convergence, however slow): not yet
    assert not steps_at_roundoff(_history([1.2e-7, 8.0e-8, 5.3e-8, 5.2e-8, 5.1e-8, 5.0e-8], flat))
    # the residual still falls: the steps are doing something
    falling = [3.3e-3, 3.29e-3, 3.28e-3, 3.27e-3, 3.26e-3, 3.25e-3]
    assert not steps_at_roundoff(_history([1.2e-7, 8.0e-8, 5.3e-8, 7.1e-8, 8.3e-8, 5.6e-8], falling))
    assert not steps_at_roundoff(_history([5.3e-8, 7.1e-8, 8.3e-8], flat[:3]))  # too few steps to tell


def test_a_run_whose_steps_bounce_at_round_off_stops_and_says_so(monkeypatch):
    """The loop stops there, stalled, with a warning that names the size the steps stopped at."""
    calls = []
    real = direct_module.steps_at_roundoff

    def after_three(history):
        calls.append(len(history))
        return len(history) >= 3 or real(history)

    monkeypatch.setattr(direct_module, "steps_at_roundoff", after_three)
    tam = cu.problems.kabe_tam()
    far = tam.model.with_nominal(1.5 * tam.exact_theta)
    res = cu.update(far, tam.exact_modes(2), reduction="dynamic", elimination="direct")
    # stopped at the first check, which is made only once the prior is gone
    assert res.status == "stalled" and not res.converged
    assert calls[0] == len(res.history) and res.history[-1].damping is None and res.history[0].damping is not None
    assert any("stopped shrinking" in warning for warning in res.warnings)
