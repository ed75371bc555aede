"""The option model: every keyword of solve/update is checked once, by one rule, into one object."""

import inspect

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.solvers._solve import SOLVE_DEFAULTS, SOLVE_KEYWORDS, solve_options, solve_parameters
from cvxupdate.updating._options import UpdateOptions, read_update_options
from cvxupdate.updating._update import UPDATE_DEFAULTS, UPDATE_KEYWORDS


@pytest.fixture(scope="module")
def system():
    kabe = cu.problems.kabe_8dof()
    return cu.build_system(kabe.model, kabe.simulated.select([0]))


def test_the_keyword_lists_are_the_public_signatures():
    update = inspect.signature(cu.update).parameters
    solve = inspect.signature(cu.solve).parameters
    assert UPDATE_KEYWORDS == tuple(name for name in update if update[name].kind is inspect.Parameter.KEYWORD_ONLY)
    assert SOLVE_KEYWORDS == tuple(name for name in solve if solve[name].kind is inspect.Parameter.KEYWORD_ONLY)
    assert set(SOLVE_KEYWORDS) < set(UPDATE_KEYWORDS)
    assert all(UPDATE_DEFAULTS[name] == SOLVE_DEFAULTS[name] for name in SOLVE_KEYWORDS)
    assert cu.io.update_options() == UPDATE_KEYWORDS


def test_options_are_read_once_into_frozen_objects(system):
    options = read_update_options(
        {**UPDATE_DEFAULTS, "method": "cvxpy", "bounds": (0, None), "psd": True}, UPDATE_DEFAULTS, system.model
    )
    assert isinstance(options, UpdateOptions) and options.solve is not None
    assert options.solve.method == "cvxpy" and options.solve.psd == 0.0
    with pytest.raises(AttributeError):
        options.solve.method = "normal"  # type: ignore[misc]
    dynamic = read_update_options({**UPDATE_DEFAULTS, "method": "dynamic_residual"}, UPDATE_DEFAULTS)
    assert dynamic.method == "dynamic-residual" and dynamic.solve is None


def test_a_bad_option_is_an_option_error_which_is_a_solver_error(system):
    assert issubclass(cu.OptionError, cu.SolverError) and "OptionError" in cu.__all__
    for keywords in ({"psd": -1.0}, {"lam": 0.5}, {"regularization": "ridge"}, {"solver_options": 3}):
        with pytest.raises(cu.OptionError):
            cu.solve(system, "cvxpy", **keywords)
    with pytest.raises(cu.OptionError, match="unknown method 'qr'"):
        cu.update(cu.problems.kabe_8dof().model, cu.problems.kabe_8dof().simulated.select([0]), method="qr")
    with pytest.raises(cu.OptionError, match="unknown options"):
        solve_options("normal", {"lamda": 1.0})


def test_a_solver_that_fails_is_a_solver_error_not_an_option_error(system):
    # One iteration cannot solve the bounded fit: the solver ran and failed.
    with pytest.raises(cu.SolverError, match="user_limit") as caught:
        cu.solve(system, "cvxpy", bounds=(0, None), solver_options={"max_iter": 1})
    assert not isinstance(caught.value, cu.OptionError)


def test_bounds_are_checked_before_the_other_options(system):
    # As in 0.1: malformed bounds are reported first, whatever else is wrong.
    with pytest.raises(cu.BoundsError):
        cu.solve(system, "normal", bounds=(0, None), psd=True)
    with pytest.raises(cu.BoundsError):
        cu.solve(system, "cvxpy", bounds="x", weights="nope")


def test_solve_parameters_takes_checked_options_or_keywords_not_both(system):
    options = solve_options("lstsq", {})
    theta = solve_parameters(system, options=options).theta
    np.testing.assert_array_equal(theta, cu.solve(system, "lstsq").theta)
    with pytest.raises(cu.OptionError, match="not both"):
        solve_parameters(system, options=options, lam=1.0)
    with pytest.raises(cu.OptionError, match="disagrees"):
        solve_parameters(system, "normal", options=options)
