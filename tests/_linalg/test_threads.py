"""Sparse times dense in row chunks, one per thread: the same numbers as one product."""

import numpy as np
import pytest
import scipy.sparse as sp

from cvxupdate._linalg import _threads
from cvxupdate._linalg._threads import RowChunks, available_cores


@pytest.mark.parametrize("parts", [1, 2, 3, 7, 500])
def test_chunked_product_equals_the_plain_one(monkeypatch, parts):
    monkeypatch.setattr(_threads, "THREADED_MIN_WORK", 0)  # threads even for this small product
    rng = np.random.default_rng(0)
    matrix = sp.random_array((300, 120), density=0.05, format="csr", rng=rng)
    matrix = sp.csr_array(matrix.toarray() * (rng.random((300, 1)) > 0.2))  # some empty rows
    dense = rng.standard_normal((120, 4))
    kept = dense.copy()
    chunks = RowChunks(matrix, parts=parts)
    np.testing.assert_allclose(chunks @ dense, matrix @ dense, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(chunks @ dense[:, 0], matrix @ dense[:, 0], rtol=1e-14, atol=1e-14)
    assert np.array_equal(dense, kept)
    assert chunks.shape == (300, 120) and chunks.nnz == matrix.nnz


def test_a_matrix_without_rows_or_entries_multiplies_to_zeros():
    empty = RowChunks(sp.csr_array((0, 5)))
    assert (empty @ np.ones((5, 2))).shape == (0, 2)
    zero = RowChunks(sp.csr_array((4, 5)), parts=2)
    assert np.array_equal(zero @ np.ones((5, 2)), np.zeros((4, 2)))


def test_a_chunks_error_reaches_the_caller(monkeypatch):
    monkeypatch.setattr(_threads, "THREADED_MIN_WORK", 0)
    chunks = RowChunks(sp.eye_array(10, format="csr"), parts=2)
    with pytest.raises(ValueError):
        chunks @ np.ones((9, 2))


def test_available_cores_is_at_least_one():
    assert available_cores() >= 1
