"""The exact path for incomplete DOFs (``reduction="dynamic"``): the subspace elimination's driver."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given
from hypothesis import settings as hypothesis_settings
from hypothesis import strategies as st

import cvxupdate as cu
from cvxupdate.result import frozen_details
from cvxupdate.updating import _direct_condensation as direct_module
from cvxupdate.updating import _dynamic_condensation as condensation_module
from cvxupdate.updating import _subspace as subspace_module
from cvxupdate.updating._dynamic_condensation import dynamic_condensation
from cvxupdate.updating._subspace import SubspaceCondensation
from tests.helpers import measured_at_few_dofs
from tests.strategies import PINNED, RECOVERY_RTOL, measured


def test_problem_2_matches_the_dynamic_residual(tam):
    """Problem 2 (DOFs 2, 5-8, exact modes 1-2): theta to 1e-10 of the dynamic residual's (both exact). Six
    groups and five test DOFs: the default takes the direct elimination (its tests), so the subspace is asked."""
    data = tam.exact_modes(2)
    res = cu.update(tam.model, data, reduction="dynamic", elimination="subspace")
    reference = cu.update(tam.model, data, method="dynamic-residual")
    np.testing.assert_allclose(res.theta, reference.theta, rtol=1e-10)
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    assert res.converged and res.status == "optimal" and res.method == "dynamic-condensation"
    assert res.system is None and res.warnings == () and res.details["expansion_error"] <= 1e-12
    # the expanded modes are the exact model's (the d rows eliminated exactly)
    np.testing.assert_allclose(
        res.details["expanded"].shapes, cu.normal_modes(tam.exact_model, n_modes=2).shapes, atol=1e-9
    )


def test_bounds_hold_in_every_step(tam):
    """A box that excludes the exact values: every iterate inside it, the bound active at the end."""
    data = tam.exact_modes(2)
    lower = 0.5 * tam.model.nominal
    lower[1] = 1.1 * tam.exact_theta[1]  # k2 cannot fall to its exact value 40 from its nominal 50
    upper = 2.0 * tam.model.nominal
    res = cu.update(tam.model, data, reduction="dynamic", bounds=(lower, upper))
    for record in res.history:
        assert np.all(record.theta >= lower - 1e-12) and np.all(record.theta <= upper + 1e-12)
    assert res.theta[1] == pytest.approx(lower[1]) and res.active_bounds[1] == -1


def test_noisy_data_carry_no_reduction_error_in_the_limit(tam):
    """Small noise moves theta by about the noise, not by the Guyan TAM's reduction error."""
    data = tam.exact_modes(2)
    rng = np.random.default_rng(3)
    noisy = cu.ModalData(data.shapes * (1 + 1e-6 * rng.standard_normal(data.shapes.shape)), data.eigenvalues, data.dofs)
    exact_path = cu.update(tam.model, noisy, reduction="dynamic")
    guyan = cu.update(tam.model, noisy)
    error = lambda res: np.abs(res.theta / tam.exact_theta - 1).max()  # noqa: E731
    assert error(exact_path) < 1e-4 < error(guyan)


@pytest.mark.parametrize(
    "option",
    [{"method": "cvxpy"}, {"iterate": True}, {"regularization": "tikhonov", "lam": 1.0}, {"assembly": "adjoint"}],
)
def test_options_the_exact_path_does_not_take_are_refused(tam, option):
    with pytest.raises(cu.OptionError, match="dynamic"):
        cu.update(tam.model, tam.exact_modes(2), reduction="dynamic", **option)


def test_every_dof_measured_is_one_linear_fit(kabe):
    res = dynamic_condensation(kabe.model, kabe.simulated)
    np.testing.assert_allclose(res.theta, cu.update(kabe.model, kabe.simulated).theta, rtol=1e-9)


@pytest.mark.parametrize("elimination", ["subspace", "direct", "iterative"])
@hypothesis_settings(PINNED, max_examples=15)
@given(measured(), st.integers(1, 3))
def test_random_structures_match_the_dynamic_residual_with_exact_data(elimination, case, n_modes):
    """Where the dynamic residual recovers the exact values, the exact path does too (1e-10 apart), with either
    elimination, or says why not."""
    structure, dofs = case
    exact = structure.model.with_nominal(structure.exact_theta)
    data = cu.normal_modes(exact, n_modes=min(n_modes, dofs.size)).at_dofs(dofs)
    bounds = (0.01 * structure.model.nominal, None)
    try:
        assume(cu.identifiability(structure.model, data, method="dynamic-residual").identifiable)
        reference = cu.update(structure.model, data, method="dynamic-residual", bounds=bounds)
        res = cu.update(structure.model, data, reduction="dynamic", bounds=bounds, elimination=elimination)
    except (cu.DataError, cu.ReductionError, cu.IdentifiabilityError):
        assume(False)  # collinear modes, a measured eigenvalue of the held structure: no method's case
    scale = np.abs(structure.exact_theta).max()
    assume(np.abs(reference.theta - structure.exact_theta).max() <= RECOVERY_RTOL * scale)
    assert np.all(res.theta >= bounds[0] - 1e-12)
    if np.abs(res.theta - structure.exact_theta).max() <= 1e3 * RECOVERY_RTOL * scale:
        np.testing.assert_allclose(res.theta, reference.theta, rtol=1e-10, atol=1e-10 * scale)
    else:  # a local minimum of the non-convex condensation residual: never an exact fit claimed
        assert res.residual_norm > 1e-10 * np.abs(res.details["expanded"].shapes).max()


