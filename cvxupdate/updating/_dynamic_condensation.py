"""The exact path for incomplete DOFs: each mode's dynamic condensation, one factorization for all.

With the test DOFs ``a`` and the others ``d``, an exact mode satisfies
``(K(theta) - lambda_i M) psi_i = 0`` with ``psi_i = [phi_a,i; u_i]``. Its ``d``
rows fix the unmeasured part, ``u_i = -D_dd^{-1} D_da phi_a,i`` with
``D = K(theta) - lambda_i M`` (the dynamic, frequency-dependent expansion), and
its ``a`` rows leave the residual of the mode's own dynamic condensation

    e_i(theta) = (D_aa - D_ad D_dd^{-1} D_da) phi_a,i,

zero at the exact parameters: no reduction error. The method minimizes
``sum_i ||e_i(theta)||^2`` by bounded Gauss-Newton with the exact Jacobian of
``e_i``.

Forming ``D_dd^{-1}`` for every mode and every trial ``theta`` would need one
factorization each. Instead the unmeasured parts are sought in a subspace
``V`` of the ``d`` DOFs (Galerkin: ``V^T D (E_a phi_i + V c_i) = 0``), which
makes every evaluation a dense problem of the subspace's size, and the
subspace is grown until it holds the exact expansions: after each reduced
solve the full model's ``d`` rows leave the residuals ``rho_i``, and the
preconditioned residuals ``K_dd(theta_ref)^{-1} rho_i`` (one block solve with
the one factorization, at the nominal values moved into the bounds) join
``V`` (a block Davidson iteration). The subspace starts from the static and
inertia-loaded Guyan expansions of the measured modes, so the first reduced
fit already improves on Guyan's TAM; it holds the fixed-interface modes inside
or below the measured band after a few steps (their residual components grow
until they are taken in). The Gauss-Newton iteration is inexact: a step is
taken only where the subspace holds the expansions to a fraction of the last
step over the Jacobian's condition number (the factor by which their error
enters theta), and the subspace grows first where it does not, and after
each step (by the expansions' change along it) unless the expansions have
converged or the trust region is shrunk after an undone step. Where the model
with the test DOFs fixed resonates just above the band the subspace also grows
before each step, by the expansions' derivatives along the Jacobian's weakest
directions: there the residual in the subspace is right before its Jacobian
is, and a Jacobian wrong along a weak direction gives a wrong step. The iteration
stops when the steps fall to ``tol`` and the preconditioned residuals, the
error of the expansions, to round-off. Only the nominal
``K_dd`` is ever factored: a trial ``theta`` needs no definiteness, only a
nonsingular reduced ``V^T D V`` (a trial at a pole is refused and the step
shortened).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from .._defaults import (
    CONDENSATION_BASIS_DROP_RTOL,
    CONDENSATION_BLOCK_BYTES,
    CONDENSATION_EXPANSION_RTOL,
    CONDENSATION_FORCING,
    CONDENSATION_KRYLOV_STEPS,
    CONDENSATION_MEMORY_FALLBACK,
    CONDENSATION_MEMORY_FRACTION,
    CONDENSATION_MIN_TRUST,
    CONDENSATION_NEAR_BAND,
    CONDENSATION_POLE_RTOL,
    CONDENSATION_REORTHOGONALIZE,
    CONDENSATION_RESIDUAL_ROUNDOFF,
    CONDENSATION_RESTART_KEEP,
    CONDENSATION_ROUNDOFF,
    CONDENSATION_RUN_GAP,
    CONDENSATION_STAGNATION,
    CONDENSATION_START_RTOL,
    CONDENSATION_START_STEPS,
    CONDENSATION_STRAIN_RTOL,
    CONDENSATION_THETA_RTOL,
    CONDENSATION_TRUST,
    CONDENSATION_WEAK_BAND,
    CONDENSATION_WEAK_DIRECTIONS,
    DYNAMIC_RESIDUAL_ACTIVE_RTOL,
    REDUCTION_ERROR_WARN,
)
from .._linalg._gauss_newton import bounded_gauss_newton_step
from .._linalg._scaling import safe_column_norms
from .._linalg.factorization import factorize
from ..errors import DataError, IdentifiabilityError, OptionError, ReductionError, SolverError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction
from ..reduction._guyan import static_condensation
from ..result import MAX_ITER, OPTIMAL, STALLED, IterationRecord, UpdateResult, group_result, relative_change
from ..solvers._solve import solve
from ..solvers.bounds import Bounds, resolve_bounds, snap_to_bounds, value_tolerance
from ..system._build import build_system
from ..system._identifiability import diagnose_matrix
from ..system._linear_system import LinearSystem
from ._condensation_warnings import fixed_interface_warnings, residual_warnings, stop_warnings
from ._direct_condensation import at_box_edge, direct_condensation
from ._dynamic_residual import bounded_descent, residual_cost
from .iterated import check_iteration

__all__ = [
    "DYNAMIC_CONDENSATION",
    "DYNAMIC_REDUCTION",
    "check_dynamic_options",
    "choose_elimination",
    "dynamic_condensation",
    "reduction_error",
    "with_reduction_error",
]

#: The ``reduction=`` name of the exact path in :func:`cvxupdate.update`.
DYNAMIC_REDUCTION = "dynamic"

#: The method name the exact path's results carry.
DYNAMIC_CONDENSATION = "dynamic-condensation"

#: The ``elimination=`` choices of the exact path: chosen by the problem's shape, the Galerkin subspace, or a
#: factorization per mode.
ELIMINATIONS = ("auto", "subspace", "direct")


def choose_elimination(elimination: str, n_groups: int, n_test_dofs: int) -> str:
    """The elimination ``elimination="auto"`` stands for: ``"direct"`` with at least as many groups as test
    DOFs (``p >= r``), else ``"subspace"``.

    On the benchmark truss with r = 300 (RESULTS.md, "Many groups: which elimination") the subspace's
    steps crept at p = 300 (23 steps, 6 times the direct elimination's time at 9,600 DOFs) and did not
    reach the answer at p = 1000, where the direct elimination, whose cost per step does not grow with
    ``p``, converged in 6; at p = 6 and 100 on 96,000 DOFs the subspace took a fifth to a third of its
    time (on 9,600 DOFs, where factorizations are cheap, the direct elimination was the faster from p = 100).
    """
    if elimination != "auto":
        return elimination
    return "direct" if n_groups >= n_test_dofs else "subspace"


class _Condensation:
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
        self.da_phi = sp.vstack(self.g_da_rows) @ self.phi if d.size else np.zeros((0, self.lam.size))
        self.mda_phi = mass[d][:, a] @ self.phi if d.size else np.zeros((0, self.lam.size))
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
                step = _per_block(r)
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
        step = _per_block(new.shape[0])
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
        kvv = np.tensordot(w, self.kvv, axes=1)
        kav = self.coupled_scatter @ (w[self.coupled_group][:, None] * self.kav)  # (r, q): K_av(theta)
        # One generalized eigendecomposition (Kvv, Mvv) = (X, mu) serves every mode:
        # (Kvv - lambda_i Mvv)^{-1} = X diag(1 / (mu - lambda_i)) X^T.
        try:
            mu, x = scipy.linalg.eigh(kvv, self.mvv, check_finite=True)
        except (ValueError, np.linalg.LinAlgError):
            return None
        self._eigen = (theta.copy(), mu, x)  # the last evaluation's, for fixed_interface at the same theta
        gaps = mu[:, None] - self.lam[None, :]  # (q, m)
        scale = max(float(np.abs(mu).max()), float(self.lam.max()), np.finfo(float).tiny)
        if np.any(np.abs(gaps) <= CONDENSATION_POLE_RTOL * scale):
            return None  # a measured eigenvalue on an eigenvalue of the reduced model with the test DOFs fixed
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
        last = self._eigen
        if last is not None and last[1].size == self.size and np.array_equal(last[0], theta):
            values, vectors = last[1], last[2]  # the last evaluation solved this eigenproblem
        else:
            kvv = np.tensordot(np.append(theta, 1.0), self.kvv, axes=1)
            try:
                values, vectors = scipy.linalg.eigh(kvv, self.mvv)
            except (ValueError, np.linalg.LinAlgError):  # not finite, or V^T M V not definite to round-off
                return np.zeros(0), np.zeros(0, dtype=int)
        ratios = values / float(self.lam.max())
        near = ratios < below
        peaks = np.argmax(np.abs(self.basis @ vectors[:, near]), axis=0) if np.any(near) else np.zeros(0, dtype=int)
        return ratios, self.d[list(dict.fromkeys(peaks.tolist()))]  # each DOF once, lowest mode first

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
        rows = _per_block(new.shape[1])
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


def _per_block(length: int) -> int:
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
    step = _per_block(dense.shape[0])
    for lo in range(0, dense.shape[1], step):
        out[:, lo : lo + step] = matrix @ np.ascontiguousarray(dense[:, lo : lo + step])
    return out


def _times_in_place(w: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``w @ matrix`` written over ``w``'s first columns (``matrix`` has at most as many columns as ``w``), a
    block of rows at a time (each row of the product needs only its own row of ``w``); that view."""
    width = matrix.shape[1]
    rows = _per_block(w.shape[1])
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


@dataclasses.dataclass
class _Outer:
    """Bookkeeping of the subspace iterations."""

    #: The subspace stops growing where its memory (:meth:`_Condensation.bytes_at`) would exceed this.
    memory_limit: float
    sizes: list[int] = dataclasses.field(default_factory=list)
    expansion_errors: list[float] = dataclasses.field(default_factory=list)
    thetas: list[np.ndarray] = dataclasses.field(default_factory=list)
    rejected: int = 0
    #: What the growth that was not made would have needed (0: none was refused).
    memory_needed: int = 0
    #: The subspace size at which the element strains were dropped to stay within the limit (0: never).
    strains_dropped_at: int = 0
    #: The subspace sizes at which it was compressed to stay within the limit, and its size after the last.
    compressions: list[int] = dataclasses.field(default_factory=list)
    compressed_at: int = 0


def dynamic_condensation(
    model: ParameterizedModel,
    data: ModalData,
    *,
    bounds: Bounds = None,
    tol: float = 1e-10,
    max_iter: int = 50,
    backend: str = "auto",
    refactor: bool = True,
    elimination: str = "auto",
) -> UpdateResult:
    """Update ``theta`` from incomplete modes without reduction error: the exact path for incomplete DOFs.

    Minimizes ``sum_i ||(D_aa - D_ad D_dd^{-1} D_da) phi_a,i||^2`` with
    ``D = K(theta) - lambda_i M``: the residual of Eq. (2) at the test DOFs
    once the unmeasured DOFs are eliminated exactly (each mode's dynamic
    condensation), by bounded Gauss-Newton with the exact Jacobian, in a
    subspace of the unmeasured DOFs grown by preconditioned residuals until it
    holds the exact expansions (see the module's notes). One factorization
    of ``K_dd`` at the nominal values (moved into the bounds), and one at the
    first step, serve every mode and every iteration. With at least as many
    groups as test DOFs (``elimination="auto"``) or ``elimination="direct"``
    each mode's block is factored per evaluation instead
    (:func:`~cvxupdate.updating._direct_condensation.direct_condensation`,
    whose result's details are listed there). With exact modes the
    exact ``theta`` makes the residual zero; with noisy modes no reduction
    error enters. Reached as
    ``cu.update(model, data, reduction="dynamic")``.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Measured shapes at any subset of DOFs and their eigenvalues.
    bounds : None or (lower, upper)
        Held in every Gauss-Newton step.
    tol : float, default 1e-10
        Stop a Gauss-Newton run when the relative change of theta falls to
        ``tol``.
    max_iter : int, default 50
        At most this many Gauss-Newton steps, and this many growths of the
        subspace.
    backend : str, default "auto"
        The factorization of ``K_dd`` (:func:`cvxupdate.factorize`).
    refactor : bool, default True
        Factor ``K_dd`` once more after the first step (a better preconditioner:
        its quality is the distance of theta from the factored values); kept
        only where that ``K_dd`` is positive definite.
    elimination : {"auto", "subspace", "direct"}, default "auto"
        ``"subspace"``: the unmeasured DOFs in the growing Galerkin subspace
        (above). ``"direct"``: one factorization of ``K_dd - lambda_i M_dd``
        per mode and evaluation, and the exact Jacobian by adjoint solves
        (:func:`~cvxupdate.updating._direct_condensation.direct_condensation`):
        the path for hundreds of groups, whose cost per step does not grow
        with ``p``. ``"auto"``: ``"direct"`` with at least as many groups as
        test DOFs (``p >= r``), else ``"subspace"`` (:func:`choose_elimination`); the
        result's ``details["elimination"]`` says which ran.

    Returns
    -------
    UpdateResult
        The subspace path's (the direct elimination's:
        :func:`~cvxupdate.updating._direct_condensation.direct_condensation`):
        ``method="dynamic-condensation"``, ``system=None``;
        ``details["elimination"]`` ``"subspace"`` (``"none"`` with every DOF
        measured, where ``e`` is linear in theta); ``residual_norm``
        is ``sqrt(sum_i ||e_i||^2)``; ``details["expanded"]`` the expanded
        modes, ``details["expansion_error"]`` the largest relative
        preconditioned residual ``||K_dd^{-1} rho_i|| / ||u_i||`` of the
        expansions (round-off when converged), ``details["subspace"]`` the
        subspace size of each outer iteration, ``details["identifiability"]``
        the diagnosis of the Jacobian at the solution, ``details["start"]``
        ``"guyan"`` (the one-shot estimate) or ``"nominal"`` (where the
        condensation residual is lower there, or no estimate could be formed),
        ``details["rejected"]`` how many steps were undone once the subspace
        showed that they raised the residual, ``details["relative_residual"]``
        ``residual_norm`` over ``||K_aa(theta) phi||`` (round-off for exact
        modes; above ``CONDENSATION_RESIDUAL_WARN`` a warning says the data
        are not reproduced: a local minimum, or a model or noise that leaves
        that much), ``details["fixed_interface"]``
        the lowest eigenvalue of the model with the test DOFs fixed,
        ``(K_dd(theta), M_dd)``, over the highest measured one (its Ritz value
        in the subspace: an upper bound; inf with every DOF measured) and
        ``details["fixed_interface_dofs"]``
        the unmeasured DOFs where those below ``CONDENSATION_NEAR_BAND``
        times it move most (where more test DOFs would move them up). A
        result that did not converge with that ratio below
        ``CONDENSATION_NEAR_BAND`` says so in a warning: in the band the
        condensations have poles, just above it the expansions converge
        slowly.
        ``converged`` is True only when both the Gauss-Newton run and the
        expansions converged. Where the subspace's next growth would take
        more than ``CONDENSATION_MEMORY_FRACTION`` of the memory the process
        may use (the basis and ``p + 1`` reduced group matrices), the element
        strains, where they are kept (a model built from elements), are
        dropped first and the growth goes on from the groups' rows
        (``details["strains_dropped_at"]``, the subspace size then; 0 if
        never); then the subspace is compressed to
        ``CONDENSATION_RESTART_KEEP`` of its vectors, keeping the expansions
        and the lowest Ritz vectors of the model with the test DOFs fixed (a
        thick restart; ``details["compressions"]``, the sizes compressed);
        where even the compressed subspace could not grow it stops, with a
        warning (``details["memory_limited"]``). The first subspace, formed
        before the loop, is not checked.

    Raises
    ------
    DataError, ModelError, BoundsError, OptionError
        On bad input.
    ReductionError
        If ``K_dd`` at the nominal values is singular (the subspace path).
    DataError
        Also where a measured eigenvalue is an eigenvalue of the model with the
        test DOFs fixed at the start (the direct elimination).
    IdentifiabilityError
        If the Jacobian at the start is rank-deficient.

    Examples
    --------
    Paper Problem 2 (five of eight DOFs measured, exact modes 1 and 2):

    >>> import cvxupdate as cu
    >>> tam = cu.problems.kabe_tam()
    >>> res = cu.update(tam.model, tam.exact_modes(2), reduction="dynamic")
    >>> res.theta.round(8).tolist(), res.converged
    ([50.0, 40.0, 60.0, 20.0, 30.0, 10.0], True)
    """
    require_model(model)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    tol, max_iter = check_iteration(tol, max_iter)
    if not isinstance(backend, str):
        raise OptionError(f"backend must be a string, got {backend!r}")
    if not (isinstance(elimination, str) and elimination in ELIMINATIONS):
        raise OptionError(f"elimination must be one of {list(ELIMINATIONS)}, got {elimination!r}")
    lower, upper = resolve_bounds(bounds, model.nominal, model.names)
    reference = np.clip(model.nominal, lower, upper)
    elimination = choose_elimination(elimination, model.n_groups, data.n_rows)
    if elimination == "direct" and data.dofs is not None and data.n_rows < model.n_dof:
        return direct_condensation(
            model,
            data,
            reference,
            lower,
            upper,
            tol=tol,
            max_iter=max_iter,
            backend=backend,
            method=DYNAMIC_CONDENSATION,
        )
    condensation = _Condensation(model, data, reference, backend)
    theta, transform = _guyan_start(condensation, reference, lower, upper)
    condensation.start(reference, theta, transform)
    del transform  # Guyan's n x r T: 2.4 GB at 10^6 DOFs, no longer needed
    state = condensation.evaluate(theta)
    start = "guyan" if theta is not reference else "nominal"
    if theta is not reference:
        # The one-shot estimate carries the TAM's error, which can be larger than the nominal model's (64
        # times theta0 on the 998,400-DOF truss at p = 100): start where the condensation residual is lower.
        at_reference = condensation.evaluate(reference)
        if at_reference is not None and (state is None or residual_cost(at_reference) < residual_cost(state)):
            theta, state, start = reference, at_reference, "nominal"
    if state is None:
        state = _nudge(condensation, theta, lower, upper)
    diagnosis = _diagnose(condensation, state[1])
    diagnosis.require()
    outer = _Outer(memory_limit=condensation.memory_limit)
    history: list[IterationRecord] = []
    state = _converge_at(condensation, theta, state)
    if condensation.factor is None:  # complete data: e is linear in theta, no subspace
        theta, state, status = _gauss_newton(condensation, theta, state, lower, upper, tol, max_iter, history)
        outer.sizes.append(0)
        return _result(condensation, theta, state, status, history, outer, 0.0, lower, upper, tol, start, 1.0)
    # Inexact Gauss-Newton: a step is taken only where the subspace holds the expansions to a fraction of
    # the last step over the Jacobian's condition number (the factor by which the subspace's error enters
    # theta); otherwise the subspace grows there first. Many steps in one inaccurate subspace let theta
    # wander where that subspace's error, not the data, lowers the residual (p = 1000, and 10^6 DOFs).
    # One step per subspace: after a step the subspace grows by the expansions' change along it (the
    # motion load) before the next step, unless it already holds the expansions to convergence; a second
    # step in the same subspace only settles Gauss-Newton on a reduced model that the growth then revises
    # (on the benchmark's 10^5-DOF models at p = 6 it cost the plate 21 % more time and the truss 0-20 %, in
    # as many or more subspaces). Not while the trust region is shrunk after an undone step: there steps in
    # one subspace make the progress.
    condition = max(float(diagnosis.condition_number), 1.0) if np.isfinite(diagnosis.condition_number) else 1e16
    # The expansions' error that theta then carries, at most CONDENSATION_THETA_RTOL.
    converged_at = min(CONDENSATION_EXPANSION_RTOL, CONDENSATION_THETA_RTOL / condition)
    status, step, settled, refactored = OPTIMAL, CONDENSATION_TRUST, False, not refactor
    anchor, growths, steps, radius = theta, 0, 0, CONDENSATION_TRUST
    here: list[float] = []  # the expansion errors at this theta (since the last step)
    # The point before the last step, to judge that step once the subspace has grown where it led.
    before: np.ndarray | None = None
    grown_since_step = exhausted = stepped = False
    while True:
        psi = condensation.shapes(state[2])
        rho = condensation.unmeasured_residual(theta, psi)
        correction = condensation.factor.solve(rho)  # the residuals' corrections
        expansion_error = condensation.relative(correction, psi)
        if exhausted or (expansion_error <= converged_at and settled):
            break
        target = max(converged_at, CONDENSATION_FORCING * step / condition)
        forced = stepped and expansion_error > converged_at and growths < max_iter
        if settled or expansion_error > target or forced:
            outer.sizes.append(condensation.size)
            outer.expansion_errors.append(expansion_error)
            outer.thetas.append(theta.copy())
            here.append(expansion_error)
            if growths >= max_iter or _stagnated(here):
                break  # out of subspaces, or round-off: the expansions no longer improve at this theta
            added = (1 + CONDENSATION_KRYLOV_STEPS) * condensation.lam.size
            needed = condensation.bytes_at(condensation.size + added)
            if needed > outer.memory_limit:
                compressed = _make_room(condensation, theta, state, added, outer)
                if compressed is None:
                    outer.memory_needed = needed  # the next growth would not fit: stop here, and say so
                    break
                if compressed is not state:
                    # Compressed: the subspace no longer holds the expansions at the point before the last
                    # step (that step is not judged again), and its errors at theta start afresh.
                    state, before, here = compressed, None, []
            # The expansions' change since the subspace last grew (the direction in which it must hold them
            # next), and more Krylov vectors of each mode's own preconditioned operator
            # K_ref^{-1} D_dd(theta, lambda_i).
            load = condensation.motion(anchor, theta, psi)
            vectors = [correction, condensation.factor.solve(load) if np.any(load) else load]
            for _ in range(CONDENSATION_KRYLOV_STEPS - 1):
                vectors.append(condensation.factor.solve(condensation.apply_dynamic(theta, vectors[-2])))
            if condensation.grow(vectors) == 0:
                break
            growths, anchor, grown_since_step, stepped = growths + 1, theta, True, False
            refreshed = condensation.evaluate(theta)
            if refreshed is None:  # theta sits on a pole of the grown subspace: keep the last evaluation
                errors_, jacobian_, c_ = state
                state = (errors_, jacobian_, np.vstack([c_, np.zeros((condensation.size - c_.shape[0], c_.shape[1]))]))
                break
            state, settled = refreshed, False
            continue
        if before is not None and grown_since_step:
            # The last step was taken in a subspace that did not yet hold the expansions where it led: judge
            # it again now that it does. Where it raised the residual it is undone and the trust region
            # shrinks (a trust-region method on the exact residual, whose value is known only once the
            # subspace holds the expansions there).
            at_before = condensation.evaluate(before, jacobian=False)
            if at_before is not None and residual_cost(at_before) < residual_cost(state):
                at_before = condensation.evaluate(before)
                assert at_before is not None, "the same theta and subspace evaluated a moment ago"
                if history and np.array_equal(history[-1].theta, theta):
                    history.pop()  # the step is undone
                theta, state, radius, here, settled = before, at_before, radius / 4, [], False
                outer.rejected += 1
                before = None
                if radius < CONDENSATION_MIN_TRUST:
                    status, exhausted = STALLED, True  # measured once more at theta, then the end
                continue
            radius = min(2 * radius, CONDENSATION_TRUST)
        if steps >= max_iter:
            status = MAX_ITER
            break
        # A trust region: the subspace holds the expansions near the theta it was grown at, so one step
        # may move each value by at most ``radius`` (at most CONDENSATION_TRUST) of its size.
        reach = radius * np.maximum(np.abs(theta), np.abs(model.nominal))
        box_lower, box_upper = np.maximum(lower, theta - reach), np.minimum(upper, theta + reach)
        state = _grow_before_step(condensation, theta, state, box_lower, box_upper, outer)
        previous = theta
        theta, state, status = _gauss_newton(condensation, theta, state, box_lower, box_upper, tol, 1, history)
        steps += 1
        step = relative_change(theta, previous)
        before, grown_since_step, stepped = previous, False, step > tol and radius >= CONDENSATION_TRUST
        if step > 0:
            here = []
        # Settled: the step was at most tol (or the residual at round-off), or no step lowers the residual
        # in this subspace; either way only a larger subspace can tell more. A step cut by the trust region
        # has not settled, however short (the region shrinks after a rejected step).
        settled = status != MAX_ITER and not (step > 0 and at_box_edge(theta, box_lower, box_upper, lower, upper))
        if status == MAX_ITER:
            status = OPTIMAL
        if not refactored:
            # The preconditioner's quality is the distance of theta from its reference: factor K_dd once
            # more after the first step (kept only where it is definite; the bounds need not make it so).
            condensation.refactor(theta)
            refactored = True
    if status == OPTIMAL and not settled:
        status = MAX_ITER  # the subspace stopped growing (or the step limit came) before Gauss-Newton settled
    if not outer.sizes or outer.sizes[-1] != condensation.size:
        outer.sizes.append(condensation.size)
    return _result(
        condensation, theta, state, status, history, outer, expansion_error, lower, upper, tol, start, converged_at
    )


def _grow_before_step(
    condensation: _Condensation,
    theta: np.ndarray,
    state: tuple,
    lower: np.ndarray,
    upper: np.ndarray,
    outer: _Outer,
) -> tuple:
    """Grow the subspace, before a Gauss-Newton step from ``theta`` within ``lower`` and ``upper``, by the
    expansions' derivatives along the step and along the Jacobian's CONDENSATION_WEAK_DIRECTIONS weakest
    directions (each ``K_ref^{-1}`` of its :meth:`~_Condensation.derivative_load`, one vector per mode);
    the state at ``theta`` in the grown subspace (the old one, its coefficients padded, where the grown
    one puts ``theta`` on a pole). The growth after the step still takes the motion load along it (with
    ``theta``'s expansions): leaving it out cost the 998,400-DOF run three more steps (RESULTS.md).

    The Galerkin Jacobian is the derivative of the residual in the subspace: it differs from the exact
    one along a direction by the part of the expansions' derivative along it that the subspace misses,
    and the step takes that error divided by the direction's singular value. On the 96,000-DOF truss
    with 60 test DOFs (p = 20) the step from 0.32 off came to 0.29 off in the subspace the path had
    grown, and to 0.095 in the run's final one at the same theta, with the same residual (RESULTS.md).
    Only where the lowest Ritz value of the model with the test DOFs fixed lies above the highest measured
    eigenvalue and below CONDENSATION_WEAK_BAND times it: there ``K_ref^{-1}``, which builds the subspace,
    approximates each mode's ``D_dd^{-1}`` worst. Farther above the band the growths after each step
    hold those derivatives well enough (on the benchmark's 10^5-DOF models the growth took fewer steps
    but up to twice the time); in the band (poles) it made a run that fails anyway slower and farther
    off. And not where it would pass the memory limit: the step is then taken in the subspace as it is.
    """
    ratios, _ = condensation.fixed_interface(theta, below=-np.inf)
    if not ratios.size or not 1.0 < ratios.min() < CONDENSATION_WEAK_BAND:
        return state
    errors, jacobian, coefficients = state
    norms = safe_column_norms(jacobian)
    _, _, weak = np.linalg.svd(jacobian / norms, full_matrices=False)
    directions = [row / norms for row in weak[weak.shape[0] - min(CONDENSATION_WEAK_DIRECTIONS, weak.shape[0]) :]]
    # Along the step too: without it the 998,400-DOF run ended 0.30 off, not 1.6e-6 (RESULTS.md).
    step = bounded_gauss_newton_step(jacobian, errors, theta, lower, upper)
    if np.any(step):
        directions.append(step)
    added = len(directions) * condensation.lam.size
    if condensation.bytes_at(condensation.size + added) > outer.memory_limit:
        compressed = _make_room(condensation, theta, state, added, outer)
        if compressed is None:
            return state
        errors, jacobian, coefficients = state = compressed
    psi = condensation.shapes(coefficients)
    vectors = [condensation.factor.solve(condensation.derivative_load(direction, psi)) for direction in directions]
    if condensation.grow(vectors) == 0:
        return state
    refreshed = condensation.evaluate(theta)
    if refreshed is None:
        padding = np.zeros((condensation.size - coefficients.shape[0], coefficients.shape[1]))
        return errors, jacobian, np.vstack([coefficients, padding])
    return refreshed


def _make_room(condensation: _Condensation, theta: np.ndarray, state: tuple, added: int, outer: _Outer) -> tuple | None:
    """Make room in the memory limit for a growth by ``added`` vectors: drop the element strains where that
    is enough (``state`` itself comes back), else compress the subspace (:meth:`_Condensation.compress`,
    keeping CONDENSATION_RESTART_KEEP of it) and return the state at ``theta`` there (the same residual and
    expansions, the Jacobian of the smaller subspace; at a pole of it, the last evaluation with its
    coefficients mapped); None where it would not fit even so, or where the subspace has not grown since it
    was last compressed."""
    q, m = condensation.size, condensation.lam.size
    if condensation.strain_b and condensation.bytes_at(q + added, strains=False) <= outer.memory_limit:
        # The element strains (as many rows as elements, more than the basis's on a truss) go first: the row
        # form needs none, and the subspace grows on, with more flops per growth.
        condensation.drop_strains()
        outer.strains_dropped_at = q
        return state
    keep = int(CONDENSATION_RESTART_KEEP * q) - m
    if (
        keep < m
        or q == outer.compressed_at
        or condensation.bytes_at(keep + m + added, strains=False) > outer.memory_limit
    ):
        return None
    if condensation.strain_b and condensation.bytes_at(keep + m + added) > outer.memory_limit:
        condensation.drop_strains()  # the compressed subspace fits without them only: both
        outer.strains_dropped_at = q
    transform = condensation.compress(theta, state[2], keep)
    if transform is None:
        return None
    outer.compressions.append(q)
    outer.compressed_at = condensation.size
    refreshed = condensation.evaluate(theta)
    if refreshed is None:  # theta on a pole of the compressed subspace: the last evaluation, its coefficients mapped
        errors, jacobian, coefficients = state
        return errors, jacobian, transform.T @ coefficients
    return refreshed


def _converge_at(condensation: _Condensation, theta: np.ndarray, state: tuple) -> tuple:
    """Grow the subspace at the start until it holds the expansions at ``theta`` to CONDENSATION_START_RTOL
    (preconditioned Krylov steps, m solves each), before any step of theta relies on it."""
    if condensation.factor is None:
        return state
    for _ in range(CONDENSATION_START_STEPS):
        psi = condensation.shapes(state[2])
        correction = condensation.factor.solve(condensation.unmeasured_residual(theta, psi))
        if condensation.relative(correction, psi) <= CONDENSATION_START_RTOL or condensation.grow(correction) == 0:
            break
        refreshed = condensation.evaluate(theta)
        if refreshed is None:
            break
        state = refreshed
    return state


def _guyan_start(
    condensation: _Condensation, reference: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None]:
    """The one-shot Guyan estimate (Eq. 22) through the same factorization, moved into the bounds (the
    reference (nominal) values where it cannot be formed), and Guyan's ``T`` where the fit formed it."""
    if condensation.condensation is None:
        return reference, None
    reduction = Reduction("guyan", condensation.a, condensation=condensation.condensation)
    try:
        system = build_system(condensation.model, condensation.data, reduction, check=False)
        try:
            theta = np.asarray(solve(system, "normal").theta)
        except SolverError:
            theta = np.asarray(solve(system, "lstsq").theta)
    except (IdentifiabilityError, SolverError, DataError):
        return reference, reduction.transform
    theta = np.clip(theta, lower, upper)
    if condensation.evaluate(theta) is None or not np.all(np.isfinite(theta)):
        return reference, reduction.transform
    return theta, reduction.transform


def _nudge(condensation: _Condensation, theta: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple:
    """The start sits on a pole of a reduced condensation (lambda_i a fixed-interface eigenvalue): move off it."""
    for scale in (1e-8, 1e-6, 1e-4):
        trial = np.clip(theta * (1 + scale), lower, upper)
        state = condensation.evaluate(trial)
        if state is not None:
            return state
    raise DataError(
        "a measured eigenvalue coincides with an eigenvalue of the model with the test DOFs fixed: "
        "its unmeasured components are not determined; measure other DOFs"
    )


def _stagnated(errors: list[float]) -> bool:
    """The expansions' error no longer falls: the last three subspaces did not halve the lowest before them."""
    return len(errors) > CONDENSATION_STAGNATION and min(errors[-CONDENSATION_STAGNATION:]) > 0.5 * min(
        errors[:-CONDENSATION_STAGNATION]
    )


def _diagnose(condensation: _Condensation, jacobian: np.ndarray):
    model = condensation.model
    return diagnose_matrix(
        jacobian,
        model.nominal,
        model.names,
        n_test_dofs=condensation.a.size,
        n_modes=condensation.lam.size,
        subject="J",
    )


def _gauss_newton(
    condensation: _Condensation,
    theta: np.ndarray,
    state: tuple,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    max_iter: int,
    history: list[IterationRecord],
) -> tuple[np.ndarray, tuple, str]:
    # The residual is the sum of K_aa phi and terms that cancel it: its round-off is a fraction of that size.
    floor = (CONDENSATION_RESIDUAL_ROUNDOFF * condensation.residual_scale(theta)) ** 2
    return bounded_descent(condensation.evaluate, theta, state, lower, upper, tol, max_iter, history, floor)


def _result(
    condensation: _Condensation,
    theta: np.ndarray,
    state: tuple,
    status: str,
    history: list[IterationRecord],
    outer: _Outer,
    expansion_error: float,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    start: str,
    converged_at: float,
) -> UpdateResult:
    model = condensation.model
    theta, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, DYNAMIC_RESIDUAL_ACTIVE_RTOL))
    expanded = expansion_error <= converged_at or (
        _stagnated(outer.expansion_errors) and min(outer.expansion_errors) <= CONDENSATION_ROUNDOFF
    )
    limits = "max_iter steps and growths, or before the subspace could grow no further"
    warnings = stop_warnings(status, history, tol, limits)
    if not expanded:
        warnings += (
            f"the expansions of the unmeasured DOFs did not converge (relative error {expansion_error:.3g} "
            f"after {len(outer.sizes)} subspaces of up to {condensation.size} vectors): theta carries that error",
        )
    if outer.memory_needed:
        warnings += (
            f"the subspace stopped growing at {condensation.size} vectors: the next growth would need "
            f"{outer.memory_needed / 2**30:.1f} GiB (the basis and the p + 1 = {model.n_groups + 1} reduced group "
            f"matrices), above the limit of {outer.memory_limit / 2**30:.1f} GiB "
            f"(CONDENSATION_MEMORY_FRACTION, {CONDENSATION_MEMORY_FRACTION:.0%}, of the memory this process may "
            "use); fewer groups (merge groups the data cannot tell apart) or more test DOFs need a smaller "
            "subspace",
        )
    converged = status == OPTIMAL and expanded
    if not converged and condensation.factor is not None and model.n_groups >= condensation.a.size:
        warnings += (
            f"with p = {model.n_groups} groups and r = {condensation.a.size} test DOFs (p >= r) the subspace's "
            "Jacobian may need the expansions' derivatives along more directions than it holds; "
            "elimination='direct' (a factorization per mode and step, the exact Jacobian; the default "
            "elimination='auto' takes it where p >= r) converged on the benchmark's p = 300 and 1000 cases "
            "where this crept or did not converge (RESULTS.md, 'Many groups')",
        )
    ratios, near_dofs = condensation.fixed_interface(theta, CONDENSATION_NEAR_BAND)
    lowest = float(ratios[0]) if ratios.size else np.inf
    if not converged:
        warnings += fixed_interface_warnings(ratios, near_dofs)
    errors, jacobian, coefficients = state
    size = condensation.residual_scale(theta)
    relative_residual = float(np.linalg.norm(errors)) / size if size > 0 else float(np.linalg.norm(errors))
    remedy = "; a start nearer the answer (model.with_nominal) or method='dynamic-residual' may find another"
    warnings += residual_warnings(relative_residual, remedy)
    details = {
        "elimination": "subspace" if condensation.factor is not None else "none",  # "none": every DOF measured
        "expanded": ModalData(condensation.shapes(coefficients), condensation.data.eigenvalues),
        "expansion_error": expansion_error,
        "subspace": tuple(outer.sizes),
        "errors": tuple(outer.expansion_errors),
        "thetas": tuple(outer.thetas),
        "iterations": len(history),
        "identifiability": _diagnose(condensation, jacobian),
        "start": start,
        "rejected": outer.rejected,
        "memory_limited": bool(outer.memory_needed),
        "strains_dropped_at": outer.strains_dropped_at,
        "compressions": tuple(outer.compressions),
        "fixed_interface": lowest,
        "relative_residual": relative_residual,
        "fixed_interface_dofs": tuple(int(dof) for dof in near_dofs),
    }
    message = (
        f"dynamic condensation by Gauss-Newton from the {start} start in {len(outer.sizes)} subspace(s) of up to "
        f"{condensation.size} vectors, {len(history)} step(s); expansion error {expansion_error:.3g}"
    )
    return group_result(
        model,
        theta,
        method=DYNAMIC_CONDENSATION,
        message=message,
        residual_norm=float(np.linalg.norm(errors)),
        active_bounds=active,
        details=details,
        status=status,
        system=None,
        history=tuple(history),
        converged=converged,
        warnings=warnings,
    )


