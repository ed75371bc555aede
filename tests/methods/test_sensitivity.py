"""Iterative sensitivity updating (Levenberg-Marquardt on eigenvalue and shape residuals)."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import BoundsError, DataError, IdentifiabilityError
from cvxupdate.methods._sensitivity import _Problem
from cvxupdate.modal import _normal_modes


def test_converges_on_problem_1_from_the_analytical_model_with_exact_modes(kabe):
    res = cu.methods.sensitivity(kabe.model, kabe.exact_modes(2))
    assert res.converged and res.status == "optimal"
    assert np.allclose(res.theta, kabe.exact_theta, rtol=1e-7)
    norms = [step.residual_norm for step in res.history]
    assert np.all(np.diff(norms) < 0)
    assert res.residual_norm < 1e-9
    assert res.details["n_eigensolutions"] >= len(res.history) + 1
    assert res.details["pairs"].tolist() == [0, 1]
    assert res.method == "sensitivity" and res.active_bounds.tolist() == [0] * 6


def test_eigenvalues_alone_need_as_many_modes_as_groups(kabe):
    res = cu.methods.sensitivity(kabe.model, kabe.exact_modes(8), shapes=False)
    assert res.converged and np.allclose(res.theta, kabe.exact_theta, rtol=1e-7)
    with pytest.raises(IdentifiabilityError, match="cannot determine"):
        cu.methods.sensitivity(kabe.model, kabe.exact_modes(2), shapes=False)


def test_bounds_are_kept_and_three_modes_converge(kabe):
    data = kabe.exact_modes(3)
    free = cu.methods.sensitivity(kabe.model, data)
    # without the trust region (issue 16) the unbounded run stopped at a local minimum with k2 <= 0
    assert free.converged and np.allclose(free.theta, kabe.exact_theta, rtol=1e-6)
    bounded = cu.methods.sensitivity(kabe.model, data, bounds=(0, None))
    assert bounded.converged and np.allclose(bounded.theta, kabe.exact_theta, rtol=1e-6)
    upper = cu.methods.sensitivity(kabe.model, kabe.simulated.select([0]), bounds=(0, 1200.0), max_iter=10)
    assert np.all(upper.theta >= 0) and np.all(upper.theta <= 1200.0)


@pytest.mark.parametrize("derivative", ["modal", "nelson"])
def test_jacobian_matches_finite_differences(kabe, derivative):
    data = kabe.exact_modes(2)
    scale = np.abs(kabe.model.nominal)
    problem = _Problem(kabe.model, data, np.arange(8), True, 1.0, derivative, 8, scale)
    theta = np.array([1200.0, 12.0, 700.0, 150.0, 1.8, 3.0])
    state = problem.evaluate(theta)
    for j in range(6):
        h = 1e-6 * theta[j]
        up = problem.evaluate(theta + h * np.eye(6)[j]).residual
        down = problem.evaluate(theta - h * np.eye(6)[j]).residual
        numeric = -(up - down) / (2 * h)  # the Jacobian is that of the model side: r = data - model
        assert np.allclose(state.jacobian[:, j] / scale[j], numeric, rtol=1e-5, atol=1e-8)


def test_measured_at_a_subset_of_dofs(tam):
    res = cu.methods.sensitivity(tam.model, tam.exact_modes(3))
    assert res.converged and np.allclose(res.theta, tam.exact_theta, rtol=1e-6)


def test_sparse_model_through_shift_invert():
    n = 2500  # above the dense eigensolution limit: eigsh shift-invert
    groups = ("a", "b", "c")
    springs = [cu.Spring(groups[(3 * i) // n], i, i + 1) for i in range(n - 1)]
    springs += [cu.Spring("end", 0), cu.Spring("end", n - 1)]
    model = cu.assemble(springs, np.ones(n), {"a": 1000.0, "b": 1200.0, "c": 900.0, "end": 500.0})
    exact = model.nominal * np.array([1.1, 0.9, 1.05, 1.0])
    dofs = np.arange(0, n, 50)
    data = cu.normal_modes(model, exact, n_modes=4).at_dofs(dofs)
    res = cu.methods.sensitivity(model, data.select([0, 1, 2]), n_modes=6)
    assert res.converged
    assert np.allclose(res.theta[:3], exact[:3], rtol=1e-4)


def test_history_records_each_iteration(kabe):
    res = cu.methods.sensitivity(kabe.model, kabe.exact_modes(2), max_iter=3)
    assert len(res.history) == 3 and not res.converged and res.status == "max_iter"
    assert any("stopping rule" in text for text in res.warnings)
    step = res.history[0]
    assert step.iteration == 1 and step.theta.shape == (6,) and 0 < step.min_mac <= 1


def test_bad_input_is_rejected_before_any_eigensolution(kabe):
    data = kabe.exact_modes(2)
    with pytest.raises(DataError, match="ModalData"):
        cu.methods.sensitivity(kabe.model, np.ones((8, 2)))
    with pytest.raises(DataError, match="derivative"):
        cu.methods.sensitivity(kabe.model, data, derivative="finite")
    with pytest.raises(DataError, match="tol"):
        cu.methods.sensitivity(kabe.model, data, tol=-1.0)
    with pytest.raises(DataError, match="n_modes"):
        cu.methods.sensitivity(kabe.model, data, n_modes=1)
    with pytest.raises(BoundsError):
        cu.methods.sensitivity(kabe.model, data, bounds=(1.0, 0.0))


def test_a_trial_point_with_a_mechanism_is_refused_without_an_eigensolution(monkeypatch):
    # Above the dense limit a K(theta) that is not positive definite must fail at its Cholesky
    # factorization (definite=True), not after an LU-based eigensolution that counts rigid modes.
    from cvxupdate.errors import ModelError
    from cvxupdate.modal import lowest_modes

    model = cu.problems.plate_lattice(12, groups=3)
    monkeypatch.setattr(_normal_modes, "DENSE_EIGEN_LIMIT", model.n_dof - 1)  # the sparse path (the
    # eigensolution that counts the mechanism's modes took 8 s on the 2,112-DOF plate above the real limit)
    without_diagonals = np.array([1.0, 1.0, 0.0])  # a grid of squares without bracing is a mechanism
    with pytest.raises(ModelError, match="not positive definite"):
        lowest_modes(model, without_diagonals, n_modes=4, definite=True)
    with pytest.raises(ModelError, match="rigid-body mode"):
        cu.normal_modes(model, without_diagonals, n_modes=4)


def test_a_positive_definite_model_with_a_tiny_lowest_eigenvalue_is_not_called_a_mechanism():
    # A stiff penalty support: lambda_1 / max K_ii ~ 1e-14, yet K is positive definite. (With every
    # mode computed the test is relative to lambda_max = 1e13 and refuses it, as it always did.)
    n = 10
    springs = [np.zeros((n, n)) for _ in range(2)]
    for i in range(n - 1):
        springs[0][i : i + 2, i : i + 2] += [[1.0, -1.0], [-1.0, 1.0]]
    springs[1][0, 0] = 1.0
    model = cu.ParameterizedModel(np.eye(n), springs, [1.0, 1e13])
    import scipy.linalg

    lowest = scipy.linalg.eigh(model.stiffness().toarray(), eigvals_only=True, subset_by_index=(0, 0))[0]
    assert cu.normal_modes(model, n_modes=3).eigenvalues[0] == pytest.approx(lowest, rel=1e-6)


@pytest.mark.parametrize("m", range(1, 9))
def test_problem_1_exact_modes_converge_for_every_mode_count(kabe, m):
    """Issue 16: from the analytical model, the trust region and the continuation reach the exact theta."""
    result = cu.methods.sensitivity(kabe.model, kabe.exact_modes(m))
    assert result.converged and result.residual_norm < 1e-8
    np.testing.assert_allclose(result.theta, kabe.exact_theta, rtol=1e-7)
