"""The three solve paths: exactness, agreement, and bounds."""

import numpy as np
import pytest
from scipy.optimize import lsq_linear

import cvxupdate as cu
from cvxupdate._defaults import CLARABEL_TOLERANCES
from cvxupdate.solvers import _convex as convex
from cvxupdate.solvers._convex import solve_problem


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
@pytest.mark.parametrize("n_modes", [1, 2, 3])
def test_exact_modes_give_exact_theta(kabe, method, n_modes):
    res = cu.update(kabe.model, kabe.exact_modes(n_modes), method=method)
    np.testing.assert_allclose(res.theta, kabe.exact_theta, rtol=1e-9, atol=0)
    assert res.status == "optimal"
    assert res.method == method
    assert res.residual_norm < 1e-6 * np.linalg.norm(res.system.rhs)


@pytest.mark.parametrize("label", [("simulated", 1), ("simulated", 2), ("orthogonalized", 1)])
def test_cvxpy_unbounded_equals_normal_equations(kabe, label):
    data = getattr(kabe, label[0]).select(list(range(label[1])))
    normal = cu.update(kabe.model, data, method="normal")
    convex = cu.update(kabe.model, data, method="cvxpy")
    lstsq = cu.update(kabe.model, data, method="lstsq")
    np.testing.assert_allclose(convex.theta, normal.theta, rtol=1e-6)
    np.testing.assert_allclose(lstsq.theta, normal.theta, rtol=1e-9)
    assert convex.residual_norm == pytest.approx(normal.residual_norm, rel=1e-6)


def test_cvxpy_inactive_bounds_change_nothing(kabe):
    data = kabe.simulated.select([0, 1])  # every theta > 1.5 without bounds
    normal = cu.update(kabe.model, data)
    bounded = cu.update(kabe.model, data, method="cvxpy", bounds=(0.0, [5000.0] * 6))
    np.testing.assert_allclose(bounded.theta, normal.theta, rtol=1e-6)
    assert not bounded.active_bounds.any()


def test_bounded_one_mode_fit_matches_lsq_linear(kabe):
    """The paper's k6 = -2.5 case: with theta >= 0, k6 ends on its bound."""
    data = kabe.simulated.select([0])
    res = cu.update(kabe.model, data, method="cvxpy", bounds=(0, None))
    assert res.theta[5] == 0.0
    assert res.active_bounds.tolist() == [0, 0, 0, 0, 0, -1]
    assert np.all(res.theta >= 0)
    system = cu.build_system(kabe.model, data)
    theta0 = kabe.model.nominal
    reference = lsq_linear(system.matrix, system.rhs, bounds=(-theta0, np.inf), method="bvls", tol=1e-14)
    np.testing.assert_allclose(res.theta, theta0 + reference.x, rtol=1e-6, atol=1e-9)
    unbounded = cu.update(kabe.model, data)
    assert res.residual_norm >= unbounded.residual_norm


def test_bounds_as_arrays_and_upper_side(kabe):
    data = kabe.simulated.select([0])
    upper = np.array([np.inf, np.inf, 900.0, np.inf, np.inf, np.inf])
    res = cu.update(kabe.model, data, method="cvxpy", bounds=(None, upper))
    assert res.theta[2] == 900.0 and res.active_bounds[2] == 1
    system = res.system
    reference = lsq_linear(system.matrix, system.rhs, bounds=(-np.inf, upper - kabe.model.nominal), tol=1e-14)
    np.testing.assert_allclose(res.theta, kabe.model.nominal + reference.x, rtol=1e-6)


def test_equal_bounds_fix_a_group(kabe):
    data = kabe.simulated.select([0, 1])
    lower = np.full(6, -np.inf)
    upper = np.full(6, np.inf)
    lower[1] = upper[1] = 10.0
    res = cu.update(kabe.model, data, method="cvxpy", bounds=(lower, upper))
    assert res.theta[1] == 10.0


def test_result_model_is_the_updated_model(kabe):
    res = cu.update(kabe.model, kabe.simulated.select([0, 1]))
    np.testing.assert_array_equal(res.model.nominal, res.theta)
    assert (abs(res.model.stiffness() - res.stiffness)).max() == 0
    np.testing.assert_allclose(res.s, res.theta - kabe.model.nominal)
    assert res.model.names == kabe.model.names
    with pytest.raises(ValueError):
        res.theta[0] = 1.0  # read-only


