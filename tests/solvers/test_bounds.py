"""Bounds helpers (cu.bounds.relative / physical), sign constraints, infeasible constraint sets."""

import numpy as np
import pytest

import cvxupdate as cu


def test_bounds_module_is_public():
    assert cu.bounds.relative(0.5) == cu.bounds.RelativeBounds(0.5, 0.5)
    assert cu.resolve_bounds is cu.bounds.resolve_bounds


def test_relative_bounds_around_nominal(kabe):
    theta0 = kabe.model.nominal
    lower, upper = cu.resolve_bounds(cu.bounds.relative(0.5), theta0)
    np.testing.assert_allclose(lower, 0.5 * theta0)
    np.testing.assert_allclose(upper, 1.5 * theta0)
    lower, upper = cu.resolve_bounds(cu.bounds.relative(below=0.1), theta0)
    np.testing.assert_allclose(lower, 0.9 * theta0)
    assert np.all(np.isinf(upper))


def test_relative_bounds_are_honoured_and_reported(kabe):
    data = kabe.simulated.select([0])
    res = cu.update(kabe.model, data, method="cvxpy", bounds=cu.bounds.relative(0.5))
    theta0 = kabe.model.nominal
    assert np.all(res.theta >= 0.5 * theta0) and np.all(res.theta <= 1.5 * theta0)
    unbounded = cu.update(kabe.model, data)
    outside = (unbounded.theta < 0.5 * theta0) | (unbounded.theta > 1.5 * theta0)
    assert outside.any()
    assert np.all(res.active_bounds[outside] != 0)  # every group the free fit pushes out ends on a bound
    on_lower = res.active_bounds == -1
    np.testing.assert_array_equal(res.theta[on_lower], 0.5 * theta0[on_lower])


def test_physical_bounds(kabe):
    data = kabe.simulated.select([0])
    res = cu.update(kabe.model, data, method="cvxpy", bounds=cu.bounds.physical())
    reference = cu.update(kabe.model, data, method="cvxpy", bounds=(0, None))
    np.testing.assert_allclose(res.theta, reference.theta, rtol=1e-9, atol=1e-9)
    res = cu.update(kabe.model, data, method="cvxpy", bounds=cu.bounds.physical(0.1))
    assert np.all(res.theta >= 0.1 * kabe.model.nominal)
    assert res.active_bounds[5] == -1 and res.theta[5] == pytest.approx(0.4)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), "half", True])
def test_bad_relative_fraction(bad):
    with pytest.raises(cu.BoundsError):
        cu.bounds.relative(bad)


@pytest.mark.parametrize("bad", [-0.1, 1.5, None])
def test_bad_physical_minimum(bad):
    with pytest.raises(cu.BoundsError):
        cu.bounds.physical(bad)


def test_relative_needs_a_fraction():
    with pytest.raises(cu.BoundsError, match="fraction"):
        cu.bounds.relative()


def test_relative_bounds_only_with_cvxpy(kabe):
    with pytest.raises(cu.BoundsError, match="cvxpy"):
        cu.update(kabe.model, kabe.simulated, bounds=cu.bounds.relative(0.5))


def test_sign_constraints(kabe):
    data = kabe.simulated.select([0])
    down = cu.update(kabe.model, data, method="cvxpy", sign="nonpositive")
    up = cu.update(kabe.model, data, method="cvxpy", sign="nonnegative")
    assert np.all(down.s <= 0) and np.all(up.s >= 0)
    assert np.any(down.active_bounds == 1) and np.any(up.active_bounds == -1)


def test_sign_conflicting_with_bounds_names_the_groups(kabe):
    lower = np.array(kabe.model.nominal)
    lower[[1, 4]] *= 1.2  # k2 and k5 must grow, but the sign says shrink
    with pytest.raises(cu.BoundsError, match=r"k2: lower 12 .*k5: lower 2\.4") as info:
        cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(lower, None), sign="nonpositive")
    assert "k1" not in str(info.value)


def test_unknown_sign(kabe):
    with pytest.raises(cu.BoundsError, match="sign"):
        cu.update(kabe.model, kabe.simulated, method="cvxpy", sign="negative")


def test_sign_needs_cvxpy(kabe):
    with pytest.raises(cu.BoundsError, match="cvxpy"):
        cu.update(kabe.model, kabe.simulated, sign="nonpositive")


def test_crossed_bounds_name_the_groups(kabe):
    with pytest.raises(cu.BoundsError, match="k3: lower 500 > upper 400"):
        cu.update(
            kabe.model, kabe.simulated, method="cvxpy", bounds=([0, 0, 500, 0, 0, 0], [9e9, 9e9, 400, 9e9, 9e9, 9e9])
        )


@pytest.mark.parametrize("units", [1e-8, 1.0, 1e4, 1e8])
def test_bounded_cvxpy_solution_does_not_depend_on_the_units_of_the_data(kabe, units):
    # Clarabel's tolerances are partly absolute: on a system whose ||r|| is tiny (as on large models) a
    # solve in the data's own units stopped anywhere in a flat valley, and with a large ||r|| (stiffness
    # in N/m) feasible bounds were called infeasible. The bounded solution must be the one BVLS finds,
    # in any units.
    import dataclasses

    import scipy.optimize

    system = cu.build_system(kabe.model, kabe.simulated.select([0, 1]))
    scaled = dataclasses.replace(system, matrix=system.matrix * units, rhs=system.rhs * units)
    lower = np.zeros(kabe.model.n_groups)
    upper = 0.8 * np.asarray(kabe.model.nominal)
    result = cu.solve(scaled, "cvxpy", bounds=(lower, upper))
    theta0 = np.asarray(kabe.model.nominal)  # L s = r is posed for the change s = theta - theta0
    shifted = (lower - theta0, upper - theta0)
    change = scipy.optimize.lsq_linear(system.matrix, system.rhs, bounds=shifted, method="bvls")
    reference = theta0 + change.x
    np.testing.assert_allclose(result.theta, reference, rtol=1e-6, atol=1e-6 * np.abs(reference).max())
    assert np.any(result.active_bounds != 0)
