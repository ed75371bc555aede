"""cvxupdate.factorization: the backends agree, and a singular K_dd names its DOFs on each."""

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate import factorization
from cvxupdate._linalg.factorization import (
    PatternFactorizer,
    SingularMatrixError,
    available_backends,
    factorize,
    lu_solver,
)
from cvxupdate.elements import from_deformations

BACKENDS = available_backends()


def laplacian(n):
    main = np.full(n, 2.0)
    main[-1] = 1.0
    return sp.diags_array([main, -np.ones(n - 1), -np.ones(n - 1)], offsets=[0, 1, -1], format="csr")


def test_superlu_is_always_available_and_auto_takes_the_first():
    assert "superlu" in BACKENDS
    assert factorize(laplacian(5)).backend == BACKENDS[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_backends_solve_vectors_dense_and_sparse_blocks(backend):
    A = laplacian(200) + sp.eye_array(200) * 0.01
    rng = np.random.default_rng(0)
    dense = rng.standard_normal((200, 70))  # more than one block of columns
    factor = factorize(A, backend)
    assert factor.backend == backend and factor.size == 200
    expected = np.linalg.solve(A.toarray(), dense)
    np.testing.assert_allclose(factor.solve(dense), expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(factor.solve(dense[:, 0]), expected[:, 0], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(factor.solve(np.asfortranarray(dense)), expected, rtol=1e-10, atol=1e-12)
    # Sparse blocks wider than one block of columns, and a partial last block, in either format.
    width = 2 * factorization.BLOCK_COLUMNS + 5
    block = sp.random_array((200, width), density=0.1, random_state=1, format="csc")
    kept = block.copy()
    reference = np.linalg.solve(A.toarray(), block.toarray())
    np.testing.assert_allclose(factor.solve(block), reference, atol=1e-10)
    np.testing.assert_allclose(factor.solve(sp.csr_array(block)), reference, atol=1e-10)
    assert (block != kept).nnz == 0  # the caller's block is untouched
    assert factor.solve(dense).flags.c_contiguous  # row-major, like every (n, k) result


def test_unknown_or_missing_backend(monkeypatch):
    with pytest.raises(cu.ReductionError, match="unknown factorization backend"):
        factorize(laplacian(3), "mumps")
    monkeypatch.setattr(factorization, "available_backends", lambda: ("superlu",))
    with pytest.raises(cu.ReductionError, match=r"pip install 'cvxupdate\[cholmod\]'"):
        factorize(laplacian(3), "cholmod")


def floating_pair(n_chain):
    """A grounded spring chain plus two DOFs tied only to each other: a mechanism at DOFs n, n+1."""
    n = n_chain + 2
    rows = np.arange(n_chain)
    chain = sp.csr_array(
        (np.r_[np.ones(n_chain), -np.ones(n_chain - 1)], (np.r_[rows, rows[1:]], np.r_[rows, rows[:-1]])),
        shape=(n_chain, n),
    )
    pair = sp.csr_array(([1.0, -1.0], ([0, 0], [n_chain, n_chain + 1])), shape=(1, n))
    return from_deformations(
        np.ones(n), {"chain": (chain, np.ones(n_chain)), "pair": (pair, [1.0])}, {"chain": 1.0, "pair": 1.0}
    )


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n_chain", [6, 4000])  # dense diagnosis, and the probe solve beyond 3000 DOFs
def test_singular_dependent_block_names_the_dofs_on_every_backend(backend, n_chain):
    model = floating_pair(n_chain)
    with pytest.raises(cu.ReductionError, match=rf"singular: DOFs \[{n_chain}, {n_chain + 1}\].*'{backend}'"):
        cu.guyan(model, [0], backend=backend)
    data = cu.ModalData(np.ones((1, 1)), [1.0], dofs=[0])
    with pytest.raises(cu.ReductionError, match="singular"):
        cu.build_system(model, data, backend=backend)


def test_negative_diagonal_is_not_positive_definite():
    with pytest.raises(cu.ReductionError, match=r"not positive definite.*DOFs \[7\]"):
        factorize(sp.diags_array([1.0, -1.0]), labels=[3, 7])


@pytest.mark.parametrize("backend", BACKENDS)
def test_solve_blocks_take_rows_of_taller_right_hand_sides(backend):
    A = laplacian(150) + sp.eye_array(150) * 0.01
    factor = factorize(A, backend)
    rows = np.sort(np.random.default_rng(2).choice(200, 150, replace=False))
    tall = np.random.default_rng(3).standard_normal((200, factorization.BLOCK_COLUMNS + 7))
    expected = np.linalg.solve(A.toarray(), tall[rows])
    for rhs in (tall, sp.csr_array(tall)):
        pieces = list(factor.solve_blocks(rhs, rows=rows))
        assert [columns.stop - columns.start for columns, _ in pieces] == [factorization.BLOCK_COLUMNS, 7]
        solved = np.column_stack([solution.copy() for _, solution in pieces])
        np.testing.assert_allclose(solved, expected, rtol=1e-10, atol=1e-12)
    with pytest.raises(cu.ReductionError, match="rows has shape"):
        next(factor.solve_blocks(tall, rows=rows[:-1]))
    with pytest.raises(cu.ReductionError, match="right-hand side has shape"):
        next(factor.solve_blocks(tall))


def test_one_singular_matrix_error_for_spd_and_lu():
    singular = sp.csr_array(np.array([[1.0, 1.0], [1.0, 1.0]]))
    with pytest.raises(SingularMatrixError):
        lu_solver(singular)
    assert issubclass(SingularMatrixError, np.linalg.LinAlgError)
    with pytest.raises(cu.ReductionError, match=r"singular|not positive definite"):
        factorize(singular, backend="superlu")


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_indefinite_matrix_with_a_positive_diagonal_is_refused_by_every_backend(backend):
    """Eigenvalues 3, 3 and -1, every diagonal entry positive: CHOLMOD and PARDISO fail to factor it, and SuperLU's
    LU, which factors it, has a negative pivot (its inertia): the same error on every backend, none factors it."""
    indefinite = sp.csc_array(np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 3.0]]))
    with pytest.raises(cu.ReductionError, match="not positive definite"):
        factorize(indefinite, backend=backend)