def test_the_exact_path_with_a_noise_model_reports_the_bound_and_refines():
    """reduction="dynamic" with noise= reports the Cramer-Rao bound at its solution; refine="ml" starts from it."""
    tam = cu.problems.kabe_tam()
    data = tam.exact_modes(3)
    noise = cu.NoiseModel(frequency=0.005, shapes=0.01)
    exact = cu.update(tam.model, data, reduction="dynamic", noise=noise)
    bound = cu.crlb(tam.model, data, noise, theta=exact.theta)
    assert exact.details["uncertainty"] == "bound at the solution"
    np.testing.assert_allclose(exact.standard_errors, bound.bound, rtol=1e-12)
    refined = cu.update(tam.model, data, reduction="dynamic", noise=noise, refine="ml")
    np.testing.assert_allclose(refined.theta, exact.theta, rtol=1e-8)
    with pytest.raises(cu.OptionError, match="refine"):
        cu.update(tam.model, data, reduction="dynamic", refine="ml")


def test_running_out_of_subspaces_is_reported():
    """With one growth allowed the expansions of a 480-DOF truss from 30 test DOFs cannot converge: it says so."""
    model = cu.problems.space_truss(10, 1, 4, booms=1)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 5)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=4)
    dofs = np.arange(0, model.n_dof, model.n_dof // 30)[:30]
    data = modes.at_dofs(dofs)
    short = cu.update(model, data, reduction="dynamic", elimination="subspace", max_iter=1)
    assert not short.converged and short.status == "max_iter"
    assert any("did not converge" in warning for warning in short.warnings)
    assert any("did not settle" in warning for warning in short.warnings)
    full = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert full.converged and full.status == "optimal" and full.warnings == ()
    np.testing.assert_allclose(full.theta, exact, rtol=1e-8)
    assert full.history[-1].relative_change <= 1e-10 or full.residual_norm <= 1e-12


def test_one_step_per_subspace():
    """After a step the subspace grows by the expansions' change along it before the next step: on a 4,800-DOF
    tied truss from 100 test DOFs the run takes at most one step more than it has subspaces (a second step in
    each subspace took 12 steps in 8 subspaces), and comes back exact."""
    model = cu.problems.space_truss(100, 3, 6, booms=1, tied=True)
    exact = model.nominal * (1.0 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=10)
    energy = np.sum(modes.shapes**2, axis=1)
    moving = np.flatnonzero(energy > 1e-3 * energy.max())
    data = modes.at_dofs(np.sort(np.random.default_rng(0).choice(moving, size=100, replace=False)))
    res = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert res.converged and res.status == "optimal"
    assert len(res.history) <= len(res.details["subspace"]) + 1
    np.testing.assert_allclose(res.theta, exact, rtol=1e-9)


def test_a_pole_in_the_compressed_subspace_keeps_the_last_evaluation_mapped(monkeypatch):
    """Where theta falls on a pole of the compressed subspace, the last evaluation is kept with its coefficients
    mapped into the compressed basis: the same expansions, the right shape."""
    model, data, _ = measured_at_few_dofs()
    data = cu.ModalData(data.shapes[:, :2], data.eigenvalues[:2], dofs=data.dofs)
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    condensation.start(model.nominal, model.nominal * 1.05)
    condensation.drop_strains()  # else dropping them would make the room
    state = condensation.evaluate(model.nominal)
    psi = condensation.shapes(state[2])
    outer = condensation_module._Outer(memory_limit=np.inf)
    monkeypatch.setattr(condensation, "evaluate", lambda theta, jacobian=True: None)
    after = condensation_module._make_room(condensation, model.nominal, state, 1, outer)
    assert outer.compressions and after[2].shape == (condensation.size, data.eigenvalues.size)
    assert after[0] is state[0]
    np.testing.assert_allclose(condensation.shapes(after[2]), psi, rtol=0, atol=1e-9 * np.abs(psi).max())


def _truss_at_30_dofs():
    model = cu.problems.space_truss(10, 1, 4, booms=1)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 5)))
    data = cu.normal_modes(model.with_nominal(exact), n_modes=4).at_dofs(np.arange(0, model.n_dof, 16)[:30])
    return model, data, exact


