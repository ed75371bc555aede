"""PartitionedStiffness: K(theta)'s blocks on one pattern, equal to the whole matrix's sliced."""

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.model._partitioned import PartitionedStiffness


def _model_with_fixed_part():
    truss = cu.problems.space_truss(6, 2, 4)
    n = truss.n_dof
    fixed = sp.diags(np.linspace(1.0, 2.0, n)).tocsr()  # a fixed part: entries no group owns
    return cu.ParameterizedModel(truss.mass, truss.groups, truss.nominal, fixed=fixed)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_blocks_equal_the_sliced_stiffness(seed):
    model = _model_with_fixed_part()
    rng = np.random.default_rng(seed)
    a = np.sort(rng.choice(model.n_dof, size=model.n_dof // 3, replace=False))
    d = np.setdiff1d(np.arange(model.n_dof), a)
    theta = model.nominal * rng.uniform(0.5, 1.5, model.n_groups)
    theta[0] = 0.0  # a group at zero keeps its entries in the pattern, as zeros
    k_dd, k_da, k_aa = PartitionedStiffness(model, a, d).blocks(theta)
    whole = model.stiffness(theta).toarray()
    assert k_dd.format == "csc" and k_da.format == "csr" and k_aa.format == "csr"
    np.testing.assert_allclose(k_dd.toarray(), whole[np.ix_(d, d)], rtol=1e-14, atol=1e-12 * np.abs(whole).max())
    np.testing.assert_allclose(k_da.toarray(), whole[np.ix_(d, a)], rtol=1e-14, atol=1e-12 * np.abs(whole).max())
    np.testing.assert_allclose(k_aa.toarray(), whole[np.ix_(a, a)], rtol=1e-14, atol=1e-12 * np.abs(whole).max())
    # one pattern at every theta: what a symbolic factorization is kept for
    other = PartitionedStiffness(model, a, d).blocks(model.nominal)[0]
    np.testing.assert_array_equal(other.indptr, k_dd.indptr)
    np.testing.assert_array_equal(other.indices, k_dd.indices)


def test_an_overflow_is_named():
    model = _model_with_fixed_part()
    a, d = np.arange(0, model.n_dof, 2), np.arange(1, model.n_dof, 2)
    with pytest.raises(cu.ModelError, match="overflows to inf or NaN"):
        PartitionedStiffness(model, a, d).blocks(np.full(model.n_groups, 1e308))
