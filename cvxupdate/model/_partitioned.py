"""The stiffness ``K(theta)`` (Eq. 23) partitioned at the measured DOFs, on one sparsity pattern.

The exact path for incomplete DOFs evaluates ``K_dd(theta)``, ``K_da(theta)`` and
``K_aa(theta)`` at every step. Each block's stored entries are one fixed linear
map of theta (the group matrices' entries times their group values, summed into
the block's pattern), so an evaluation sums them (``numpy.bincount``) where
assembling the whole matrix and slicing it sorted its entries each time: 6 ms
for the three blocks on the 96,000-DOF benchmark truss, where that took 29 ms.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ModelError
from ._parameterized import ParameterizedModel

__all__ = ["PartitionedStiffness", "group_entries"]


class PartitionedStiffness:
    """``K(theta)``'s blocks at the unmeasured (``d``) and measured (``a``) DOFs of ``model``.

    Parameters
    ----------
    model : ParameterizedModel
    measured, unmeasured : numpy.ndarray
        Disjoint DOF indices that together cover the model's DOFs.

    Examples
    --------
    >>> import numpy as np
    >>> import cvxupdate as cu
    >>> from cvxupdate.model._partitioned import PartitionedStiffness
    >>> model = cu.problems.kabe_tam().model
    >>> a, d = np.array([1, 4, 5, 6, 7]), np.array([0, 2, 3])
    >>> k_dd, k_da, k_aa = PartitionedStiffness(model, a, d).blocks(model.nominal)
    >>> k = model.stiffness().toarray()
    >>> bool(np.allclose(k_dd.toarray(), k[np.ix_(d, d)]) and np.allclose(k_da.toarray(), k[np.ix_(d, a)]))
    True
    """

    def __init__(self, model: ParameterizedModel, measured: np.ndarray, unmeasured: np.ndarray) -> None:
        rows, cols, entries, owner = model._stacked
        n = model.n_dof
        self.model = model
        local_d = _positions(unmeasured, n)
        local_a = _positions(measured, n)
        self._dd = _Block(rows, cols, entries, owner, local_d, local_d, by_columns=True)
        self._da = _Block(rows, cols, entries, owner, local_d, local_a, by_columns=False)
        self._aa = _Block(rows, cols, entries, owner, local_a, local_a, by_columns=False)

    def blocks(self, theta: np.ndarray) -> tuple[sp.csc_array, sp.csr_array, sp.csr_array]:
        """``(K_dd, K_da, K_aa)`` at ``theta`` (``K_dd`` by columns, as factorizations take it).

        Raises
        ------
        ModelError
            If ``theta`` does not have ``p`` finite entries, or an entry overflows to inf or NaN.
        """
        weights = self._weights(theta)
        return self._dd.at(weights), self._da.at(weights), self._aa.at(weights)

    def unmeasured(self, theta: np.ndarray) -> sp.csc_array:
        """``K_dd`` at ``theta`` alone."""
        return self._dd.at(self._weights(theta))

    def measured(self, theta: np.ndarray) -> sp.csr_array:
        """``K_aa`` at ``theta`` alone."""
        return self._aa.at(self._weights(theta))

    def _weights(self, theta: np.ndarray) -> np.ndarray:
        return np.append(self.model.parameters(theta), 1.0)  # the last owner is the fixed part


def group_entries(model: ParameterizedModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every group's stored entries ``(rows, cols, values, owner)``, ``owner`` the group's index: read-only
    views of the model's own stack of them, without the fixed part's (owned by ``p``, and last)."""
    rows, cols, entries, owner = model._stacked
    count = int(np.searchsorted(owner, model.n_groups))
    return rows[:count], cols[:count], entries[:count], owner[:count]


def _positions(dofs: np.ndarray, n: int) -> np.ndarray:
    """Each DOF's position in ``dofs`` (distinct indices), -1 for those not in it."""
    dofs = np.asarray(dofs, dtype=np.int64)
    position = np.full(n, -1, dtype=np.int64)
    position[dofs] = np.arange(dofs.size)
    if np.count_nonzero(position >= 0) != dofs.size:
        raise ValueError("the DOF indices of a partition must be distinct")
    return position


class _Block:
    """One block's pattern and its entries, one per pattern slot and owning group (the entries of one group
    that fall on one slot summed once, here: an evaluation then sums about one term per slot and group)."""

    def __init__(
        self,
        rows: np.ndarray,
        cols: np.ndarray,
        entries: np.ndarray,
        owner: np.ndarray,
        row_position: np.ndarray,
        col_position: np.ndarray,
        by_columns: bool,
    ) -> None:
        local_rows, local_cols = row_position[rows], col_position[cols]
        inside = (local_rows >= 0) & (local_cols >= 0)
        local_rows, local_cols, owner = local_rows[inside], local_cols[inside], owner[inside]
        n_rows, n_cols = int(np.count_nonzero(row_position >= 0)), int(np.count_nonzero(col_position >= 0))
        self.shape = (n_rows, n_cols)
        self.by_columns = by_columns
        major, minor, n_major, n_minor = (
            (local_cols, local_rows, n_cols, n_rows) if by_columns else (local_rows, local_cols, n_rows, n_cols)
        )
        n_owners = int(owner.max()) + 1 if owner.size else 1
        cell = major * n_minor + minor
        if n_major * n_minor * n_owners < 2**62:  # one sort: by slot, then owner
            merged, where = np.unique(cell * n_owners + owner, return_inverse=True)
            cells, owners = merged // n_owners, merged % n_owners
        else:  # pragma: no cover (a key would overflow: 10^7 DOFs and 10^4 groups)
            pairs, where = np.unique(np.stack([cell, owner]), axis=1, return_inverse=True)
            cells, owners = pairs
        self.entries = np.bincount(where.ravel(), weights=entries[inside], minlength=cells.size)
        self.owner = owners.astype(np.int32)
        first = np.ones(cells.size, dtype=bool)
        first[1:] = cells[1:] != cells[:-1]
        keys = cells[first]
        index_type = np.int32 if max(n_minor, keys.size) < 2**31 else np.int64
        self.slots = (np.cumsum(first) - 1).astype(index_type)
        self.indices = (keys % n_minor).astype(index_type)
        self.indptr = np.searchsorted(keys // n_minor, np.arange(n_major + 1)).astype(index_type)

    def at(self, weights: np.ndarray) -> Any:
        with np.errstate(over="ignore", invalid="ignore"):
            data = np.bincount(self.slots, weights=self.entries * weights[self.owner], minlength=self.indices.size)
        if not np.all(np.isfinite(data)):
            raise ModelError(
                "K(theta) overflows to inf or NaN: theta or the group matrices are too large; rescale them"
            )
        kind = sp.csc_array if self.by_columns else sp.csr_array
        return kind((data, self.indices, self.indptr), shape=self.shape)
