"""Properties of the reductions and of the dynamic residual on generated structures (hypothesis, pinned).

Random spring networks and plane trusses (the generators of ``tests/strategies.py``)
measured at a random subset of their DOFs:

- Guyan and IRS are Rayleigh-Ritz projections: their TAM frequencies are never
  below the full model's;
- SEREP with as many modes as test DOFs reproduces those modes and their
  eigenvalues exactly, and the exact parameters are its fixed point (one fit
  through the exact model's SEREP returns them);
- the dynamic expansion of an exact mode under the exact model is that mode;
- the dynamic residual recovers the exact parameters, starting from the
  analytical values (within a factor 2), whenever its Jacobian has full rank,
  unless it says it may not have (not converged, or a warning that its
  starts ended at different stationary points or could not be formed) or
  other values reproduce the measured modes exactly (full rank is local
  identifiability only). Not guaranteed: all starts can end at one local
  minimum (a few in a thousand random cases); the pinned examples have none.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import cvxupdate as cu
from tests.strategies import PINNED, RECOVERY_RTOL, assert_close, measured


def reproduces(model, data):
    """Whether ``model`` has the measured eigenvalues, with modes that are the measured shapes at the test DOFs."""
    try:
        modes = cu.normal_modes(model)
    except cu.ModelError:  # a mechanism
        return False
    for shape, eigenvalue in zip(data.shapes.T, data.eigenvalues, strict=True):
        k = np.argmin(np.abs(modes.eigenvalues - eigenvalue))
        if abs(modes.eigenvalues[k] - eigenvalue) > 1e-7 * eigenvalue:
            return False
        if cu.mac(modes.shapes[data.model_dofs(model.n_dof), k], shape)[0, 0] < 1 - 1e-9:
            return False
    return True


def tam_omega(reduction, model):
    return np.sqrt(np.abs(scipy.linalg.eigvalsh(reduction.apply(model.stiffness()), reduction.apply(model.mass))))


@settings(PINNED, max_examples=20)
@given(measured())
def test_reductions_bound_and_reproduce_the_full_model(case):
    structure, dofs = case
    exact = structure.model.with_nominal(structure.exact_theta)
    r = dofs.size
    full = cu.normal_modes(exact)
    for reduction in (cu.guyan(exact, dofs), cu.irs(exact, dofs)):
        assert np.all(tam_omega(reduction, exact) >= full.omega[:r] * (1 - 1e-9))
    try:
        serep = cu.serep(exact, dofs)
    except cu.ReductionError:  # these test DOFs cannot tell the r lowest modes apart
        assume(False)
    np.testing.assert_allclose(serep.expand(full.shapes[dofs, :r]), full.shapes[:, :r], atol=1e-8)
    np.testing.assert_allclose(tam_omega(serep, exact), full.omega[:r], rtol=1e-8)


@settings(PINNED, max_examples=20)
@given(measured(), st.integers(1, 3))
def test_exact_parameters_are_the_fixed_point_of_serep_and_the_dynamic_residual_finds_them(case, n_modes):
    structure, dofs = case
    exact = structure.model.with_nominal(structure.exact_theta)
    n_modes = min(n_modes, dofs.size)
    data = cu.normal_modes(exact, n_modes=n_modes).at_dofs(dofs)
    try:
        expanded = cu.expand_dynamic(exact, data)
    except cu.ReductionError:
        # A measured eigenvalue is one of the structure with the test DOFs held (symmetric generated
        # structures): the measured part does not determine the rest, for any method. Not this property's case.
        assume(False)
    np.testing.assert_allclose(expanded.shapes, cu.normal_modes(exact, n_modes=n_modes).shapes, atol=1e-8)
    report = cu.identifiability(structure.model, data, method="dynamic-residual")
    assume(report.identifiable)
    try:
        res = cu.update(structure.model, data, method="dynamic-residual", bounds=(0.01 * structure.model.nominal, None))
    except cu.DataError as error:  # modes the test DOFs cannot tell apart: rejected as input, for any method
        assume("collinear" not in str(error))
        raise
    except cu.SolverError as error:  # every start ran a parameter away (a rigid limit): reported, not returned
        assert "diverged from every start" in str(error)
        return
    error = np.abs(res.theta - structure.exact_theta).max() / np.abs(structure.exact_theta).max()
    if error > 1e3 * RECOVERY_RTOL:
        # The objective is not convex and a full-rank Jacobian is only local identifiability: the
        # result must either say so (not converged, or starts that ended apart) or fit the data
        # exactly with other values, which then reproduce the measured modes.
        reported = not res.converged or any("not convex" in note for note in res.warnings)
        assert reported or reproduces(res.model, data), (res.theta, structure.exact_theta, res.details["starts"])
    else:
        assert res.converged
    if cu.identifiability(exact, data, reduction="serep").identifiable:
        assert_close(cu.update(exact, data, reduction="serep").theta, structure.exact_theta, 1e3 * RECOVERY_RTOL)
