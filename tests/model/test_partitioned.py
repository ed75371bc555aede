"""PartitionedStiffness: K(theta)'s blocks on one pattern, equal to the whole matrix's sliced."""

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.model._partitioned import PartitionedStiffness, group_entries


def _model_with_fixed_part():
    truss = cu.problems.space_truss(6, 2, 4)
    n = truss.n_dof
    fixed = sp.diags(np.linspace(1.0, 2.0, n)).tocsr()  # a fixed part: entries no group owns
    return cu.ParameterizedModel(truss.mass, truss.groups, truss.nominal, fixed=fixed)


def _assert_blocks_equal(model, partitioned, theta, a, d):
    k_dd, k_da, k_aa = partitioned.blocks(theta)
    whole = model.stiffness(theta).toarray()
    assert k_dd.format == "csc" and k_da.format == "csr" and k_aa.format == "csr"
    atol = 1e-12 * np.abs(whole).max()
    np.testing.assert_allclose(k_dd.toarray(), whole[np.ix_(d, d)], rtol=1e-14, atol=atol)
    np.testing.assert_allclose(k_da.toarray(), whole[np.ix_(d, a)], rtol=1e-14, atol=atol)
    np.testing.assert_allclose(k_aa.toarray(), whole[np.ix_(a, a)], rtol=1e-14, atol=atol)
    np.testing.assert_array_equal(partitioned.unmeasured(theta).toarray(), k_dd.toarray())
    np.testing.assert_array_equal(partitioned.measured(theta).toarray(), k_aa.toarray())
    return k_dd


@pytest.mark.parametrize("seed", [0, 1])
def test_the_blocks_equal_the_sliced_stiffness(seed):
    """Test DOFs in data order (not sorted), a fixed part, a group at zero; one pattern at every theta."""
    model = _model_with_fixed_part()
    rng = np.random.default_rng(seed)
    a = rng.choice(model.n_dof, size=model.n_dof // 3, replace=False)
    d = np.setdiff1d(np.arange(model.n_dof), a)
    partitioned = PartitionedStiffness(model, a, d)
    theta = model.nominal * rng.uniform(0.5, 1.5, model.n_groups)
    theta[0] = 0.0  # a group at zero keeps its entries in the pattern, as zeros
    at_theta = _assert_blocks_equal(model, partitioned, theta, a, d)
    at_nominal = _assert_blocks_equal(model, partitioned, model.nominal, a, d)
    np.testing.assert_array_equal(at_nominal.indptr, at_theta.indptr)  # what a symbolic factorization keeps
    np.testing.assert_array_equal(at_nominal.indices, at_theta.indices)


def test_a_model_from_elements_and_unmeasured_dofs_in_any_order():
    model = cu.problems.plate_lattice(4, groups=3)
    a = np.array([7, 2, 30, 11])
    d = np.setdiff1d(np.arange(model.n_dof), a)[::-1]  # any order: the blocks follow it
    _assert_blocks_equal(model, PartitionedStiffness(model, a, d), model.nominal * 1.3, a, d)


def test_bad_theta_and_an_overflow_are_named():
    model = _model_with_fixed_part()
    a, d = np.arange(0, model.n_dof, 2), np.arange(1, model.n_dof, 2)
    partitioned = PartitionedStiffness(model, a, d)
    with pytest.raises(cu.ModelError, match="overflows to inf or NaN"):
        partitioned.blocks(np.full(model.n_groups, 1e308))
    with pytest.raises(cu.ModelError, match="theta"):
        partitioned.blocks(np.ones(model.n_groups + 1))
    with pytest.raises(cu.ModelError, match="theta"):
        partitioned.blocks(np.full(model.n_groups, np.nan))
    with pytest.raises(ValueError, match="distinct"):
        PartitionedStiffness(model, np.array([0, 0, 2]), np.arange(3, model.n_dof))


def test_group_entries_are_each_groups_own_and_leave_the_fixed_part_out():
    model = _model_with_fixed_part()
    rows, cols, entries, owner = group_entries(model)
    assert set(owner.tolist()) == set(range(model.n_groups))
    for j, group in enumerate(model.groups):
        mine = owner == j
        rebuilt = sp.coo_array((entries[mine], (rows[mine], cols[mine])), shape=group.shape).toarray()
        np.testing.assert_array_equal(rebuilt, sp.csr_array(group).toarray())