def test_a_subspace_at_the_memory_limit_is_compressed_and_the_run_goes_on(monkeypatch):
    """The subspace's memory (basis and reduced group matrices) is checked before each growth: with a limit
    that the first subspace already nearly fills, the subspace is compressed (to half, keeping the expansions
    and the lowest fixed-interface Ritz vectors) each time the next growth would not fit, and the run still
    comes back exact, within the limit, without a memory warning."""
    model, data, exact = _truss_at_30_dofs()
    full = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert full.converged and not any("memory" in w for w in full.warnings) and full.details["compressions"] == ()
    first = full.details["subspace"][0]
    sized = SubspaceCondensation(model, data, model.nominal, "auto")
    limit = float(sized.bytes_at(first + 1))  # the first subspace fits, no growth of it does
    monkeypatch.setattr(subspace_module, "subspace_memory_limit", lambda: limit)
    compressed = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert compressed.converged and compressed.warnings == ()
    assert compressed.details["compressions"] and not compressed.details["memory_limited"]
    # Every subspace within the limit (the element strains dropped first: the row form takes less).
    assert 0 < compressed.details["strains_dropped_at"] <= min(compressed.details["compressions"])
    assert sized.bytes_at(max(compressed.details["subspace"]), strains=False) <= limit
    np.testing.assert_allclose(compressed.theta, exact, rtol=1e-8)


def test_a_subspace_that_cannot_grow_even_compressed_stops_and_says_so(monkeypatch):
    """With a limit that not even the compressed subspace can grow in, the run stops growing, is not
    converged, and names the limit (with p = 1000 on the 96,000-DOF truss the run passed 20 GiB still
    growing)."""
    model, data, _ = _truss_at_30_dofs()
    first = cu.update(model, data, reduction="dynamic", elimination="subspace").details["subspace"][0]
    sized = SubspaceCondensation(model, data, model.nominal, "auto")
    limit = float(sized.bytes_at(2 * data.eigenvalues.size))
    monkeypatch.setattr(subspace_module, "subspace_memory_limit", lambda: limit)
    capped = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert not capped.converged
    assert capped.details["subspace"][-1] == first and capped.details["compressions"] == ()
    assert any("stopped growing at" in w and "GiB" in w for w in capped.warnings)
    assert capped.details["memory_limited"]
    assert capped.details["strains_dropped_at"] == 0  # without them the growth would not fit either: kept


def test_a_run_that_ends_before_gauss_newton_settles_is_not_optimal():
    """20 of 240 DOFs and 6 modes, five eigenvalues of the model with the test DOFs fixed below the band: the
    run ends where a growth puts theta on a pole of the reduced model, or where the steps stop short. Either
    it is exact, or it says that it is not: with several BLAS threads it ended 2.9e-5 off on such a pole,
    with a residual of 8e-7 of its terms, and reported itself converged (the subspace's Jacobian, not the
    data's, had made the gradient vanish there)."""
    model = cu.problems.space_truss(20, 1, 4)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 5)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=6)
    dofs = np.arange(0, model.n_dof, model.n_dof // 20)[:20]
    res = cu.update(model, modes.at_dofs(dofs), reduction="dynamic", elimination="subspace")
    if res.converged:
        np.testing.assert_allclose(res.theta, exact, rtol=1e-8)
    else:
        assert any("did not settle" in w or "gradient's duals" in w for w in res.warnings)


def test_with_noisy_modes_the_subspace_path_ends_where_the_exact_gradient_vanishes():
    """Noisy shapes leave a residual at the answer, so the gradient needs the duals ``D_dd^{-1} D_da e_i`` in the
    subspace too: the run checks them where it settles and grows by their corrections. It ends where the exact
    Jacobian's Gauss-Newton step (the direct elimination's, at the result) is within that step's round-off
    (3.2e-11 here; at the direct elimination's own result 5e-11 to 5.6e-9, with one or two BLAS threads: the
    cost is that flat); before the check it ended 3.4e-7 away and reported itself converged."""
    model, noisy = _noisy_truss()
    res = cu.update(model, noisy, reduction="dynamic", elimination="subspace")
    assert res.converged and res.details["dual_errors"]
    assert res.details["dual_errors"][-1] <= 1e-11
    errors, jacobian, _ = direct_module._DirectCondensation(model, noisy, "auto").evaluate(res.theta)
    step = np.linalg.lstsq(jacobian, -errors, rcond=None)[0]
    assert np.max(np.abs(step / res.theta)) <= 3e-8
    assert res.details["relative_residual"] > 1e-4  # the noise: a residual that is not zero


def test_a_step_the_grown_subspace_refutes_is_undone(monkeypatch):
    """A judge that always finds the point before a step better: each step judged again is undone and the trust
    region shrinks, and the run still ends at the exact values (the undone steps cost steps, not accuracy)."""
    original = SubspaceCondensation.evaluate

    def judged(self, theta, jacobian=True):
        state = original(self, theta, jacobian)
        if state is None or jacobian:
            return state
        return 0.0 * state[0], state[1], state[2]  # the point before the step looks exact

    model = cu.problems.space_truss(10, 1, 4, booms=1)  # 30 of its DOFs measured: the subspace grows
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 5)))
    data = cu.normal_modes(model.with_nominal(exact), n_modes=4).at_dofs(np.arange(0, model.n_dof, 16)[:30])
    plain = cu.update(model, data, reduction="dynamic", elimination="subspace")
    monkeypatch.setattr(SubspaceCondensation, "evaluate", judged)
    res = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert res.details["rejected"] > plain.details["rejected"]
    assert res.converged and res.status == "optimal"
    np.testing.assert_allclose(res.theta, exact, rtol=1e-8)


