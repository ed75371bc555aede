"""Properties of the submatrix method on generated structures (hypothesis, pinned and deterministic).

Random spring networks and plane trusses with random groupings and random exact
parameters:

- exact modes at every DOF recover theta (relative error <= 1e-8);
- theta does not depend on the scale or sign of each mode (exact data), nor,
  for inconsistent (noisy) data, on sign flips of the modes, on the numbering of
  the DOFs or on the order of the groups;
- the cvxpy, normal and lstsq paths agree where bounds are inactive;
- the updated model reproduces the exact modes (eigenvalues to 1e-8, MAC > 0.999999).
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

import cvxupdate as cu
from tests.strategies import PINNED, RECOVERY_RTOL, Structure, assert_close, spring_networks, structures

INVARIANCE_RTOL = 1e-9
METHOD_RTOL = 1e-7


def exact_modes(structure: Structure) -> cu.ModalData:
    return cu.normal_modes(structure.model.with_nominal(structure.exact_theta))


def noisy_modes(structure: Structure, seed: int) -> cu.ModalData:
    """Exact modes with 2 % noise on the shapes and 1 % on the eigenvalues: an inconsistent system."""
    modes = exact_modes(structure)
    rng = np.random.default_rng(seed)
    shapes = modes.shapes + 0.02 * np.abs(modes.shapes).max() * rng.standard_normal(modes.shapes.shape)
    return cu.ModalData(shapes, modes.eigenvalues * (1.0 + 0.01 * rng.standard_normal(modes.n_modes)))


def permuted_model(model: cu.ParameterizedModel, order: np.ndarray) -> cu.ParameterizedModel:
    """The same structure with DOF ``i`` renumbered as ``order.tolist().index(i)``."""
    pick = lambda matrix: matrix[order][:, order]  # noqa: E731
    return cu.ParameterizedModel(
        pick(model.mass), [pick(g) for g in model.groups], model.nominal, fixed=pick(model.fixed), names=model.names
    )


def diagonal_mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->j", a, b) ** 2 / (np.einsum("ij,ij->j", a, a) * np.einsum("ij,ij->j", b, b))


@PINNED
@given(structures)
def test_exact_modes_recover_theta_and_the_updated_model_reproduces_them(structure):
    modes = exact_modes(structure)
    for method in cu.METHODS:
        result = cu.update(structure.model, modes, method=method)
        assert_close(result.theta, structure.exact_theta, RECOVERY_RTOL)
        assert result.warnings == ()  # no false alarm from the plausibility checks
    updated = cu.normal_modes(result.model)
    assert_close(updated.eigenvalues, modes.eigenvalues, RECOVERY_RTOL)
    assert np.all(diagonal_mac(updated.shapes, modes.shapes) > 0.999999)


@PINNED
@given(structures, st.data())
def test_theta_does_not_depend_on_the_scale_or_sign_of_each_mode(structure, data):
    modes = exact_modes(structure)
    exponents = data.draw(st.lists(st.integers(-3, 3), min_size=modes.n_modes, max_size=modes.n_modes))
    signs = data.draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=modes.n_modes, max_size=modes.n_modes))
    scaled = cu.ModalData(modes.shapes * (np.array(signs) * 10.0 ** np.array(exponents)), modes.eigenvalues)
    assert_close(cu.update(structure.model, scaled).theta, structure.exact_theta, RECOVERY_RTOL)


@PINNED
@given(structures, st.integers(0, 2**32 - 1), st.data())
def test_inconsistent_data_give_the_same_theta_under_sign_flips_renumbering_and_regrouping(structure, seed, data):
    model = structure.model
    modes = noisy_modes(structure, seed)
    result = cu.update(model, modes, method="lstsq")
    reference = result.theta
    assert result.warnings == ()

    signs = np.array(data.draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=modes.n_modes, max_size=modes.n_modes)))
    flipped = cu.ModalData(modes.shapes * signs, modes.eigenvalues)
    assert_close(cu.update(model, flipped, method="lstsq").theta, reference, INVARIANCE_RTOL)

    order = np.array(data.draw(st.permutations(range(model.n_dof))))
    renumbered = cu.ModalData(modes.shapes[order], modes.eigenvalues)
    assert_close(cu.update(permuted_model(model, order), renumbered, method="lstsq").theta, reference, INVARIANCE_RTOL)
    # The same rows, reordered and labelled with their DOFs, against the original numbering.
    relabelled = cu.ModalData(modes.shapes[order], modes.eigenvalues, dofs=order)
    assert_close(cu.update(model, relabelled, method="lstsq").theta, reference, INVARIANCE_RTOL)

    groups = np.array(data.draw(st.permutations(range(model.n_groups))))
    regrouped = cu.ParameterizedModel(
        model.mass,
        [model.groups[j] for j in groups],
        model.nominal[groups],
        fixed=model.fixed,
        names=[model.names[j] for j in groups],
    )
    assert_close(cu.update(regrouped, modes, method="lstsq").theta, reference[groups], INVARIANCE_RTOL)


@PINNED
@given(structures, st.integers(0, 2**32 - 1))
def test_the_three_solution_paths_agree_where_bounds_are_inactive(structure, seed):
    model = structure.model
    modes = noisy_modes(structure, seed)
    try:
        normal = cu.update(model, modes, method="normal").theta
    except cu.SolverError:  # cond(L^T L) above the normal equations' limit: lstsq and cvxpy only
        normal = None
    lstsq = cu.update(model, modes, method="lstsq").theta
    free = cu.update(model, modes, method="cvxpy").theta
    margin = np.abs(lstsq) + 1.0
    inactive = cu.update(model, modes, method="cvxpy", bounds=(lstsq - margin, lstsq + margin))
    assert not np.any(inactive.active_bounds)
    for theta in (normal, free, inactive.theta):
        if theta is not None:
            assert_close(theta, lstsq, METHOD_RTOL)


@PINNED
@given(spring_networks(min_dofs=3), st.integers(0, 2**32 - 1), st.data())
def test_guyan_updates_do_not_depend_on_the_dof_numbering_or_the_row_order(structure, seed, data):
    """Through the Guyan TAM too: renumber the model and its test DOFs, or list the test DOFs in another order."""
    model = structure.model
    r = data.draw(st.integers(2, model.n_dof - 1))
    test = np.sort(np.array(data.draw(st.permutations(range(model.n_dof))))[:r])
    measured = noisy_modes(structure, seed).select(list(range(r))).at_dofs(test)
    try:
        reference = cu.update(model, measured, method="lstsq").theta
    except (cu.IdentifiabilityError, cu.DataError):  # too few equations, or modes the test DOFs cannot separate
        assume(False)

    rows = np.array(data.draw(st.permutations(range(r))))
    reordered = cu.ModalData(measured.shapes[rows], measured.eigenvalues, dofs=test[rows])
    assert_close(cu.update(model, reordered, method="lstsq").theta, reference, INVARIANCE_RTOL)

    order = np.array(data.draw(st.permutations(range(model.n_dof))))
    new_number = np.argsort(order)  # DOF d of the model is DOF new_number[d] of the renumbered one
    renumbered = cu.ModalData(measured.shapes, measured.eigenvalues, dofs=new_number[test])
    assert_close(cu.update(permuted_model(model, order), renumbered, method="lstsq").theta, reference, INVARIANCE_RTOL)
