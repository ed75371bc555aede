"""The one-shot fits' a-posteriori reduction error (``UpdateResult.reduction_error``) and its warning."""

import numpy as np
import scipy.linalg

import cvxupdate as cu
from cvxupdate.system._build import build_system
from cvxupdate.updating._reduction_error import reduction_error


def test_one_shot_fits_report_their_reduction_error(tam, kabe):
    """Guyan on Problem 2 warns and names the exact path; the iterated SEREP fixed point and complete data do not."""
    data = tam.exact_modes(2)
    guyan = cu.update(tam.model, data)
    assert guyan.reduction_error > 1e-2
    assert any("reduction='dynamic'" in w for w in guyan.warnings)
    serep = cu.update(tam.model, data, reduction="serep", iterate=True)
    assert serep.reduction_error < 1e-9 and not any("reduction='dynamic'" in w for w in serep.warnings)
    assert cu.update(kabe.model, kabe.simulated).reduction_error is None  # every DOF measured: no TAM


def test_the_estimate_brackets_the_true_error_of_guyans_expansions(tam):
    """At the exact values (Problem 2, Guyan built from the exact model) the exact expansions solve the
    unmeasured rows, so ``rho_i = D_dd e_i`` for the error ``e_i`` of Guyan's expansions and the estimate
    ``K_dd^{-1} rho_i = (I - lambda_i K_dd^{-1} M_dd) e_i`` lies between ``1 - lambda_i / mu_1`` times the
    true error and the true error (``mu_1`` the lowest eigenvalue of ``(K_dd, M_dd)``; the bound holds in
    the M norm, and here in the Euclidean one that the estimate uses): 0.076 against 0.086."""
    model, data = tam.exact_model, tam.exact_modes(2)
    system = build_system(model, data, "guyan")
    estimate = reduction_error(system, tam.exact_theta, data)
    a = data.model_dofs(model.n_dof)
    d = np.setdiff1d(np.arange(model.n_dof), a)
    full = cu.normal_modes(model, n_modes=2)
    exact_d = full.shapes[d] * np.sign(np.sum(full.shapes[a] * data.shapes, axis=0))
    guyan = system.reduction.dense_transform() @ data.shapes
    true_error = np.max(np.linalg.norm(guyan[d] - exact_d, axis=0) / np.linalg.norm(guyan, axis=0))
    stiffness, mass = model.stiffness().toarray(), model.mass.toarray()
    mu_1 = scipy.linalg.eigh(stiffness[np.ix_(d, d)], mass[np.ix_(d, d)], eigvals_only=True)[0]
    assert (1 - data.eigenvalues.max() / mu_1) * true_error <= estimate <= true_error
    assert estimate > 0.8 * true_error  # not merely a bound: the first correction of the exact path


def test_a_reduction_without_a_factor_of_its_own_is_estimated_through_k_dd(tam):
    """IRS keeps no factorization of ``K_dd``: the estimate factors it, and names the exact path when large."""
    res = cu.update(tam.model, tam.exact_modes(2), reduction="irs")
    assert res.reduction_error is not None and res.reduction_error > 1e-3
    assert any("irs TAM" in w and "reduction='dynamic'" in w for w in res.warnings)
