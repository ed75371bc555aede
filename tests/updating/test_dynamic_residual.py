"""The modal dynamic residual: unmeasured mode components as unknowns, variable-projection Gauss-Newton."""

import itertools

import numpy as np
import pytest
import scipy.optimize
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.updating._dynamic_residual import _Residual
from tests.helpers import EXACT_SHEAR, shear_building, shear_data


def test_problem_2_recovers_the_exact_springs(tam):
    """The issue's target: test DOFs 2, 5, 6, 7, 8, exact modes 1 and 2, exact springs to 1e-8 relative."""
    data = tam.exact_modes(2)
    res = cu.update(tam.model, data, method="dynamic-residual")
    np.testing.assert_allclose(res.theta, tam.exact_theta, rtol=1e-8)
    assert res.method == "dynamic-residual" and res.status == "optimal" and res.converged
    assert res.system is None and res.relative_residual is None
    assert res.residual_norm < 1e-8
    np.testing.assert_allclose(res.s, res.theta - tam.model.nominal)
    np.testing.assert_allclose(res.stiffness.toarray(), tam.exact_model.stiffness().toarray(), rtol=1e-8, atol=1e-8)
    # the history: one record per step, the residual falls, the last change is below tol
    norms = [record.residual_norm for record in res.history]
    assert len(res.history) == res.details["iterations"] <= 10
    assert all(b <= a for a, b in itertools.pairwise(norms))
    assert res.history[-1].relative_change <= 1e-10
    # the fitted unmeasured components are the exact modes'
    np.testing.assert_allclose(
        res.details["expanded"].shapes, cu.normal_modes(tam.exact_model, n_modes=2).shapes, atol=1e-8
    )
    assert res.details["identifiability"].identifiable
    # the same through cvxupdate.methods
    np.testing.assert_array_equal(cu.methods.dynamic_residual(tam.model, data).theta, res.theta)


def test_shear_building_identified_where_guyan_is_not():
    """Springs in series between measured floors: Guyan's L is rank 3; the dynamic residual finds all six."""
    model, data = shear_building(), shear_data(2)
    with pytest.raises(cu.IdentifiabilityError, match=r"\['k3', 'k4'\]"):
        cu.update(model, data, reduction="guyan")
    res = cu.update(model, data, method="dynamic-residual")
    np.testing.assert_allclose(res.theta, EXACT_SHEAR, rtol=1e-8)


def test_all_dofs_measured_is_the_submatrix_method(kabe):
    """With nothing unmeasured the residual is linear in theta: one Gauss-Newton step is the stacked least squares."""
    data = kabe.simulated
    res = cu.update(kabe.model, data, method="dynamic-residual")
    direct = cu.update(kabe.model, data, method="lstsq")
    np.testing.assert_allclose(res.theta, direct.theta, rtol=1e-9)
    np.testing.assert_allclose(res.residual_norm, direct.residual_norm, rtol=1e-9)
    assert len(res.history) <= 2