def check_dynamic_options(keywords: Mapping[str, Any], defaults: Mapping[str, Any]) -> None:
    """The options of :func:`cvxupdate.update` that ``reduction="dynamic"`` does not take, refused by name.

    It takes ``bounds``, ``tol``, ``max_iter`` and ``backend``; ``method`` may
    stay ``"normal"`` or be ``"lstsq"`` (its steps are least-squares solves).

    Raises
    ------
    OptionError
    """
    method = keywords["method"]
    if not (isinstance(method, str) and method in ("normal", "lstsq")):
        raise OptionError(
            f"reduction='dynamic' is the exact path, solved by its own bounded Gauss-Newton: method={method!r} "
            "does not apply (leave method at 'normal'; bounds are honoured)"
        )
    given = [
        name
        for name in ("weights", "regularization", "lam", "sign", "solver_options")
        if keywords[name] is not None and keywords[name] is not defaults[name]
    ]
    if keywords["psd"] is not False:
        given.append("psd")
    if keywords["iterate"] is not False:
        given.append("iterate")
    if keywords["assembly"] != defaults["assembly"]:
        given.append("assembly")
    if given:
        raise OptionError(
            f"{sorted(given)} are options of the stacked-system fit, not of reduction='dynamic' (the exact path "
            "takes bounds, tol, max_iter and backend; it iterates by itself)"
        )