def test_the_fixed_interface_eigenvalues_are_reported_from_the_subspace():
    """details["fixed_interface"] is the lowest Ritz value of (K_dd(theta), M_dd) in the subspace over the highest
    measured eigenvalue: at least the true lowest (Courant-Fischer), and close to it where the subspace holds
    the expansions; the DOFs listed are unmeasured DOFs where those modes move most."""
    model, data, exact = measured_at_few_dofs()
    res = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert res.converged
    np.testing.assert_allclose(res.theta, exact, rtol=1e-8)  # poles in the band need not stop it
    d = np.setdiff1d(np.arange(model.n_dof), data.dofs)
    stiffness, mass = model.stiffness(res.theta).toarray()[np.ix_(d, d)], model.mass.toarray()[np.ix_(d, d)]
    true = scipy.linalg.eigh(stiffness, mass, eigvals_only=True, subset_by_index=[0, 5]) / data.eigenvalues.max()
    assert np.count_nonzero(true <= 1.0) == 2
    lowest = res.details["fixed_interface"]
    assert true[0] * (1 - 1e-12) <= lowest <= true[0] * (1 + 1e-3)
    dofs = res.details["fixed_interface_dofs"]
    assert dofs and not set(dofs) & set(data.dofs.tolist()) and max(dofs) < model.n_dof
    assert not res.warnings  # converged: nothing to explain


@pytest.mark.parametrize("elimination", ["subspace", "direct"])
def test_a_run_that_stops_short_with_poles_in_the_band_says_why(elimination):
    model, data, _ = measured_at_few_dofs()
    res = cu.update(model, data, reduction="dynamic", elimination=elimination, max_iter=1)
    assert not res.converged
    (why,) = [w for w in res.warnings if "test DOFs fixed" in w]
    assert "lie at or below the highest measured one" in why and "fixed_interface_dofs" in why
    assert str(list(res.details["fixed_interface_dofs"][:3]))[1:-1] in why


@pytest.mark.parametrize(
    ("elimination", "cause"), [("subspace", "converge slowly"), ("direct", direct_module.NEAR_POLES)]
)
def test_a_run_that_stops_short_with_a_pole_just_above_the_band_says_why(elimination, cause):
    """With the lowest fixed-interface eigenvalue above the band's top but below CONDENSATION_NEAR_BAND times
    it (the two lowest modes: 1.98 times) the warning names the cause (the subspace's expansions converge
    slowly; the direct elimination's condensations have poles near); above it (the lowest mode alone: 3.7
    times) no such warning."""
    model, data, _ = measured_at_few_dofs()
    said = []
    for k in (2, 1):
        low = cu.ModalData(data.shapes[:, :k], data.eigenvalues[:k], dofs=data.dofs)
        res = cu.update(model, low, reduction="dynamic", elimination=elimination, max_iter=1)
        assert not res.converged
        said.append((res.details["fixed_interface"], any(cause in w for w in res.warnings)))
    (near, warned_near), (far, warned_far) = said
    assert 1 < near < condensation_module.CONDENSATION_NEAR_BAND < far
    assert warned_near and not warned_far


def _weakest_direction(jacobian):
    norms = np.linalg.norm(jacobian, axis=0)
    return np.linalg.svd(jacobian / norms)[2][-1] / norms