def test_updated_model_reproduces_exact_modes(kabe):
    res = cu.update(kabe.model, kabe.exact_modes(1))
    modes = cu.normal_modes(res.model)
    np.testing.assert_allclose(modes.eigenvalues, cu.normal_modes(kabe.exact_model).eigenvalues, rtol=1e-9)


def test_solve_stage_by_stage_equals_update(kabe):
    data = kabe.orthogonalized.select([0, 1])
    system = cu.build_system(kabe.model, data)
    assert system.matrix.shape == (16, 6)
    assert system.rows[:3].tolist() == [[0, 0], [1, 0], [2, 0]]
    assert system.rows[8].tolist() == [0, 1]
    res = cu.solve(system, "lstsq")
    np.testing.assert_allclose(res.theta, cu.update(kabe.model, data, method="lstsq").theta)
    assert system.condition_number() > 1


def test_system_follows_equations_15_16(kabe):
    """L_j = K_j Phi_m and R = M Phi_m Lambda - K_a Phi_m, column by column (Eq. 15-20)."""
    data = kabe.simulated.select([0, 1])
    system = cu.build_system(kabe.model, data)
    phi = data.shapes
    for j, group in enumerate(kabe.model.groups):
        np.testing.assert_allclose(system.matrix[:, j], (group @ phi).ravel(order="F"))
    expected = (kabe.model.mass @ phi * data.eigenvalues - kabe.model.stiffness() @ phi).ravel(order="F")
    np.testing.assert_allclose(system.rhs, expected)


def test_cvxpy_message_and_solver_options(kabe):
    data = kabe.simulated.select([0])
    res = cu.update(kabe.model, data, method="cvxpy", bounds=(0, None), solver_options={"max_iter": 200})
    assert "CLARABEL" in res.message and "optimal" in res.message
    # The options reach Clarabel: one iteration cannot solve it, and that is an error, not a result.
    with pytest.raises(cu.SolverError, match="status 'user_limit'"):
        cu.update(kabe.model, data, method="cvxpy", bounds=(0, None), solver_options={"max_iter": 1})
    with pytest.raises(cu.OptionError, match=r"solver_options\['tol_feas'\] must be a number"):
        cu.update(kabe.model, data, method="cvxpy", solver_options={"tol_feas": "tight"})
    with pytest.raises(cu.OptionError, match="rejected solver_options"):  # a value only Clarabel can judge
        cu.update(kabe.model, data, method="cvxpy", solver_options={"direct_solve_method": "bogus"})
    with pytest.raises(cu.SolverError, match="mapping"):
        cu.update(kabe.model, data, method="cvxpy", solver_options=["max_iter", 3])
    with pytest.raises(cu.SolverError, match="for method='cvxpy'"):
        cu.update(kabe.model, data, method="normal", solver_options={"max_iter": 3})
    lower_case = cu.update(kabe.model, data, method="cvxpy", bounds=(0, None), solver_options={"solver": "clarabel"})
    np.testing.assert_array_equal(lower_case.theta, res.theta)


def test_cvxpy_repeated_solves_reuse_compiled_problem(kabe):
    from cvxupdate.solvers._convex import _least_squares_program

    first = cu.update(kabe.model, kabe.simulated.select([0]), method="cvxpy", bounds=(0, None))
    hits = _least_squares_program.cache_info().hits
    other = cu.update(kabe.model, kabe.orthogonalized.select([0]), method="cvxpy", bounds=(0, None))
    again = cu.update(kabe.model, kabe.simulated.select([0]), method="cvxpy", bounds=(0, None))
    assert _least_squares_program.cache_info().hits == hits + 2
    np.testing.assert_array_equal(first.theta, again.theta)
    assert not np.allclose(first.theta, other.theta)


def test_normal_equations_refuse_ill_conditioned_systems(kabe):
    """A 7th group almost equal to k1: lstsq and cvxpy still solve it, Eq. (22) must not pretend to."""
    perturbation = np.zeros((8, 8))
    perturbation[1, 1] = 1e-7
    groups = [*kabe.model.groups, kabe.model.groups[0] + perturbation]
    model = cu.ParameterizedModel(kabe.model.mass, groups, [*kabe.model.nominal, 0.0])
    data = kabe.exact_modes(3)
    system = cu.build_system(model, data)
    assert system.condition_number() > 1e6
    with pytest.raises(cu.SolverError, match="use method='lstsq'"):
        cu.solve(system, "normal")
    lstsq = cu.solve(system, "lstsq")
    assert lstsq.residual_norm < 1e-6 * np.linalg.norm(system.rhs)