def test_noisy_data_reach_the_joint_least_squares_minimum(tam):
    """Variable projection minimizes the same function as the joint problem over theta and the unmeasured parts."""
    data = tam.exact_modes(3)
    rng = np.random.default_rng(1)
    noisy = cu.ModalData(data.shapes * (1 + 0.02 * rng.standard_normal(data.shapes.shape)), data.eigenvalues, data.dofs)
    res = cu.update(tam.model, noisy, method="dynamic-residual")
    assert res.converged and res.residual_norm > 1e-3
    a, n, p = noisy.dofs, 8, 6
    d = np.setdiff1d(np.arange(n), a)

    def joint(x):
        theta, unknown = x[:p], x[p:].reshape(d.size, noisy.n_modes, order="F")
        stiffness = tam.model.stiffness(theta).toarray()
        out = []
        for i, lam in enumerate(noisy.eigenvalues):
            psi = np.zeros(n)
            psi[a], psi[d] = noisy.shapes[:, i], unknown[:, i]
            out.append((stiffness - lam * tam.model.mass.toarray()) @ psi)
        return np.concatenate(out)

    start = np.concatenate([res.theta * 1.05, res.details["expanded"].shapes[d].ravel(order="F") * 0.95])
    reference = scipy.optimize.least_squares(joint, start, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    np.testing.assert_allclose(res.theta, reference.x[:p], rtol=1e-7)
    np.testing.assert_allclose(res.residual_norm, np.linalg.norm(reference.fun), rtol=1e-9)


def test_bounds_are_enforced_with_first_order_optimality(tam):
    data = tam.exact_modes(2)
    upper = [45.0, 100.0, 100.0, 100.0, 100.0, 100.0]  # exact k1 = 50 is outside
    res = cu.update(tam.model, data, method="dynamic-residual", bounds=(0, upper))
    assert res.converged and res.theta[0] == 45.0 and res.active_bounds.tolist() == [1, 0, 0, 0, 0, 0]
    residual = _Residual(tam.model, data)
    errors, jacobian, _ = residual.evaluate(res.theta)
    gradient = jacobian.T @ errors
    scale = np.linalg.norm(jacobian, axis=0) * np.linalg.norm(errors)
    assert np.all(np.abs(gradient[1:]) <= 1e-7 * scale[1:])  # free groups: stationary
    assert gradient[0] < 0  # the residual would fall if k1 could rise above its bound
    loose = cu.update(tam.model, data, method="dynamic-residual", bounds=(0, 1e3))
    np.testing.assert_allclose(loose.theta, tam.exact_theta, rtol=1e-8)
    assert not loose.active_bounds.any()


def test_sparse_model_with_many_unmeasured_dofs():
    """A 4,000-DOF chain with 8 groups measured at 16 DOFs: sparse factorizations only, exact parameters back."""
    n, groups = 4000, 8
    names = [f"s{j}" for j in range(groups)]
    springs = [cu.Spring(names[0], 0)] + [cu.Spring(names[i * groups // n], i - 1, i) for i in range(1, n)]
    model = cu.assemble(springs, masses=np.linspace(1.0, 2.0, n), nominal=dict.fromkeys(names, 1e4))
    assert sp.issparse(model.stiffness())
    exact = np.linspace(0.8, 1.2, groups) * 1e4
    dofs = np.linspace(0, n - 1, 16).astype(int)
    data = cu.normal_modes(model.with_nominal(exact), n_modes=2).at_dofs(dofs)
    res = cu.update(model, data, method="dynamic-residual")
    np.testing.assert_allclose(res.theta, exact, rtol=1e-8)


def test_stopping_and_bad_options(tam):
    data = tam.exact_modes(2)
    short = cu.update(tam.model, data, method="dynamic-residual", max_iter=1)
    assert short.status == "max_iter" and short.converged is False and len(short.history) == 1
    assert "did not settle" in short.warnings[0]
    with pytest.raises(cu.SolverError, match="iterate=True rebuilds a reduction"):
        cu.update(tam.model, data, method="dynamic-residual", iterate=True)
    with pytest.raises(cu.SolverError, match="solver_options are for method='cvxpy'"):
        cu.update(tam.model, data, method="dynamic-residual", solver_options={"max_iter": 5})
    with pytest.raises(cu.SolverError, match="tol must be a positive number"):
        cu.update(tam.model, data, method="dynamic-residual", tol=0.0)
    with pytest.raises(cu.SolverError, match="max_iter must be a positive integer"):
        cu.update(tam.model, data, method="dynamic-residual", max_iter=2.5)
    with pytest.raises(cu.BoundsError):
        cu.update(tam.model, data, method="dynamic-residual", bounds=(10, 5))
    with pytest.raises(cu.DataError, match="ModalData"):
        cu.methods.dynamic_residual(tam.model, data.shapes)
    with pytest.raises(cu.SolverError, match="dynamic-residual"):
        cu.update(tam.model, data, method="dynamic")


def test_bounds_keep_a_far_start_out_of_an_unphysical_local_minimum(tam):
    """The problem is not convex: from a far start the unbounded iteration settles at negative springs."""
    far = tam.model.with_nominal([5.0, 100.0, 5.0, 5.0, 100.0, 100.0])
    data = tam.exact_modes(2)
    free = cu.update(far, data, method="dynamic-residual", max_iter=200)
    assert free.converged and free.theta.min() < 0 and free.residual_norm > 1.0
    # no start reaches the exact values, and the result says so
    assert [record.start for record in free.details["starts"]] == ["nominal", "irs", "serep"]
    assert any("different stationary points" in note for note in free.warnings), free.warnings
    bounded = cu.update(far, data, method="dynamic-residual", bounds=(0.1, None))
    np.testing.assert_allclose(bounded.theta, tam.exact_theta, rtol=1e-8)


def test_measured_modes_are_checked_as_on_the_stacked_path(tam):
    modes = tam.exact_modes(3)
    twice = cu.ModalData(
        np.column_stack([modes.shapes, modes.shapes[:, 1]]), [*modes.eigenvalues, modes.eigenvalues[1]], modes.dofs
    )
    with pytest.raises(cu.DataError, match="modes 1 and 3 are nearly collinear"):
        cu.update(tam.model, twice, method="dynamic-residual")
    in_hz = cu.ModalData.from_omega(modes.shapes, modes.omega / (2 * np.pi), modes.dofs)  # Hz taken for rad/s
    res = cu.update(tam.model, in_hz, method="dynamic-residual", max_iter=3)
    assert any("eigenvalues" in note and "Rayleigh" in note for note in res.warnings), res.warnings


def one_bay_truss():
    """The 4-DOF one-group structure hypothesis found (one braced bay): nominal 1, exact 2, measured at DOFs 0, 1."""
    c = np.sqrt(2) / 4
    unit = np.array([[1 + c, -c, 0, 0], [-c, 1 + c, 0, -1], [0, 0, 1 + c, c], [0, -1, c, 1 + c]])
    model = cu.ParameterizedModel(np.diag([0.5, 1.0, 1.0, 1.0]), [unit], [1.0])
    return model, cu.normal_modes(model.with_nominal([2.0]), n_modes=2).at_dofs([0, 1])


def test_a_local_minimum_from_the_nominal_start_is_left_for_a_stacked_system_start():
    """Non-convex: from theta0 = 1 Gauss-Newton settles at a genuine local minimum; the SEREP start reaches 2."""
    model, data = one_bay_truss()
    residual = _Residual(model, data)
    norm = {t: np.linalg.norm(residual.evaluate(np.array([t]))[0]) for t in np.linspace(1.0, 2.0, 41)}
    once = cu.methods.dynamic_residual(model, data, bounds=(0.01, None), starts=("nominal",))
    assert once.converged and len(once.details["starts"]) == 1
    np.testing.assert_allclose(once.theta, [1.17931261], rtol=1e-7)
    errors, jacobian, _ = residual.evaluate(once.theta)
    assert abs(jacobian[:, 0] @ errors) <= 1e-8 * np.linalg.norm(jacobian) * np.linalg.norm(errors)  # stationary
    assert 0.22 < once.residual_norm <= min(v for t, v in norm.items() if t <= 1.5)  # the lowest on [1, 1.5] ...
    assert max(v for t, v in norm.items() if 1.2 < t < 1.9) > 0.3  # ... behind a ridge from the zero at 2
    assert norm[2.0] < 1e-12
    res = cu.update(model, data, method="dynamic-residual", bounds=(0.01, None))
    np.testing.assert_allclose(res.theta, [2.0], rtol=1e-8)
    assert res.converged and res.residual_norm < 1e-12 and res.warnings == ()
    starts = res.details["starts"]
    assert [record.start for record in starts] == ["nominal", "irs", "serep"]
    np.testing.assert_allclose(starts[0].theta, once.theta)
    assert starts[-1].residual_norm == res.residual_norm and "serep" in res.message
    with pytest.raises(cu.SolverError, match="starts must be 'nominal' followed by"):
        cu.methods.dynamic_residual(model, data, starts=("irs",))


@pytest.mark.parametrize("option", [{"reduction": "serep"}, {"assembly": "adjoint"}, {"backend": "superlu"}])
def test_options_the_dynamic_residual_does_not_use_are_refused(tam, option):
    with pytest.raises(cu.SolverError, match="method='dynamic-residual' builds no TAM"):
        cu.update(tam.model, tam.exact_modes(2), method="dynamic-residual", **option)


def _spring_chain() -> cu.ParameterizedModel:
    """Issue 18, class 14: three unit springs in a chain (ground-0-1-2), unit masses."""
    from cvxupdate.elements import Spring, assemble

    springs = [Spring("k1", 0), Spring("k2", 0, 1), Spring("k3", 1, 2)]
    return assemble(springs, np.ones(3), {"k1": 1.0, "k2": 1.0, "k3": 1.0})


def test_a_diverging_start_is_never_reported_optimal():
    """Issue 18, class 14: the SEREP start ran k3 to -5.2e29 and that run was returned as optimal and converged."""
    data = cu.ModalData([[1, 1], [0.5, -0.3]], [100.0, 250.0], dofs=[0, 1])
    res = cu.update(_spring_chain(), data, method="dynamic-residual")
    assert np.all(np.abs(res.theta) < 1e6), res.theta  # the run that won is not the runaway
    starts = {record.start: record for record in res.details["starts"]}
    assert starts["serep"].status == "diverged" and "k3 ran to" in starts["serep"].note
    assert any("diverged" in warning and "no minimum" in warning for warning in res.warnings)


def test_every_start_diverging_raises(monkeypatch):
    """Issue 18, class 14: with no start left that did not run away, a SolverError, not an optimal result."""
    import cvxupdate.updating._dynamic_residual as module

    data = cu.ModalData([[1, 1], [0.5, -0.3]], [100.0, 250.0], dofs=[0, 1])
    monkeypatch.setattr(module, "DIVERGED_FACTOR", 10.0)  # the nominal start's end (117, 64, 58) counts too
    with pytest.raises(cu.SolverError, match="diverged from every start"):
        cu.update(_spring_chain(), data, method="dynamic-residual")


def test_a_start_whose_normal_equations_fail_is_skipped(monkeypatch):
    """Issue 18, class 15: a start's SolverError (normal equations refused) is skipped, as documented."""
    import cvxupdate.updating._dynamic_residual as module

    estimate = module._stacked_estimate

    def refuse_irs(model, data, reduction):
        if reduction == "irs":
            raise cu.SolverError("cond(L^T L) = 1e+17 is too large for the normal equations; use method='lstsq'")
        return estimate(model, data, reduction)

    monkeypatch.setattr(module, "_stacked_estimate", refuse_irs)
    model, data = one_bay_truss()  # the nominal start ends at a local minimum, so the later starts run
    res = cu.update(model, data, method="dynamic-residual", bounds=(0.01, None))
    np.testing.assert_allclose(res.theta, [2.0], rtol=1e-8)
    irs = res.details["starts"][1]
    assert irs.start == "irs" and irs.theta0 is None and "normal equations" in irs.note


def test_the_unit_warning_is_judged_at_the_fitted_shapes(tam):
    """Issue 18, class 15: correct (rad/s)^2 data draw no unit warning; the same in Hz^2 are named as such."""
    data = tam.exact_modes(2)
    assert not [w for w in cu.methods.dynamic_residual(tam.model, data).warnings if "unit" in w or "look" in w]
    hz = cu.ModalData(data.shapes, data.eigenvalues / (4 * np.pi**2), dofs=data.dofs)
    warnings = cu.methods.dynamic_residual(tam.model, hz).warnings
    assert any("Hz squared" in w and "from_hz" in w for w in warnings), warnings