def test_before_a_step_near_the_band_the_subspace_takes_the_expansions_derivatives(monkeypatch):
    """Just above the band (the two lowest modes: a fixed-interface Ritz value 2 times the band's top, below
    a CONDENSATION_WEAK_BAND of 3 here) the growth before a step adds, for each mode, K_ref^{-1} of the
    derivative load along the Jacobian's weakest directions and along the step: the grown basis spans
    them, and the state returned is the grown subspace's own evaluation. Farther above it (the lowest mode
    alone: 3.7 times) and in the band (all six modes: poles) nothing is added."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_WEAK_BAND", 3.0)
    model, data, _ = measured_at_few_dofs()
    grown = []
    for k in (2, 1, 6):
        low = cu.ModalData(data.shapes[:, :k], data.eigenvalues[:k], dofs=data.dofs)
        theta = model.nominal
        condensation = SubspaceCondensation(model, low, theta, "auto")
        condensation.start(theta, theta)
        state = condensation.evaluate(theta)
        size = condensation.size
        psi = condensation.shapes(state[2])
        expected = condensation.factor.solve(condensation.derivative_load(_weakest_direction(state[1]), psi))
        outer = condensation_module._Outer(memory_limit=np.inf)
        unbounded = np.full(theta.size, np.inf)
        after = condensation_module._grow_before_step(condensation, theta, state, -unbounded, unbounded, outer)
        grown.append(condensation.size - size)
        if k == 2:
            basis = condensation.basis
            np.testing.assert_allclose(basis.T @ basis, np.eye(condensation.size), atol=1e-10)
            missed = expected - basis @ (basis.T @ expected)
            assert np.linalg.norm(missed) <= 1e-8 * np.linalg.norm(expected)
            np.testing.assert_array_equal(after[0], condensation.evaluate(theta)[0])
        else:
            assert after is state
    assert grown == [(condensation_module.CONDENSATION_WEAK_DIRECTIONS + 1) * 2, 0, 0]


def test_the_growth_before_each_step_near_the_band_saves_steps(monkeypatch):
    """The same near-band case run to its end: exact either way, and within 1e-6 of the answer in fewer
    Gauss-Newton steps with the growth before each step than without it (4 against 8 when written; the
    steps after that are the round-off's, and their number depends on the factorization)."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_WEAK_BAND", 3.0)
    model, data, exact = measured_at_few_dofs()
    low = cu.ModalData(data.shapes[:, :2], data.eigenvalues[:2], dofs=data.dofs)
    steps = []
    for grow in (True, False):
        if not grow:
            monkeypatch.setattr(condensation_module, "_grow_before_step", lambda c, theta, state, *rest: state)
        res = cu.update(model, low, reduction="dynamic", elimination="subspace")
        assert res.converged
        np.testing.assert_allclose(res.theta, exact, rtol=1e-8)
        errors = [np.max(np.abs(record.theta / exact - 1)) for record in res.history]
        steps.append(1 + next(i for i, error in enumerate(errors) if error <= 1e-6))
    assert steps[0] < steps[1]


@pytest.mark.parametrize("room", ["strains", "both", "compressed", "none"])
def test_the_growth_before_a_step_stays_within_the_memory_limit(monkeypatch, room):
    """Where the growth before a step would pass the memory limit the element strains go first where that is
    enough, else the subspace is compressed (the strains dropped too where it fits only without them), and
    the growth made in the smaller one; where even that would not fit, nothing is made: the state comes back
    as it was."""
    monkeypatch.setattr(condensation_module, "CONDENSATION_WEAK_BAND", 3.0)
    model, data, _ = measured_at_few_dofs()
    data = cu.ModalData(data.shapes[:, :2], data.eigenvalues[:2], dofs=data.dofs)
    theta = model.nominal
    condensation = SubspaceCondensation(model, data, theta, "auto")
    condensation.start(theta, theta)
    added = (condensation_module.CONDENSATION_WEAK_DIRECTIONS + 1) * 2
    if room in ("strains", "both"):
        assert condensation.strain_b
        grown = condensation.size + added if room == "strains" else condensation.size // 2 + added
        limit = float(condensation.bytes_at(grown, strains=False))
    else:
        condensation.drop_strains()  # else dropping them would make the room
    state = condensation.evaluate(theta)
    size = condensation.size
    if room not in ("strains", "both"):
        limit = float(condensation.bytes_at(size + 1 if room == "compressed" else 2 * data.eigenvalues.size))
    outer = condensation_module._Outer(memory_limit=limit)
    unbounded = np.full(theta.size, np.inf)
    after = condensation_module._grow_before_step(condensation, theta, state, -unbounded, unbounded, outer)
    if room == "none":
        assert after is state and condensation.size == size and outer.compressions == []
        return
    if room == "strains":
        assert not condensation.strain_b and outer.strains_dropped_at == size and outer.compressions == []
        assert condensation.size == grown
        return
    assert outer.compressions == [size] and outer.compressed_at < condensation.size <= size  # then grown
    assert not condensation.strain_b and outer.strains_dropped_at == (size if room == "both" else 0)
    assert condensation.bytes_at(condensation.size) <= limit
    np.testing.assert_array_equal(after[0], condensation.evaluate(theta)[0])  # the grown subspace's own


def test_under_the_memory_limit_the_element_strains_go_before_the_growth_stops(monkeypatch):
    """Where the next growth would pass the limit with the element strains kept but not without them, the
    strains are dropped and the run goes on in the row form, to the same answer."""
    model, data, exact = measured_at_few_dofs()
    full = cu.update(model, data, reduction="dynamic", elimination="subspace")
    first = full.details["subspace"][0]
    sized = SubspaceCondensation(model, data, model.nominal, "auto")
    assert sized.strain_b
    # Room for every growth of the run in the row form, not with the strains.
    limit = float(sized.bytes_at(full.details["subspace"][-1] + 20, strains=False))
    monkeypatch.setattr(subspace_module, "subspace_memory_limit", lambda: limit)
    dropped = []
    drop = SubspaceCondensation.drop_strains

    def spy(self):
        # Dropped only where the next growth fits without the strains and not with them.
        grown = self.size + 2 * self.lam.size
        dropped.append((self.bytes_at(grown) > limit, self.bytes_at(grown, strains=False) <= limit))
        drop(self)
        assert self._strains.size == 0 and self.strain_offsets[-1] == 0

    monkeypatch.setattr(SubspaceCondensation, "drop_strains", spy)
    lean = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert dropped == [(True, True)]
    assert lean.converged and not lean.details["memory_limited"]
    assert first <= lean.details["strains_dropped_at"] < lean.details["subspace"][-1]
    np.testing.assert_allclose(lean.theta, exact, rtol=1e-8)
    assert full.details["strains_dropped_at"] == 0


@pytest.mark.parametrize("nominal", [1.8, 1.0])
def test_test_dofs_coupled_to_the_rest_through_the_mass_alone(nominal):
    """No group (nor the fixed part) couples a test DOF to an unmeasured one, only the mass does: no coupled
    rows at all. From a start near the answer the exact path comes back exact; from the nominal 1.0 it stops
    in a local minimum (theta 1.08, where the dynamic residual finds 2), and says that the data are not
    reproduced."""
    n = 10
    chain = np.zeros((n, n))
    for i, j in [(0, 1), *((k, k + 1) for k in range(2, n - 1))]:  # 0-1 and 2-...-9, no spring from 1 to 2
        chain[np.ix_([i, j], [i, j])] += [[1.0, -1.0], [-1.0, 1.0]]
    chain += np.eye(n)  # grounded
    mass = np.eye(n)
    mass[1, 2] = mass[2, 1] = 0.3
    model = cu.ParameterizedModel(mass, [chain], nominal=[nominal])
    data = cu.normal_modes(model.with_nominal([2.0]), n_modes=2).at_dofs([0, 1])
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    assert condensation.coupled_rows.size == 0
    res = cu.update(model, data, reduction="dynamic", elimination="subspace")
    (warned,) = [w for w in res.warnings if "data are not reproduced" in w] or [None]
    if nominal == 1.8:
        np.testing.assert_allclose(res.theta, [2.0], rtol=1e-10)
        assert res.converged and res.details["relative_residual"] < 1e-12 and warned is None
    else:
        assert abs(res.theta[0] - 2.0) > 0.5 and res.details["relative_residual"] > 0.1
        assert warned is not None and f"{res.details['relative_residual']:.2g}" in warned


def test_a_run_short_of_convergence_with_more_groups_than_test_dofs_names_the_direct_elimination(tam):
    """Problem 2 has six groups and five test DOFs: a subspace run cut short points to elimination='direct'
    (which the default takes there); a run with fewer groups than test DOFs does not."""
    short = cu.update(tam.model, tam.exact_modes(2), reduction="dynamic", elimination="subspace", max_iter=1)
    assert not short.converged
    assert any("elimination='direct'" in warning for warning in short.warnings)
    model = cu.problems.space_truss(10, 1, 4, booms=1)
    modes = cu.normal_modes(model.with_nominal(model.nominal * 1.05), n_modes=4)
    dofs = np.arange(0, model.n_dof, model.n_dof // 30)[:30]  # four groups, 30 test DOFs
    few_groups = cu.update(model, modes.at_dofs(dofs), reduction="dynamic", elimination="subspace", max_iter=1)
    assert not few_groups.converged and few_groups.details["elimination"] == "subspace"
    assert not any("elimination='direct'" in warning for warning in few_groups.warnings)
    # as many groups as test DOFs (six, Problem 2 measured at DOFs 1, 2, 5-8): the warning's boundary, p >= r
    six = cu.normal_modes(tam.exact_model, n_modes=2).at_dofs(np.array([0, 1, 4, 5, 6, 7]))
    even = cu.update(tam.model, six, reduction="dynamic", elimination="subspace", max_iter=1)
    assert not even.converged
    assert any("(p >= r)" in warning for warning in even.warnings)


def _noisy_truss():
    """A 540-DOF truss, 3 groups, its 3 lowest modes at 40 DOFs with 0.3 % noise on every shape entry."""
    model = cu.problems.space_truss(20, 2, 3)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 4)))
    data = cu.normal_modes(model.with_nominal(exact), n_modes=3).at_dofs(np.arange(0, model.n_dof, 13)[:40])
    noise = 1 + 0.003 * np.random.default_rng(0).standard_normal(data.shapes.shape)
    return model, cu.ModalData(data.shapes * noise, data.eigenvalues, dofs=data.dofs)