def test_bound_snapping_is_relative_to_the_data_not_to_theta0():
    """A group with a huge nominal value is not snapped to a bound it is visibly away from."""
    model = cu.ParameterizedModel(np.eye(2), [np.diag([1.0, 0.0]), np.diag([0.0, 1.0])], [1e6, 5.0])
    data = cu.ModalData(np.eye(2), [0.1, 7.0])  # exact: theta = (0.1, 7.0)
    res = cu.update(model, data, method="cvxpy", bounds=(0.0, None))
    # The change of group 0 is -1e6, so 1e-6 of its 0.1 is 1e-13 of the step the solver takes.
    np.testing.assert_allclose(res.theta, [0.1, 7.0], rtol=1e-6)
    assert res.active_bounds.tolist() == [0, 0]


def test_a_failed_solve_is_retried_with_looser_tolerances_and_says_so(kabe, monkeypatch):
    """Issue 18, class 16: Clarabel failing at the tight defaults is solved again with looser ones."""
    calls = []

    def fail_at_the_defaults(problem, **options):
        calls.append(options.get("tol_gap_abs"))
        if options.get("tol_gap_abs") == CLARABEL_TOLERANCES["tol_gap_abs"]:
            raise cu.SolverError("cvxpy could not solve the problem with CLARABEL: Solver 'CLARABEL' failed.")
        return solve_problem(problem, **options)

    monkeypatch.setattr(convex, "solve_problem", fail_at_the_defaults)
    res = cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(0, None))
    assert calls == [CLARABEL_TOLERANCES["tol_gap_abs"], None]  # then Clarabel's own tolerances
    assert "the default tolerances tol_feas=1e-11" in res.message and "could not be met" in res.message
    assert "run again with the solver's default tolerances" in res.message
    np.testing.assert_allclose(res.theta, cu.update(kabe.model, kabe.simulated).theta, rtol=1e-6)


def test_a_solve_that_fails_at_every_tolerance_advises_only_what_can_help(kabe, monkeypatch):
    def always_fail(problem, **options):
        raise cu.SolverError("cvxpy could not solve the problem with CLARABEL: Solver 'CLARABEL' failed.")

    monkeypatch.setattr(convex, "solve_problem", always_fail)
    with pytest.raises(cu.SolverError, match="tolerances tol_feas=1e-06") as caught:
        cu.update(kabe.model, kabe.simulated, method="cvxpy")
    assert "max_iter" not in str(caught.value)  # no iteration limit was reached: raising it would not help
    monkeypatch.undo()
    with pytest.raises(cu.SolverError, match="raise max_iter") as caught:  # here it was
        cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(0, None), solver_options={"max_iter": 1})
    assert "time_limit" not in str(caught.value)
    with pytest.raises(cu.SolverError, match="raise time_limit") as caught:
        cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(0, None), solver_options={"time_limit": 0.0})
    assert "max_iter" not in str(caught.value)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"tol_feas": -1.0}, r"\['tol_feas'\] must be a finite number > 0"),
        ({"tol_gap_abs": float("nan")}, r"\['tol_gap_abs'\] must be a finite number > 0"),
        ({"max_iter": -1}, r"\['max_iter'\] must be an integer in \[0, 4294967295\]"),
        ({"max_iter": 10**400}, r"got 1000.*\(401 characters\)"),
        ({"max_iter": 2.5}, r"\['max_iter'\] must be an integer"),
        ({"verbose": "yes"}, r"\['verbose'\] must be True or False"),
        ({"max_step_fraction": 2.0}, r"must be in \(0, 1\]"),
        ({"tol_fesa": 1e-6}, r"'tol_fesa' is not a setting of Clarabel \(did you mean 'tol_feas'\?\)"),
        ({"method": "bogus"}, r"\['method'\] would change how cvxpy poses the problem"),
        ({"gp": True}, r"\['gp'\] would change"),
        ({1: 2}, "keys must be strings"),
        ({"solver": 3}, "not an installed cvxpy solver"),
    ],
)
def test_solver_options_are_checked_before_the_solver(kabe, options, match):
    """Issue 18 (class 1's rule for every option value; class 8's KeyError/DGPError, OverflowError, silent NaN)."""
    with pytest.raises(cu.OptionError, match=match):
        cu.update(kabe.model, kabe.simulated, method="cvxpy", solver_options=options)