def reduction_error(system: LinearSystem, theta: np.ndarray | None, data: ModalData) -> float | None:
    """The a-posteriori reduction error of a one-shot TAM fit (``UpdateResult.reduction_error``).

    The TAM's expansions ``psi_i = T phi_i`` leave, in the updated full model,
    the unmeasured rows ``rho_i = [(K(theta) - lambda_i M) psi_i]_d``; the
    exact expansions differ from ``psi_i`` by about ``K_dd^{-1} rho_i`` (the
    first step of the exact path). Returns the largest
    ``||K_dd^{-1} rho_i|| / ||psi_i||``: zero for an exact fit, the relative
    error of the TAM's expansions otherwise. None when every DOF is measured.
    ``K_dd`` is the Guyan reduction's factor when there is one, else factored
    here (IRS, SEREP, a user's reduction).
    """
    model, reduction = system.model, system.reduction
    dofs = reduction.dofs
    if dofs.size == model.n_dof or theta is None:
        return None
    dependent = np.setdiff1d(np.arange(model.n_dof), dofs)
    condensation = reduction.condensation
    if condensation is not None:
        factor = condensation.factor
    else:
        try:
            factor = factorize(model.stiffness()[dependent][:, dependent], name="K_dd")
        except ReductionError:
            return None
    psi = reduction.expand(data.shapes)
    rho = (model.stiffness(theta) @ psi)[dependent] - (model.mass @ psi)[dependent] * data.eigenvalues
    correction = factor.solve(rho)
    norms = np.linalg.norm(psi, axis=0)
    return float(np.max(np.linalg.norm(correction, axis=0) / np.where(norms > 0, norms, 1.0)))


def with_reduction_error(result: UpdateResult, system: LinearSystem, data: ModalData) -> UpdateResult:
    """``result`` with its :func:`reduction_error` and, when it is large, a warning naming the exact path."""
    estimate = reduction_error(system, result.theta, data)
    if estimate is None:
        return result
    warnings = result.warnings
    if estimate > REDUCTION_ERROR_WARN:
        warnings += (
            f"the {system.reduction.kind} TAM's expansions of the measured modes are off by up to "
            f"{estimate:.2g} (relative, a-posteriori estimate in the updated model): that reduction error enters "
            "theta (with exact modes too); reduction='dynamic' is the exact path for incomplete DOFs",
        )
    return dataclasses.replace(result, reduction_error=estimate, warnings=warnings)