def test_a_duals_growth_onto_a_pole_ends_the_run_unconverged_and_says_so(monkeypatch):
    """Where the growth by the duals' corrections puts theta on a pole of the grown subspace, the run ends with
    the last evaluation (its coefficients padded to the grown subspace), not converged: the duals were found
    wanting there and could not be grown."""
    model, noisy = _noisy_truss()
    original = condensation_module._dual_correction

    def pole_after_growth(condensation, theta, state):
        monkeypatch.setattr(condensation, "evaluate", lambda theta, jacobian=True: None)
        return original(condensation, theta, state)

    monkeypatch.setattr(condensation_module, "_dual_correction", pole_after_growth)
    res = cu.update(model, noisy, reduction="dynamic", elimination="subspace")
    assert not res.converged and res.details["dual_errors"]
    assert res.details["expanded"].shapes.shape == (model.n_dof, 3)
    assert any("gradient's duals (their error times the relative residual" in w for w in res.warnings)


def _subspace_cut_short(monkeypatch):
    """The subspace path as auto takes it on a large model, cut to one step (so that it does not converge)."""
    real = condensation_module._subspace_path

    def one_step(model, data, reference, lower, upper, tol, max_iter, backend, refactor):
        return real(model, data, reference, lower, upper, tol, 1, backend, refactor)

    monkeypatch.setattr(condensation_module, "CONDENSATION_DIRECT_MAX_DOFS", 0)
    monkeypatch.setattr(condensation_module, "_subspace_path", one_step)
    # p m = 12 > r = 7 on the seven DOFs below: auto would take the iterative elimination first (its own tests)
    chosen = condensation_module.choose_elimination
    monkeypatch.setattr(
        condensation_module, "choose_elimination", lambda elimination, *shape: chosen(elimination, *shape[:3])
    )


