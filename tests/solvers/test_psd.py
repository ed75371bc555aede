"""The definiteness constraint K_R(theta) = T^T K(theta) T >= eps I (an LMI solved by Clarabel)."""

import cvxpy as cp
import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate._defaults import PSD_EPS_LIMIT


def smallest_eigenvalue(result, reduction):
    transform = reduction.transform
    reduced = transform.T @ (result.stiffness @ transform)
    reduced = reduced.toarray() if hasattr(reduced, "toarray") else np.asarray(reduced)
    return float(np.linalg.eigvalsh((reduced + reduced.T) / 2)[0])


def test_inactive_lmi_changes_nothing(kabe):
    data = kabe.simulated.select([0])
    free = cu.update(kabe.model, data, method="cvxpy")
    constrained = cu.update(kabe.model, data, method="cvxpy", psd=True)
    np.testing.assert_allclose(constrained.theta, free.theta, rtol=1e-6, atol=1e-6)
    assert constrained.details["psd_min_eigenvalue"] == pytest.approx(smallest_eigenvalue(free, free.system.reduction))


@pytest.mark.parametrize("problem", ["kabe", "tam"])
def test_active_lmi_holds_at_the_solution(problem, kabe, tam):
    if problem == "kabe":
        model, data = kabe.model, kabe.simulated.select([0])
    else:
        model, data = tam.model, tam.exact_modes(2)
    free = cu.update(model, data, method="cvxpy")
    reduction = free.system.reduction
    eps = 2.0 * smallest_eigenvalue(free, reduction)  # the free fit violates K_R >= eps I
    res = cu.update(model, data, method="cvxpy", psd=eps)
    lowest = smallest_eigenvalue(res, reduction)
    assert lowest >= eps - 1e-6 * np.abs(res.stiffness).max()
    assert lowest == pytest.approx(eps, rel=1e-4)  # the constraint is active
    assert res.details["psd_min_eigenvalue"] == pytest.approx(lowest, rel=1e-9)
    assert res.residual_norm > free.residual_norm


def test_lmi_composes_with_bounds_weights_and_tikhonov(kabe):
    data = kabe.simulated
    res = cu.update(
        kabe.model,
        data,
        method="cvxpy",
        bounds=cu.bounds.physical(),
        weights=cu.weights.per_mode([2.0, 1.0]),
        regularization="tikhonov",
        lam="gcv",
        psd=0.5,
    )
    assert np.all(res.theta >= 0)
    assert smallest_eigenvalue(res, res.system.reduction) >= 0.5 - 1e-6
    assert res.lam > 0 and res.details["weights"] == "per mode"


def test_lmi_infeasible_within_bounds_names_the_bounds(kabe):
    upper = np.full(6, np.inf)
    upper[[0, 2]] = 1.0  # k1, k3 at most 1: K_R >= 5 I is out of reach
    with pytest.raises(cu.BoundsError, match=r"cannot hold within the bounds on groups \['k1', 'k3'\]"):
        cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(None, upper), psd=5.0)


def test_lmi_infeasible_with_every_group_bounded(kabe):
    # Without bounds, stiffening reaches any eps; with every group below 1000 it cannot reach 1e6.
    names = r"\['k1', 'k2', 'k3', 'k4', 'k5', 'k6'\]"
    with pytest.raises(cu.BoundsError, match=r"psd=1e\+06 .*within the bounds on groups " + names):
        cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(None, 1e3), psd=1e6)


@pytest.mark.parametrize("bad", [-1.0, "yes", float("inf")])
def test_bad_psd(kabe, bad):
    with pytest.raises(cu.SolverError, match="psd"):
        cu.update(kabe.model, kabe.simulated, method="cvxpy", psd=bad)


def test_psd_needs_cvxpy(kabe):
    with pytest.raises(cu.SolverError, match="cvxpy"):
        cu.update(kabe.model, kabe.simulated, method="lstsq", psd=True)


def test_psd_beyond_the_stiffness_is_refused_before_the_solver(kabe):
    """Issue 18, class 1: psd=1e300 made Clarabel panic (pyo3_runtime.PanicException, a BaseException)."""
    one = kabe.simulated.select([0])
    scale = float(abs(kabe.model.stiffness()).max())  # 1714 (k1 + k2 of the nominal model)
    for bad in (1e300, 10**400, 2 * PSD_EPS_LIMIT * scale):
        with pytest.raises(cu.OptionError, match="psd") as caught:
            cu.update(kabe.model, one, method="cvxpy", psd=bad)
    assert f"{PSD_EPS_LIMIT * scale:g}" in str(caught.value)
    res = cu.update(kabe.model, one, method="cvxpy", psd=scale)  # a margin as large as the stiffness is posed
    assert res.details["psd_min_eigenvalue"] >= scale * (1 - 1e-6)


class PanicException(BaseException):
    """Stands for pyo3_runtime.PanicException: what a Rust solver raises when it panics."""


def test_a_solver_panic_becomes_a_solver_error(kabe, monkeypatch):
    def panic(self, *args, **kwargs):
        raise PanicException("Eigval error: Eigen(1)\nstack backtrace: ...")

    monkeypatch.setattr(cp.Problem, "solve", panic)
    with pytest.raises(cu.SolverError, match=r"crashed \(PanicException: Eigval error: Eigen\(1\)\)"):
        cu.update(kabe.model, kabe.simulated, method="cvxpy", bounds=(0, None))


def test_an_interrupt_is_not_a_solver_error(kabe, monkeypatch):
    def interrupt(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cp.Problem, "solve", interrupt)
    with pytest.raises(KeyboardInterrupt):
        cu.update(kabe.model, kabe.simulated, method="cvxpy")
