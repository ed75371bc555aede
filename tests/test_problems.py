"""cu.problems.space_truss and plate_lattice: sizes, groups, element data, a stable structure."""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

import cvxupdate as cu


@pytest.mark.parametrize(
    ("make", "n_dof"),
    [
        (lambda: cu.problems.space_truss(5, 1, 6), 3 * 4 * 5),
        (lambda: cu.problems.space_truss(3, 2, 7, booms=2), 2 * 3 * 9 * 3),
        (lambda: cu.problems.space_truss(4, 2, 6, booms=3, tied=True), 3 * 4 * 9 * 3),
        (lambda: cu.problems.plate_lattice(4, 3, 6), 2 * 4 * 4),
    ],
)
def test_generators_sizes_groups_and_a_positive_definite_stiffness(make, n_dof):
    model = make()
    assert model.n_dof == n_dof
    K = model.stiffness().toarray()
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-15 * np.abs(K).max())
    # Positive definite after the supports: every node is tied to them (connected, no mechanism).
    lowest = scipy.linalg.eigvalsh(K, subset_by_index=(0, 0))[0]
    assert lowest > 1e-6 * np.abs(K).max()
    assert np.all(model.mass.diagonal() > 0)
    for (B, k), group in zip(model.deformations, model.groups, strict=True):
        assert abs(sp.csr_array(B.T @ sp.diags_array(k) @ B) - group).max() < 1e-12


def test_groups_split_member_types_into_bands():
    model = cu.problems.space_truss(40, 1, 100)
    assert model.n_groups == 100
    assert sum(name.startswith("longeron") for name in model.names) == 34
    assert model.names[:2] == ("longeron0", "longeron1")
    assert cu.problems.plate_lattice(3, groups=3).names == ("horizontal0", "vertical0", "diagonal0")


def _share_of_each_boom(model, modes, booms):
    """Per mode, each boom's share of the largest boom's modal amplitude."""
    per_boom = np.linalg.norm(modes.shapes.reshape(booms, model.n_dof // booms, -1), axis=1)  # (booms, m)
    return per_boom / per_boom.max(axis=0)


def test_tied_booms_have_global_low_modes_and_separate_booms_do_not():
    booms = 4
    separate = cu.problems.space_truss(30, 1, 6, booms=booms)
    tied = cu.problems.space_truss(30, 1, 6, booms=booms, tied=True)
    assert tied.n_dof == separate.n_dof
    # Per gap: side battens and 2 * cells + 2 * side diagonals (side = 2, cells = 1).
    assert tied.n_groups == separate.n_groups == 6
    n_bars = sum(B.shape[0] for B, _ in tied.deformations) - sum(B.shape[0] for B, _ in separate.deformations)
    assert n_bars == (booms - 1) * (2 + 2 * 1 + 2 * 2)
    shares_separate = _share_of_each_boom(separate, cu.normal_modes(separate, n_modes=4), booms)
    shares_tied = _share_of_each_boom(tied, cu.normal_modes(tied, n_modes=4), booms)
    assert np.all(np.sort(shares_separate, axis=0)[-2] < 1e-3)  # each low mode lives on one boom
    assert np.all(shares_tied > 0.05)  # every boom moves in every low mode


def test_tied_booms_identify_many_groups_from_a_few_global_modes():
    def rank(model):
        modes = cu.normal_modes(model, n_modes=6)
        dofs = np.arange(0, model.n_dof, 7)
        return cu.check_identifiable(cu.build_system(model, modes.at_dofs(dofs)), allow_rank_deficient=True).rank

    assert rank(cu.problems.space_truss(30, 1, 60, booms=4, tied=True)) == 60


def test_generators_check_their_arguments():
    with pytest.raises(cu.ModelError, match="bays must be a positive integer"):
        cu.problems.space_truss(0)
    with pytest.raises(cu.ModelError, match="splits the 4 longeron members into 34 bands"):
        cu.problems.space_truss(1, 1, 102)
    with pytest.raises(cu.ModelError, match="tied must be True or False"):
        cu.problems.space_truss(3, booms=2, tied="yes")
    with pytest.raises(cu.ModelError, match="groups must be an integer >= 3"):
        cu.problems.plate_lattice(3, groups=2)


def test_a_generated_model_updates_exactly_with_exact_modes():
    model = cu.problems.plate_lattice(12, 6, 6)
    exact = np.linspace(0.8, 1.25, 6)
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=6)
    result = cu.update(model, modes)  # every DOF measured: no reduction, the exact values come back
    np.testing.assert_allclose(result.theta, exact, rtol=1e-9)