def _seven_dofs(tam):
    return cu.normal_modes(tam.exact_model, n_modes=2).at_dofs(np.array([0, 1, 2, 4, 5, 6, 7]))


def test_auto_goes_on_by_the_direct_elimination_where_the_subspace_did_not_converge(tam, monkeypatch):
    """elimination="auto": a subspace run that did not converge is taken up by the direct elimination from
    its result (a 30,000-DOF truss boom at p = 30 ended 0.08 off, RESULTS.md); the result says so."""
    _subspace_cut_short(monkeypatch)
    data = _seven_dofs(tam)
    forced = cu.update(tam.model, data, reduction="dynamic", elimination="subspace")
    assert not forced.converged and forced.details["elimination"] == "subspace"  # no fallback when asked
    res = cu.update(tam.model, data, reduction="dynamic")
    assert res.converged and res.details["elimination"] == "direct" and res.details["start"] == "subspace"
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-10)
    attempt = res.details["subspace_attempt"]
    np.testing.assert_array_equal(attempt["theta"], forced.theta)
    assert attempt["warnings"] == forced.warnings and "did not converge" in res.message
    assert attempt["status"] == forced.status and len(attempt["history"]) == len(forced.history)
    assert attempt["details"]["subspace"] == forced.details["subspace"]
    # from the subspace's result the steps are not pulled back toward the nominal values
    assert all(record.damping is None for record in res.history)
    assert res.details["start_residual"] > res.residual_norm


@pytest.mark.parametrize(
    "limit", ["CONDENSATION_FALLBACK_MAX_DOFS", "CONDENSATION_FALLBACK_RESIDUAL"], ids=["size", "residual"]
)
def test_no_fallback_above_the_size_limit_or_where_the_data_are_not_reproduced(tam, monkeypatch, limit):
    _subspace_cut_short(monkeypatch)
    monkeypatch.setattr(condensation_module, limit, -1)
    res = cu.update(tam.model, _seven_dofs(tam), reduction="dynamic")
    assert not res.converged and res.details["elimination"] == "subspace"
    assert "subspace_attempt" not in res.details
    assert limit in res.warnings[-1] and "elimination='direct' runs it" in res.warnings[-1]