def laplacian_3d(n):
    """The 7-point Laplacian on an n x n x n grid (CHOLMOD factors it supernodally, as it does the models)."""
    line, eye = laplacian(n), sp.eye_array(n)
    return sp.csc_array(
        sp.kron(sp.kron(line, eye), eye) + sp.kron(sp.kron(eye, line), eye) + sp.kron(sp.kron(eye, eye), line)
    )


def with_unsorted_indices(matrix):
    """The same CSC matrix with each column's row indices in reverse order."""
    spans = list(zip(matrix.indptr[:-1], matrix.indptr[1:], strict=True))
    indices = np.concatenate([matrix.indices[a:b][::-1] for a, b in spans])
    data = np.concatenate([matrix.data[a:b][::-1] for a, b in spans])
    return sp.csc_array((data, indices, matrix.indptr.copy()), shape=matrix.shape)


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_pattern_factorizer_serves_every_matrix_of_the_pattern(backend):
    """The shifted blocks of every mode share a pattern: each is factored right (on CHOLMOD from the first
    one's symbolic analysis, also after an indefinite one failed on it), another pattern is analyzed
    afresh, an indefinite one gives None, and the caller's matrix (unsorted indices too) is left as it was."""
    factorizer = PatternFactorizer(backend)
    A = laplacian_3d(12) + 0.5 * sp.eye_array(12**3)
    n = A.shape[0]
    rhs = np.random.default_rng(2).standard_normal(n)
    analyses = []  # held, so that no analysis is freed (and its id reused) in between

    def factored_right(matrix):
        factor = factorizer.factor_if_definite(matrix)
        assert factor is not None and factor.backend == backend
        np.testing.assert_allclose(factor.solve(rhs), np.linalg.solve(matrix.toarray(), rhs), rtol=1e-9)
        analyses.append(factorizer._symbolic)

    for shift in (0.0, 0.3, 0.45):
        shifted = with_unsorted_indices(sp.csc_array(A - shift * sp.eye_array(n)))
        indices, data = shifted.indices.copy(), shifted.data.copy()
        factored_right(shifted)
        assert np.array_equal(shifted.indices, indices) and np.array_equal(shifted.data, data)
    indefinite = sp.csc_array(A - 1.0 * sp.eye_array(n))  # the same pattern, eigenvalues below the shift
    if backend == "superlu":
        assert factorizer.factor_if_definite(indefinite) is not None  # SuperLU factors it as well (LU)
    else:
        assert factorizer.factor_if_definite(indefinite) is None
    assert factorizer.factor_if_definite(indefinite, strict=True) is None  # strict: a negative pivot, on every backend
    assert factorizer.factor_if_definite(sp.csc_array(A), strict=True) is not None
    factored_right(sp.csc_array(A - 0.2 * sp.eye_array(n)))  # the analysis still serves after the failure
    assert all(analysis is analyses[0] for analysis in analyses)  # one (CHOLMOD's; None on the others)
    wider = sp.csc_array(A + 0.01 * sp.diags_array([np.ones(n - 2), np.ones(n - 2)], offsets=[2, -2]))
    factored_right(wider)
    assert (analyses[-1] is analyses[0]) == (backend != "cholmod")  # the new pattern analyzed afresh
