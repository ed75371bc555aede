"""Sparse times dense on every core: a CSR matrix's rows in contiguous chunks, each chunk's product in a thread.

SciPy's sparse-dense product runs on one core and releases the GIL while it
runs, so chunks of rows multiply at the same time. On the 2-core benchmark box a
146,000 x 96,000 map with six entries a row (the iterative elimination's groups
at p = 1000) times 300 columns took 0.33 s for 0.66 s in one thread
(``benchmarks/RESULTS.md``, "Sparse products on both cores").
"""

from __future__ import annotations

import itertools
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import THREADED_MAX_THREADS, THREADED_MIN_WORK

__all__ = ["RowChunks", "available_cores"]


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform reports it)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


class RowChunks:
    """A sparse matrix as contiguous chunks of its rows (copies, formed once), multiplied into a dense block one
    chunk per thread.

    Parameters
    ----------
    matrix : (q, n) sparse matrix or array_like
    parts : int, optional
        How many chunks; by default one per available core, at most ``THREADED_MAX_THREADS``. The chunks hold
        about equal numbers of stored entries.
    """

    def __init__(self, matrix: Any, parts: int | None = None) -> None:
        csr = sp.csr_array(matrix)
        self.shape: tuple[int, int] = (int(csr.shape[0]), int(csr.shape[1]))
        self.nnz = int(csr.nnz)
        if parts is None:
            parts = min(available_cores(), THREADED_MAX_THREADS)
        parts = max(1, min(int(parts), self.shape[0]))
        # Row boundaries at equal shares of the stored entries.
        bounds = np.searchsorted(csr.indptr, np.linspace(0, self.nnz, parts + 1)[1:-1])
        edges = np.unique(np.concatenate([[0], bounds, [self.shape[0]]])).astype(int)
        if edges.size == 1:  # no rows
            edges = np.array([0, 0])
        self._chunks = [(int(lo), int(hi), sp.csr_array(csr[lo:hi])) for lo, hi in itertools.pairwise(edges)]

    def __matmul__(self, dense: Any) -> np.ndarray:
        dense = np.asarray(dense)
        columns = 1 if dense.ndim == 1 else int(dense.shape[1])
        out = np.empty((self.shape[0],) if dense.ndim == 1 else (self.shape[0], columns))

        def product(chunk: tuple[int, int, sp.csr_array]) -> None:
            lo, hi, rows = chunk
            out[lo:hi] = rows @ dense

        if len(self._chunks) == 1 or self.nnz * columns < THREADED_MIN_WORK:
            for chunk in self._chunks:
                product(chunk)
        else:
            with ThreadPoolExecutor(max_workers=len(self._chunks)) as pool:
                list(pool.map(product, self._chunks))  # list: re-raises a chunk's error here
        return out