def test_noisy_modes_get_no_fallback_by_default(monkeypatch):
    """Noisy modes (0.3 % on every shape entry) leave a relative residual above CONDENSATION_FALLBACK_RESIDUAL
    (1e-4): a subspace run that did not converge is returned as it is, with a warning that names the residual
    and how to run the direct elimination; exact modes on the same truss get the fallback."""
    _subspace_cut_short(monkeypatch)
    model, noisy = _noisy_truss()
    res = cu.update(model, noisy, reduction="dynamic")
    assert res.details["relative_residual"] > condensation_module.CONDENSATION_FALLBACK_RESIDUAL
    assert not res.converged and res.details["elimination"] == "subspace" and "subspace_attempt" not in res.details
    assert "CONDENSATION_FALLBACK_RESIDUAL" in res.warnings[-1] and "relative residual of" in res.warnings[-1]
    assert "the direct elimination was not run after the subspace (it stopped (max_iter)" in res.warnings[-1]
    exact_theta = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 4)))  # as _noisy_truss, without the noise
    exact = cu.normal_modes(model.with_nominal(exact_theta), n_modes=3).at_dofs(noisy.dofs)
    fallen = cu.update(model, exact, reduction="dynamic")
    assert fallen.details["elimination"] == "direct" and "subspace_attempt" in fallen.details


def test_a_fallback_that_does_no_better_keeps_the_subspace_result_and_says_so(tam, monkeypatch):
    _subspace_cut_short(monkeypatch)
    data = _seven_dofs(tam)
    forced = cu.update(tam.model, data, reduction="dynamic", elimination="subspace")
    real = condensation_module.direct_condensation

    def worse(*args, **kwargs):  # from the nominal values (as where the subspace's theta is a pole), and worse
        out = real(*args, **kwargs)
        details = frozen_details({**out.details, "start": "nominal"})
        return dataclasses.replace(out, converged=False, residual_norm=10 * forced.residual_norm + 1.0, details=details)

    monkeypatch.setattr(condensation_module, "direct_condensation", worse)
    res = cu.update(tam.model, data, reduction="dynamic")
    assert res.details["elimination"] == "subspace" and not res.converged
    np.testing.assert_array_equal(res.theta, forced.theta)
    assert res.warnings[: len(forced.warnings)] == forced.warnings
    assert "did not converge either" in res.warnings[-1]

    for error in (cu.IdentifiabilityError("J does not determine k1"), MemoryError("8 GB")):

        def refused(*args, error=error, **kwargs):
            raise error

        monkeypatch.setattr(condensation_module, "direct_condensation", refused)
        res = cu.update(tam.model, data, reduction="dynamic")
        assert res.details["elimination"] == "subspace"
        assert f"could not run ({type(error).__name__}: {error})" in res.warnings[-1]
        np.testing.assert_array_equal(res.theta, forced.theta)


def test_the_direct_elimination_starts_at_start_where_the_residual_is_defined(tam, monkeypatch):
    """``start`` is taken unless the residual is undefined there (a pole; then the nominal start)."""
    data = _seven_dofs(tam)
    lower, upper = np.full(6, -np.inf), np.full(6, np.inf)
    options = {"tol": 1e-10, "max_iter": 50, "backend": "auto", "method": "dynamic-condensation"}
    near = direct_module.direct_condensation(
        tam.model, data, tam.model.nominal, lower, upper, start=tam.exact_theta * 1.01, **options
    )
    assert near.details["start"] == "subspace" and near.converged
    np.testing.assert_allclose(near.theta, tam.exact_theta, rtol=1e-10)
    assert np.abs(near.history[0].theta / tam.exact_theta - 1).max() < 0.01  # its first step from there
    real = direct_module._DirectCondensation.evaluate
    pole = tam.exact_theta * 1.01

    def undefined_at_start(self, theta, jacobian=True):
        return None if np.array_equal(theta, pole) else real(self, theta, jacobian)

    monkeypatch.setattr(direct_module._DirectCondensation, "evaluate", undefined_at_start)
    nominal = direct_module.direct_condensation(tam.model, data, tam.model.nominal, lower, upper, start=pole, **options)
    assert nominal.details["start"] == "nominal" and nominal.converged


def test_the_fallback_takes_at_most_its_steps_and_says_so_where_it_did_not_converge(tam, monkeypatch):
    _subspace_cut_short(monkeypatch)
    monkeypatch.setattr(condensation_module, "CONDENSATION_FALLBACK_STEPS", 1)
    res = cu.update(tam.model, _seven_dofs(tam), reduction="dynamic")
    assert res.details["elimination"] == "direct" and len(res.history) == 1 and not res.converged
    assert "for at most 1 steps (details['subspace_attempt'])" in res.warnings[-1]
