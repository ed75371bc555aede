"""The modes' dynamic condensations in a growing Galerkin subspace of the unmeasured DOFs.

The noun of the exact path's subspace elimination
(:func:`~cvxupdate.updating._dynamic_condensation.dynamic_condensation`, whose
notes give the method). With the test DOFs ``a`` and the others ``d``, each
mode's unmeasured part is sought in a subspace ``V`` of the ``d`` DOFs
(Galerkin: ``V^T D (E_a phi_i + V c_i) = 0`` with ``D = K(theta) - lambda_i M``),
so that an evaluation of the residual of the mode's dynamic condensation (the
``a`` rows of Eq. (2)) and of its exact Jacobian is a dense problem of the
subspace's size. :class:`SubspaceCondensation` holds the basis, the reduced
group matrices ``V^T K_j V`` and ``K_j,ad V`` (the operator ``K(theta)`` as a
linear combination of the groups, reduced once per growth), the one
factorization of ``K_dd`` that preconditions the growth, and the memory the
subspace may take.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from .._defaults import (
    CONDENSATION_BASIS_DROP_RTOL,
    CONDENSATION_BLOCK_BYTES,
    CONDENSATION_MEMORY_FALLBACK,
    CONDENSATION_MEMORY_FRACTION,
    CONDENSATION_POLE_RTOL,
    CONDENSATION_REORTHOGONALIZE,
    CONDENSATION_RUN_GAP,
    CONDENSATION_STRAIN_RTOL,
)
from .._linalg._scaling import safe_column_norms
from .._linalg.factorization import factorize
from ..errors import ReductionError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ..reduction._guyan import static_condensation
from ._condensation_warnings import moving_dofs

__all__ = ["CGROUP_MEMORY_LIMITS", "SubspaceCondensation", "per_block", "subspace_memory_limit"]


class SubspaceCondensation:
    """The modes' dynamic condensations in a growing Galerkin subspace of the unmeasured DOFs."""

    def __init__(self, model: ParameterizedModel, data: ModalData, reference: np.ndarray, backend: str) -> None:
        self.model, self.data = model, data
        n = model.n_dof
        self.a = data.model_dofs(n)
        self.d = np.setdiff1d(np.arange(n), self.a)
        self.phi = np.asarray(data.shapes, dtype=np.float64)  # (r, m)
        self.lam = np.asarray(data.eigenvalues, dtype=np.float64)  # (m,)
        a, d = self.a, self.d
        # The group blocks; index p is the fixed part (weight 1).
        mats = [*model.groups, model.fixed]
        self.g_dd: list[Any] = []
        # K_j,ad on the test DOFs group j couples to (a few of the r: 633 rows in all for the 101 blocks of
        # the benchmark truss at p = 100, against 30,300 for dense (p + 1, r) blocks).
        coupled_ad: list[Any] = []
        coupled_rows: list[np.ndarray] = []
        self.g_rows: list[np.ndarray] = []
        self.g_runs: list[list[tuple[int, int, int, int]]] = []
        self.g_da_rows: list[Any] = []
        kaa_phi = []
        for matrix in mats:
            csr = sp.csr_array(matrix)
            dd = csr[d][:, d] if d.size else sp.csr_array((0, 0))
            da = csr[d][:, a] if d.size else sp.csr_array((0, a.size))
            # The d rows the matrix reaches: through K_dd or through its coupling K_da to the test DOFs.
            rows = np.flatnonzero(np.diff(dd.indptr) + np.diff(da.indptr)) if d.size else np.zeros(0, dtype=int)
            self.g_rows.append(rows)
            self.g_runs.append(_runs(rows))
            self.g_dd.append(sp.csr_array(dd[rows]))
            ad = sp.csr_array(csr[a][:, d]) if d.size else sp.csr_array((a.size, 0))
            coupled = np.flatnonzero(np.diff(ad.indptr))
            coupled_rows.append(coupled)
            coupled_ad.append(sp.csr_array(ad[coupled]))
            self.g_da_rows.append(sp.csr_array(da[rows]))
            kaa_phi.append(csr[a][:, a] @ self.phi)
        self.kaa_phi = np.stack(kaa_phi)  # (p + 1, r, m): K_j,aa phi
        # Every group's rows stacked, so that one sparse product serves them all (a product per group
        # cost several times the flops in call overhead on the 100-group benchmark truss).
        self.dd_stack = sp.csr_array(sp.vstack(self.g_dd)) if d.size else None
        self.dd_offsets = np.concatenate([[0], np.cumsum([rows.size for rows in self.g_rows])])
        # The coupled rows of every group stacked: K_j,ad V is kept only there ((R, q), R = sum_j r_j), with the
        # test DOF (coupled_rows) and the group (coupled_group) of each stacked row.
        self.ad_stack = sp.csr_array(sp.vstack(coupled_ad)) if d.size else None
        self.coupled_rows = np.concatenate(coupled_rows).astype(np.intp)
        counts = np.array([rows.size for rows in coupled_rows])
        self.coupled_group = np.repeat(np.arange(len(mats)), counts)
        stacked = self.coupled_rows.size
        # sum_j w_j K_j,ad V = coupled_scatter @ (w[coupled_group] * K_ad V) (one entry per stacked row), and
        # the per-group sums of the stacked rows (coupled_sum, (p + 1) x R).
        self.coupled_scatter = sp.csc_array(
            (np.ones(stacked), self.coupled_rows, np.arange(stacked + 1)), shape=(a.size, stacked)
        )
        self.coupled_sum = sp.csr_array(
            (np.ones(stacked), self.coupled_group, np.arange(stacked + 1)), shape=(stacked, len(mats))
        ).T.tocsr()
        # The stacked rows of the groups (the fixed part's come last).
        self.coupled_free = int(np.searchsorted(self.coupled_group, len(mats) - 1))
        mass = sp.csr_array(model.mass)
        self.m_dd = sp.csr_array(mass[d][:, d]) if d.size else None
        # A lumped (diagonal) M_dd multiplies as a column of weights: faster than the sparse product, and on
        # both cores.
        self.m_dd_diagonal: np.ndarray | None = None
        if self.m_dd is not None and self.m_dd.nnz == np.count_nonzero(self.m_dd.diagonal()) == d.size:
            self.m_dd_diagonal = self.m_dd.diagonal()[:, None]
        self.m_ad = sp.csr_array(mass[a][:, d]) if d.size else None
        self.maa_phi = mass[a][:, a] @ self.phi
        # The d rows of K(theta) psi without assembling K(theta): every group's product on its rows (one sparse
        # product), scattered to the d rows weighted by its value (a matrix with one entry per stacked row).
        stacked_rows = np.concatenate(self.g_rows) if d.size else np.zeros(0, dtype=int)
        self.row_counts = np.array([rows.size for rows in self.g_rows])
        self.scatter = sp.csc_array(
            (np.ones(stacked_rows.size), stacked_rows, np.arange(stacked_rows.size + 1)),
            shape=(d.size, stacked_rows.size),
        )
        # Every group's K_j,da on its rows, stacked (as dd_stack), and M_da: the d rows of D psi for psi = [phi; 0]
        # (da_phi, mda_phi) and for the residual's duals (:meth:`dual_residual`).
        self.da_stack: Any = sp.csr_array(sp.vstack(self.g_da_rows)) if d.size else sp.csr_array((0, a.size))
        self.m_da: Any = sp.csr_array(mass[d][:, a]) if d.size else sp.csr_array((0, a.size))
        self.da_phi = self.da_stack @ self.phi
        self.mda_phi = self.m_da @ self.phi
        q0 = 0
        p1 = len(mats)
        # The element-deformation form of V^T K_j,dd V = (B_j,d V)^T diag(k_j) (B_j,d V), for a model built
        # from elements, where its elements are fewer than the rows the runs below span (fewer flops, one
        # product per group): the strains B_j,d V are kept, stacked by group, and grow with the basis.
        self.strain_b: list[Any] = []
        self.strain_k: list[np.ndarray] = []
        self.strain_offsets = np.zeros(1, dtype=int)
        if model.deformations is not None and d.size:
            span = sum(hi - lo for runs in self.g_runs[:-1] for lo, hi, _, _ in runs)
            if sum(B.shape[0] for B, _ in model.deformations) < span:
                strains = [
                    (sp.csr_array(sp.csc_array(B)[:, d]), np.asarray(k, dtype=np.float64))
                    for B, k in model.deformations
                ]
                # Only where the elements give each group's K_dd to round-off (on a random probe): the
                # residual that judges the expansions is formed from the group matrices, and a model may
                # carry element data that reproduces them only to ParameterizedModel's looser check.
                probe = np.random.default_rng(0).standard_normal((d.size, 2))
                if all(self._reproduces(j, B, k, probe) for j, (B, k) in enumerate(strains)):
                    self.strain_b = [B for B, _ in strains]
                    self.strain_k = [k[:, None] for _, k in strains]
                    self.strain_offsets = np.concatenate([[0], np.cumsum([B.shape[0] for B in self.strain_b])])
        # Column-major storage, reserved (not touched) for as many vectors as the memory limit allows, so that
        # a growth writes only its new columns: no copy of the basis or the strains, no page touched twice.
        self._strains = np.zeros((int(self.strain_offsets[-1]), q0), order="F")
        self._storage = np.zeros((d.size, q0), order="F")
        self.basis = self._storage
        self.kvv = np.zeros((p1, q0, q0))
        self.kav = np.zeros((self.coupled_rows.size, q0))  # K_j,ad V on the coupled rows, stacked
        self.mvv = np.zeros((q0, q0))
        self.mav = np.zeros((a.size, q0))
        self.kav_phi = np.zeros((p1 - 1, q0, self.lam.size))
        self.factor: Any = None
        self.backend = backend
        self._eigen: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        #: The subspace stops growing where its memory (:meth:`bytes_at`) would exceed this (bytes).
        self.memory_limit = subspace_memory_limit()
        self.condensation: Any = None
        if d.size:
            self.condensation = static_condensation(model, self.a, reference, backend=backend)
            self.factor = self.condensation.factor

    def start(self, theta_ref: np.ndarray, theta: np.ndarray, transform: np.ndarray | None = None) -> None:
        """The first subspace: the static (Guyan) expansions at ``theta_ref``, their inertia loads, and their
        change from ``theta_ref`` to ``theta`` (the start), each through the one factorization; with many
        groups Guyan's ``T`` too (``transform``, when the Guyan start formed it, is not solved again)."""
        if self.factor is None:
            return
        mass = sp.csr_array(self.model.mass)
        m, r = self.lam.size, self.a.size
        if transform is None:
            static = -self.factor.solve(self.condensation.coupling @ self.phi)  # (n_d, m)
        else:
            static = np.asarray(transform @ self.phi)[self.d]
        psi = self.shapes_from(static)
        loads = [((mass @ psi)[self.d]) * self.lam]  # the inertia loads
        if np.any(theta != theta_ref):
            loads.append(self.motion(theta_ref, theta, psi))
        # Many groups: Guyan's T too (r solves), the static duals of the residual's r rows, so that the
        # residual at the test DOFs is exact to second order in the expansions' error (goal-oriented).
        many = self.model.n_groups * m > r
        # Every vector solved (or read from T) straight into one column-major block that the growth then
        # normalizes and orthonormalizes in place: at 10^6 DOFs each (n_d, 340) array is 2.7 GB.
        vectors = np.empty((self.d.size, m * (1 + len(loads)) + (r if many else 0)), order="F")
        vectors[:, :m] = static
        column = m
        del static, psi
        for load in loads:
            column = self._solve_into(load, vectors, column)
        if many:
            if transform is None:
                column = self._solve_into(self.condensation.coupling, vectors, column)  # the sparse K_da, in blocks
            else:  # T's d rows, a block of rows at a time (np.take into this slice would copy them all first)
                step = per_block(r)
                for lo in range(0, self.d.size, step):
                    vectors[lo : lo + step, column : column + r] = transform[self.d[lo : lo + step]]
                column += r
        assert column == vectors.shape[1], "every column of the block written"
        del loads
        self.grow(vectors, overwrite=True)

    def _solve_into(self, rhs: Any, out: np.ndarray, column: int) -> int:
        """``K_dd^{-1} rhs`` into ``out``'s columns from ``column``, a block at a time; the next free column."""
        for columns, solution in self.factor.solve_blocks(rhs):
            out[:, column + columns.start : column + columns.stop] = solution
        return column + rhs.shape[1]

    def shapes_from(self, unmeasured: np.ndarray) -> np.ndarray:
        psi = np.zeros((self.model.n_dof, self.lam.size))
        psi[self.a] = self.phi
        psi[self.d] = unmeasured
        return psi

    def _reproduces(self, j: int, strain: Any, stiffness: np.ndarray, probe: np.ndarray) -> bool:
        """Whether ``strain^T diag(stiffness) strain`` acts on ``probe`` as group ``j``'s ``K_dd`` does, to
        CONDENSATION_STRAIN_RTOL of that product."""
        from_elements = strain.T @ (stiffness[:, None] * (strain @ probe))
        from_rows = np.zeros_like(from_elements)
        from_rows[self.g_rows[j]] = self.g_dd[j] @ probe
        scale = float(np.linalg.norm(from_rows))
        return float(np.linalg.norm(from_elements - from_rows)) <= CONDENSATION_STRAIN_RTOL * scale

    @property
    def size(self) -> int:
        return self.basis.shape[1]

    def bytes_at(self, q: int, strains: bool = True) -> int:
        """The memory a subspace of ``q`` vectors takes while it grows: the basis (and the element strains
        ``B_j,d V`` where they are kept, unless not ``strains``), and the reduced group matrices ``V^T K_j V``
        (``p + 1``) and ``K_j,ad V`` (on the test DOFs each group couples to), old and new side by side. The
        basis and the strains occupy only the columns written (their storage is reserved, see
        :meth:`_reserve`); a growth past the reserve copies them into a larger one, beside the old."""
        copied = self.size if q > self._storage.shape[1] else 0
        return self._resident(q, strains) + 8 * self._rows(strains) * copied

    def _rows(self, strains: bool) -> int:
        """The rows of the basis, and of the element strains where they are kept and counted."""
        return self.d.size + (int(self.strain_offsets[-1]) if strains else 0)

    def _resident(self, q: int, strains: bool) -> int:
        """The bytes of a subspace of ``q`` vectors once grown: its columns of the basis (and strains) and the
        reduced group matrices, old and new side by side, and what an evaluation holds beside them (``K_av``
        and ``M_av`` and their products with the eigenvectors, ``V^T K_j,da phi`` and the Jacobian's
        ``(p, q, m)`` terms, the reduced matrices and their eigenvectors)."""
        p1, r, m = len(self.g_dd), self.a.size, self.lam.size
        evaluation = q * (4 * r + 3 * p1 * m + 3 * q)
        return 8 * (self._rows(strains) * q + 2 * q * (p1 * q + self.coupled_rows.size) + evaluation)

    def _reserve(self, q: int) -> int:
        """The columns to reserve for the basis and the strains once ``q`` vectors outgrow the storage: four
        times ``q`` (a run's subspace seldom grows more than that past its first), at most what fits in the
        memory limit without the strains (which may be dropped to grow on) and ``n_d``, at least ``q`` (and 64
        more, for the growths before the loop, which are not checked). Reserved columns that are never
        written are never resident where memory is committed lazily (Linux, macOS); the factor of four
        bounds what a system that commits at once (Windows) reserves."""
        top = max(self.d.size, q)
        fits, above = q, min(top, max(4 * q, q + 256)) + 1  # _resident(fits) <= limit (or fits == q)
        while above - fits > 1:
            middle = (fits + above) // 2
            if self._resident(middle, strains=False) > self.memory_limit:
                above = middle
            else:
                fits = middle
        return max(fits, min(top, q + 64))

    def grow(self, vectors: np.ndarray | list[np.ndarray], overwrite: bool = False) -> int:
        """Add the new directions of ``vectors`` (d rows; or a list of such blocks, side by side) to the basis;
        return how many were added. With ``overwrite``, a column-major ``vectors`` (one block) is the
        workspace: normalized and orthonormalized in place, its contents lost."""
        blocks = [vectors] if isinstance(vectors, np.ndarray) else list(vectors)
        blocks = [block[:, None] if block.ndim == 1 else block for block in blocks]
        norms = np.concatenate([np.sqrt(np.einsum("ij,ij->j", block, block)) for block in blocks])
        keep = (norms > 0) & np.isfinite(norms)
        if not np.any(keep):
            return 0
        basis = self.basis
        if overwrite and len(blocks) == 1 and blocks[0].flags.f_contiguous:
            w = blocks[0]
            kept_columns = np.flatnonzero(keep)
            for position, index in enumerate(kept_columns.tolist()):  # the kept columns moved left, in place
                if position != index:
                    w[:, position] = w[:, index]
            w = w[:, : kept_columns.size]
            w /= norms[keep]
        else:
            # The kept columns at unit length in one column-major array, written once (no stacked copy first;
            # the products below are twice as fast on it as on a row-major one).
            w = np.empty((self.d.size, int(np.count_nonzero(keep))), order="F")
            column = first = 0
            for block in blocks:
                kept, scale = keep[first : first + block.shape[1]], norms[first : first + block.shape[1]]
                count = int(np.count_nonzero(kept))
                if count:
                    source = block if count == kept.size else block[:, kept]
                    np.divide(source, scale[kept], out=w[:, column : column + count])
                column, first = column + count, first + block.shape[1]
        del blocks
        for _ in range(2 if basis.shape[1] else 0):  # classical Gram-Schmidt, twice, in place
            w -= basis @ (basis.T @ w)
        # The new directions from the small Gram matrix (an SVD of w without its tall factor), twice.
        values, vectors_ = np.linalg.eigh(w.T @ w)
        singular = np.sqrt(np.maximum(values, 0.0))
        kept = singular > CONDENSATION_BASIS_DROP_RTOL
        rank = int(np.count_nonzero(kept))
        if rank == 0:
            return 0
        # In place, by row blocks: no second (n_d, k) array (the first subspace's 340 columns take 2.7 GB at
        # 10^6 DOFs).
        new = _times_in_place(w, vectors_[:, kept] / singular[kept])
        if basis.shape[1] and singular[kept].min() < CONDENSATION_REORTHOGONALIZE:
            # Dividing by a small singular value amplified the round-off left along the basis: once more.
            new -= basis @ (basis.T @ new)
        values, vectors_ = np.linalg.eigh(new.T @ new)
        kept = values > 0.25  # the unit directions lost less than half their length to the first pass's round-off
        rank = int(np.count_nonzero(kept))
        if rank == 0:
            return 0
        new = _times_in_place(new, vectors_[:, kept] / np.sqrt(values[kept]))
        q_old = self.size
        full = self._append(new)
        q = full.shape[1]
        p1 = len(self.g_dd)
        kvv = np.empty((p1, q, q))
        kvv[:, :q_old, :q_old] = self.kvv
        # V^T K_j,dd new for every group, run by run of the rows it reaches (nearly contiguous ranges): views
        # of the basis (no copy of it) times the group's product padded to each range.
        coupled = _sparse_times(self.ad_stack, new)  # K_j,ad new on the coupled rows (R, rank)
        strains = self._append_strains(new, q_old, q) if self.strain_b else None
        # Every group's K_j,dd new on its rows (one stacked product); with the strains only the fixed part's.
        products = _sparse_times(self.dd_stack, new) if strains is None else None
        for j in range(p1):
            if strains is not None and j < p1 - 1:
                rows = slice(self.strain_offsets[j], self.strain_offsets[j + 1])
                block = strains[rows].T @ (self.strain_k[j] * strains[rows, q_old:])
                kvv[j, :, q_old:] = block
                kvv[j, q_old:, :] = block.T
                continue
            if products is None:
                product = _sparse_times(self.g_dd[j], new)
            else:
                product = products[self.dd_offsets[j] : self.dd_offsets[j + 1]]
            block = np.zeros((q, rank))
            for lo, hi, first, last in self.g_runs[j]:
                padded = np.zeros((hi - lo, rank))
                padded[self.g_rows[j][first:last] - lo] = product[first:last]
                block += full[lo:hi].T @ padded
            kvv[j, :, q_old:] = block
            kvv[j, q_old:, :] = block.T
        block = self._mass_products(full, new)
        mvv = np.empty((q, q))
        mvv[:q_old, :q_old] = self.mvv
        mvv[:, q_old:] = block
        mvv[q_old:, :] = block.T
        self.mav = np.hstack([self.mav, _sparse_times(self.m_ad, new)])
        self.kvv, self.kav, self.mvv = kvv, np.hstack([self.kav, coupled]), mvv
        self._eigen = None  # the reduced matrices changed
        # (p, q, m): V^T K_j,da phi, new rows only: per group, the sum over its coupled rows s of new_s^T phi_s
        added = np.empty((p1 - 1, rank, self.lam.size))
        for i in range(self.lam.size):  # mode by mode: no (R, rank, m) workspace
            added[:, :, i] = (self.coupled_sum @ (coupled * self.phi[self.coupled_rows, i][:, None]))[:-1]
        self.kav_phi = np.concatenate([self.kav_phi, added], axis=1)
        return rank

    def compress(self, theta: np.ndarray, coefficients: np.ndarray, keep: int) -> np.ndarray | None:
        """Restart the subspace in place on the span of the expansions (``coefficients``, (q, m)) and the
        ``keep`` lowest Ritz vectors of the model with the test DOFs fixed at ``theta``; the map ``Y`` (q, k)
        from the old coefficients to the new (``Y^T c``), or None where the subspace is left as it was.

        The new basis is ``V Y`` with ``Y`` an orthonormal basis of those coefficient vectors, written over
        the old basis's first columns a block of rows at a time (no second basis), and every reduced matrix
        is transformed, not formed again (``Y^T (V^T K_j V) Y``): no sparse product, no solve. The
        expansions at ``theta`` are the same in the compressed subspace (each mode's Galerkin solution lies
        in it, so it is the Galerkin solution there too), and the fixed-interface modes that the
        preconditioner ``K_ref^{-1}`` resolves worst (the lowest: the expansions converge by about
        ``lambda_max / mu`` per growth) are kept converged, deflated, where a plain restart would build
        them again.
        """
        q = self.size
        kvv = np.tensordot(np.append(theta, 1.0), self.kvv, axes=1)
        try:
            _, ritz = scipy.linalg.eigh(kvv, self.mvv, subset_by_index=[0, min(keep, q) - 1])
        except (ValueError, np.linalg.LinAlgError):
            return None
        kept = np.hstack([coefficients, ritz])
        left, singular, _ = np.linalg.svd(kept / safe_column_norms(kept), full_matrices=False)  # unit columns
        y = left[:, singular > CONDENSATION_BASIS_DROP_RTOL * singular[0]]
        if y.shape[1] >= q:
            return None
        self.basis = _times_in_place(self._storage[:, :q], y)
        if self.strain_b:
            _times_in_place(self._strains[:, :q], y)
        self.kvv = np.stack([y.T @ block @ y for block in self.kvv])
        self.kvv = 0.5 * (self.kvv + self.kvv.transpose(0, 2, 1))
        mvv = y.T @ self.mvv @ y
        self.mvv = 0.5 * (mvv + mvv.T)
        self.kav, self.mav = self.kav @ y, self.mav @ y
        self.kav_phi = np.einsum("qk,pqm->pkm", y, self.kav_phi)
        self._eigen = None
        return y

    def drop_strains(self) -> None:
        """Form the reduced group matrices from the groups' rows from now on, and free the element strains."""
        self.strain_b, self.strain_k = [], []
        self.strain_offsets = np.zeros(1, dtype=int)
        self._strains = np.zeros((0, 0), order="F")

    def _append_strains(self, new: np.ndarray, q_old: int, q: int) -> np.ndarray:
        """The element strains ``B_j,d V`` of every group (stacked) with the new vectors' appended; their view."""
        if q > self._strains.shape[1]:
            storage = np.empty((self._strains.shape[0], self._storage.shape[1]), order="F")  # the basis's capacity
            storage[:, :q_old] = self._strains[:, :q_old]
            self._strains = storage
        # Group by group (one stacked product was 2.5 times slower on the benchmark truss: its 400 MB result
        # fresh, then transposed into the column-major storage), a few row-major columns of ``new`` at a time.
        step = per_block(new.shape[0])
        for lo in range(0, new.shape[1], step):
            columns = np.ascontiguousarray(new[:, lo : lo + step])
            for j, B in enumerate(self.strain_b):
                rows = slice(self.strain_offsets[j], self.strain_offsets[j + 1])
                self._strains[rows, q_old + lo : q_old + lo + columns.shape[1]] = B @ columns
        return self._strains[:, :q]

    def _append(self, new: np.ndarray) -> np.ndarray:
        """Put ``new`` after the basis's columns (in the reserved storage, reserving more where it is full);
        return the basis view."""
        q_old, q = self.size, self.size + new.shape[1]
        if q > self._storage.shape[1]:
            storage = np.empty((self.d.size, self._reserve(q)), order="F")
            storage[:, :q_old] = self.basis
            self._storage = storage
        self._storage[:, q_old:q] = new
        self.basis = self._storage[:, :q]
        return self.basis

    def evaluate(self, theta: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, Any, np.ndarray] | None:
        """The residual e (r m,), its exact Jacobian (r m, p; None unless ``jacobian``, except with every
        DOF measured, where it is the constant one) and the coefficients c (q, m); None at a pole."""
        w = np.append(theta, 1.0)
        p, m = theta.size, self.lam.size
        kaa_phi = np.tensordot(w, self.kaa_phi, axes=1)  # (r, m)
        if self.size == 0:  # every DOF measured: e is linear in theta
            errors = kaa_phi - self.maa_phi * self.lam
            linear = np.concatenate([self.kaa_phi[:p, :, i].T for i in range(m)])
            return errors.T.ravel(), linear, np.zeros((0, m))
        kav = self.coupled_scatter @ (w[self.coupled_group][:, None] * self.kav)  # (r, q): K_av(theta)
        # One generalized eigendecomposition (Kvv, Mvv) = (X, mu) serves every mode:
        # (Kvv - lambda_i Mvv)^{-1} = X diag(1 / (mu - lambda_i)) X^T.
        reduced = self._reduced_modes(theta)
        if reduced is None:
            return None
        mu, x = reduced
        gaps = self._gaps(mu)
        if gaps is None:
            return None
        inverse = 1.0 / gaps
        kav_x, mav_x = kav @ x, self.mav @ x  # (r, q)
        # b_i = (Kav - lambda_i Mav)^T phi_i in the eigenbasis: X^T b_i
        b = kav_x.T @ self.phi - (mav_x.T @ self.phi) * self.lam  # (q, m)
        coefficients_x = -b * inverse  # X^{-1} c_i
        c = x @ coefficients_x  # (q, m)
        h_c = kav_x @ coefficients_x - (mav_x @ coefficients_x) * self.lam  # (r, m): H_i c_i
        errors = kaa_phi - self.maa_phi * self.lam + h_c
        if not jacobian:
            return errors.T.ravel(), None, c
        r, q = self.a.size, self.size
        g_a = self.kaa_phi[:p].copy()  # (p, r, m): K_j,aa phi + K_j,av c, the latter on each group's coupled rows
        free = self.coupled_free
        g_a[self.coupled_group[:free], self.coupled_rows[:free]] += self.kav[:free] @ c
        g_v = self.kav_phi + (self.kvv[:p].reshape(p * q, q) @ c).reshape(p, q, m)  # (p, q, m)
        # D_i X^T g_v for every group and mode in one product: (q, p, m)
        g_vx = (x.T @ g_v.transpose(1, 0, 2).reshape(q, p * m)).reshape(q, p, m) * inverse[:, None, :]
        derivative = np.empty((m, r, p))
        for i, eigenvalue in enumerate(self.lam):
            h_x = kav_x - eigenvalue * mav_x
            derivative[i] = g_a[:, :, i].T - h_x @ g_vx[:, :, i]
        return errors.T.ravel(), derivative.reshape(m * self.a.size, p), c

    def dual_residual(self, theta: np.ndarray, errors: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The duals of the gradient in the subspace and their residuals in the full model.

        The gradient of ``sum_i ||e_i||^2 / 2`` along group ``j`` is
        ``sum_i e_i^T [K_j psi_i]_a - z_i^T [K_j psi_i]_d`` with the dual
        ``z_i = D_dd^{-1} D_da e_i`` (the adjoint of the expansion, ``D = K(theta) - lambda_i M``).
        The Galerkin Jacobian of :meth:`evaluate` gives that gradient exactly
        wherever the subspace holds the expansions and the duals; where the
        residual is not zero (noisy modes, a local minimum) a subspace that
        misses the duals lets Gauss-Newton settle where its own gradient, not
        the true one, vanishes.

        Returns
        -------
        (z, residual) or None
            The Galerkin duals ``V y_i``, ``V^T D_dd V y_i = V^T D_da e_i``
            (n_d, m), and ``D_dd z_i - D_da e_i`` (n_d, m), zero for the exact
            duals; None at a pole of the reduced model or with every DOF measured.
        """
        if self.size == 0:
            return None
        w = np.append(theta, 1.0)
        residuals = errors.reshape(self.lam.size, self.a.size).T  # (r, m)
        reduced = self._reduced_modes(theta)
        gaps = None if reduced is None else self._gaps(reduced[0])
        if reduced is None or gaps is None:
            return None
        x = reduced[1]
        kav = self.coupled_scatter @ (w[self.coupled_group][:, None] * self.kav)  # (r, q)
        loads_x = x.T @ (kav.T @ residuals) - (x.T @ (self.mav.T @ residuals)) * self.lam  # X^T V^T D_da e_i
        duals = self.basis @ (x @ (loads_x / gaps))
        coupling = self.scatter @ (np.repeat(w, self.row_counts)[:, None] * (self.da_stack @ residuals))
        return duals, self.apply_dynamic(theta, duals) - (coupling - (self.m_da @ residuals) * self.lam)

    def _reduced_modes(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The eigenpairs ``(mu, X)`` of the reduced model with the test DOFs fixed, ``(V^T K(theta) V, V^T M V)``
        (``X`` M-orthonormal): the last ones formed when they were at ``theta`` in this subspace, else solved
        and kept; None where they are not finite or ``V^T M V`` is not definite to round-off."""
        last = self._eigen
        if last is not None and last[1].size == self.size and np.array_equal(last[0], theta):
            return last[1], last[2]
        try:
            mu, x = scipy.linalg.eigh(np.tensordot(np.append(theta, 1.0), self.kvv, axes=1), self.mvv)
        except (ValueError, np.linalg.LinAlgError):
            return None
        self._eigen = (theta.copy(), mu, x)
        return mu, x

    def _gaps(self, mu: np.ndarray) -> np.ndarray | None:
        """``mu_k - lambda_i`` (q, m); None at a pole: a measured eigenvalue within CONDENSATION_POLE_RTOL of
        an eigenvalue of the reduced model with the test DOFs fixed."""
        gaps = mu[:, None] - self.lam[None, :]
        scale = max(float(np.abs(mu).max()), float(self.lam.max()), np.finfo(float).tiny)
        return None if np.any(np.abs(gaps) <= CONDENSATION_POLE_RTOL * scale) else gaps

    def residual_scale(self, theta: np.ndarray) -> float:
        """``||K_aa(theta) phi||``: the size of the residual's terms (its round-off and its relative size are
        fractions of it)."""
        return float(np.linalg.norm(np.tensordot(np.append(theta, 1.0), self.kaa_phi, axes=1)))

    def fixed_interface(self, theta: np.ndarray, below: float) -> tuple[np.ndarray, np.ndarray]:
        """The Ritz values, over the highest measured eigenvalue, of the model with the test DOFs fixed,
        ``(K_dd(theta), M_dd)``, in the subspace (each at least the true eigenvalue of its rank: Courant-Fischer),
        and, for those below ``below``, the model DOFs at which the Ritz vectors move most (each once).
        None of either where the subspace is empty or ``V^T M V`` is not definite to round-off."""
        if self.size == 0:
            return np.zeros(0), np.zeros(0, dtype=int)
        reduced = self._reduced_modes(theta)
        if reduced is None:  # not finite, or V^T M V not definite to round-off
            return np.zeros(0), np.zeros(0, dtype=int)
        values, vectors = reduced
        ratios = values / float(self.lam.max())
        return ratios, moving_dofs(self.basis @ vectors[:, ratios < below], self.d)

    def refactor(self, theta: np.ndarray) -> bool:
        """Factor K_dd at ``theta`` for the later preconditioned residuals (kept only where definite)."""
        try:
            self.factor = factorize(self.model.stiffness(theta)[self.d][:, self.d], self.backend)
        except ReductionError:
            return False
        return True

    def shapes(self, coefficients: np.ndarray) -> np.ndarray:
        """The expanded modes psi (n, m)."""
        psi = np.zeros((self.model.n_dof, self.lam.size))
        psi[self.a] = self.phi
        if self.size:
            psi[self.d] = self.basis @ coefficients
        return psi

    def motion(self, previous: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """``[(K(theta) - K(previous)) psi_i]_d`` (n_d, m): the load that moves the expansions along the last step."""
        return self.derivative_load(theta - previous, psi)

    def derivative_load(self, direction: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """``[(sum_j direction_j K_j) psi_i]_d`` (n_d, m): minus ``D_dd`` times the expansions' derivative along
        ``direction`` (their change for a unit step along it, ``D_dd du_i = -[dK psi_i]_d``)."""
        return self._stiffness_rows(np.append(direction, 0.0), psi[self.d], coupled=True)

    def relative(self, correction: np.ndarray, psi: np.ndarray) -> float:
        """The largest ``||correction_i|| / ||u_i||``: the relative error of the expansions."""
        unmeasured = np.linalg.norm(psi[self.d], axis=0)
        return float(np.max(np.linalg.norm(correction, axis=0) / np.where(unmeasured > 0, unmeasured, 1.0)))

    def apply_dynamic(self, theta: np.ndarray, unmeasured: np.ndarray) -> np.ndarray:
        """``D_dd(theta, lambda_i) w_i`` for each column ``w_i`` (n_d, m)."""
        stiffness_part = self._stiffness_rows(np.append(theta, 1.0), unmeasured, coupled=False)
        return stiffness_part - self.mass_dd(unmeasured) * self.lam

    def _mass_products(self, basis: np.ndarray, new: np.ndarray) -> np.ndarray:
        """``basis^T M_dd new``; with a lumped ``M_dd`` a block of rows at a time (no ``(n_d, k)`` workspace)."""
        if self.m_dd_diagonal is None:
            return basis.T @ self.mass_dd(new)
        out = np.zeros((basis.shape[1], new.shape[1]))
        rows = per_block(new.shape[1])
        for lo in range(0, new.shape[0], rows):
            out += basis[lo : lo + rows].T @ (self.m_dd_diagonal[lo : lo + rows] * new[lo : lo + rows])
        return out

    def mass_dd(self, vectors: np.ndarray) -> np.ndarray:
        """``M_dd vectors`` (n_d, k)."""
        return self.m_dd_diagonal * vectors if self.m_dd_diagonal is not None else _sparse_times(self.m_dd, vectors)

    def unmeasured_residual(self, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """The full model's d rows ``[(K - lambda_i M) psi_i]_d`` (n_d, m), zero for the exact expansions."""
        unmeasured = psi[self.d]
        stiffness_part = self._stiffness_rows(np.append(theta, 1.0), unmeasured, coupled=True)
        return stiffness_part - (self.mass_dd(unmeasured) + self.mda_phi) * self.lam

    def _stiffness_rows(self, weights: np.ndarray, unmeasured: np.ndarray, coupled: bool) -> np.ndarray:
        """``sum_j weights_j [K_j psi]_d`` (n_d, m) for ``psi = [phi; unmeasured]`` (``[0; unmeasured]`` unless
        ``coupled``), the fixed part's weight last: every group's rows in one stacked product, each weighted
        by its value and scattered to the d rows."""
        stacked = self.dd_stack @ unmeasured
        if coupled:
            stacked = stacked + self.da_phi
        return self.scatter @ (np.repeat(weights, self.row_counts)[:, None] * stacked)


def subspace_memory_limit() -> float:
    """The most memory the exact path's subspace may take, in bytes.

    Returns
    -------
    float
        CONDENSATION_MEMORY_FRACTION of the machine's physical memory, or of its
        control group's limit where that is lower; CONDENSATION_MEMORY_FALLBACK
        where neither is known.
    """
    try:
        physical = float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        physical = 0.0
    for path in CGROUP_MEMORY_LIMITS:  # a container's own limit, where it is lower
        try:
            with open(path) as file:
                value = file.read().strip()
        except OSError:
            continue
        if value.isdigit() and 0 < int(value) < (physical or float("inf")):
            physical = float(value)
    return CONDENSATION_MEMORY_FRACTION * physical if physical > 0 else float(CONDENSATION_MEMORY_FALLBACK)


#: Where Linux says how much memory the process's control group may take (cgroup v2, then v1).
CGROUP_MEMORY_LIMITS = ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes")


def per_block(length: int) -> int:
    """How many float64 vectors of ``length`` entries (columns of that many rows, or rows of that many
    columns) fit in CONDENSATION_BLOCK_BYTES; at least one."""
    return max(1, CONDENSATION_BLOCK_BYTES // (8 * max(length, 1)))


def _sparse_times(matrix: Any, dense: np.ndarray) -> np.ndarray:
    """``matrix @ dense`` for a sparse ``matrix``: a block that is not row-major a few columns at a time (SciPy's
    product would copy it whole into a row-major one first: 2.7 GB at 10^6 DOFs for the first subspace)."""
    if dense.flags.c_contiguous:
        return matrix @ dense
    out = np.empty((matrix.shape[0], dense.shape[1]))
    # The chunk's row-major copy is bounded (its product has the matrix's rows: a few times more for the stacked
    # group rows); bounding the product too made the row form one matrix pass per column at 10^6 DOFs.
    step = per_block(dense.shape[0])
    for lo in range(0, dense.shape[1], step):
        out[:, lo : lo + step] = matrix @ np.ascontiguousarray(dense[:, lo : lo + step])
    return out


def _times_in_place(w: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``w @ matrix`` written over ``w``'s first columns (``matrix`` has at most as many columns as ``w``), a
    block of rows at a time (each row of the product needs only its own row of ``w``); that view."""
    width = matrix.shape[1]
    rows = per_block(w.shape[1])
    for lo in range(0, w.shape[0], rows):
        w[lo : lo + rows, :width] = w[lo : lo + rows] @ matrix
    return w[:, :width]


def _runs(rows: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Split sorted ``rows`` into runs whose gaps are at most CONDENSATION_RUN_GAP rows.

    Returns ``(lo, hi, first, last)`` per run: the range ``lo:hi`` of rows it
    spans and the slice ``first:last`` of ``rows`` it holds.
    """
    if rows.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(rows) > CONDENSATION_RUN_GAP) + 1
    starts = np.concatenate([[0], breaks])
    ends = np.concatenate([breaks, [rows.size]])
    return [(int(rows[a]), int(rows[b - 1]) + 1, int(a), int(b)) for a, b in zip(starts, ends, strict=True)]
