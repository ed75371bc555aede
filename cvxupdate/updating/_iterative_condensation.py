"""The exact path by iteration: each mode's expansion by conjugate gradients, a few factorizations in all.

The residual is the other eliminations' (:mod:`._direct_condensation`): with the
test DOFs ``a``, the others ``d`` and ``D(lambda) = K(theta) - lambda M``,

    e_i(theta) = D_aa phi_a,i + D_ad u_i,   D_dd u_i = -D_da phi_a,i,

zero at the exact parameters. Here every ``u_i`` is solved to
``CONDENSATION_CG_RTOL`` by block conjugate gradients (one column per mode),
preconditioned by a factorization of ``D_dd(sigma)`` (at the nominal values, then
where the Jacobian is refreshed, below), with one shift ``sigma`` in the band
(``CONDENSATION_CG_SHIFT`` times the highest measured eigenvalue), each evaluation
starting from the last expansions: the
residual is exact, at a few solves per mode and evaluation where the direct
elimination factors every mode's block. The Gauss-Newton steps take the Jacobian
through that shift's adjoint, with at least as many groups as test DOFs carried to
first order in ``lambda_i - sigma`` where the zeroth order's error bound
``max_i |lambda_i - sigma| / (mu_1 - sigma)`` (``mu_1`` the lowest eigenvalue with the
test DOFs fixed, by LOBPCG at the start) is above ``CONDENSATION_ADJOINT_SERIES_RTOL``,

    J_i ~ W_i^T K_j psi_i,   W_i = [I; -(Y_0 + (lambda_i - sigma) Y_1)],
    Y_0 = D_dd(sigma)^{-1} D_da(sigma),   Y_1 = D_dd(sigma)^{-1} (M_dd Y_0 - M_da)

(``Y_0`` Eq. 11's ``-T`` at sigma = 0; ``r`` solves each), where the exact Jacobian
has ``W_i = [I; -D_dd(lambda_i)^{-1} D_da(lambda_i)]`` at theta, whose Neumann series
in ``lambda_i - sigma`` these are the first two terms of (``r`` solves per mode and
evaluation). The series' error falls by about ``|lambda_i - sigma| / (mu_1 - sigma)``
(``mu_1`` the lowest eigenvalue with the test DOFs fixed) per term; the factorization's
distance from theta adds its own. So, again where ``p >= r``, where a Jacobian is asked for more than
``CONDENSATION_ADJOINT_REFRESH`` (relative) from the values factored and the residual
fell by less than ``1 / CONDENSATION_REFRESH_FALL`` since the last Jacobian (the chord no
longer contracts fast), ``K_dd(theta) - sigma M_dd`` is factored there and ``Y_0`` formed
again (``Y_1``, scaled by ``lambda_i - sigma``, is kept from the start). The steps
converge as a chord method's (linearly, at a rate of the Jacobian's error), not to an
approximate answer: every step's residual is exact.
So that they end where the exact gradient vanishes (noisy modes), the Jacobian
carries, where the residual has stopped falling, the rank-one correction that makes
``J^T e`` the exact gradient ``sum_i (K_j psi_i)^T [e_i; -z_i]``,
``D_dd(lambda_i) z_i = D_da(lambda_i) e_i`` (the duals, by the same conjugate
gradients). ``S_j W`` is formed for every group in one sparse product (each time
``Y_0`` is), through its elements where the model has them (``J_i,j = (B_j W_i)^T
diag(k_j) B_j psi_i``), else through its rows.

Conjugate gradients need every ``D_dd(theta, lambda_i)`` positive definite: every
measured eigenvalue below the lowest of the model with the test DOFs fixed. Where
one is not (or the iteration does not converge) an evaluation is undefined, like a
pole; at the start :class:`NotDefinite` says so, and ``elimination="auto"`` then
takes the direct elimination (``p >= r``) or the subspace.
"""

from __future__ import annotations

import itertools
import warnings
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._defaults import (
    CONDENSATION_ADJOINT_ORDER,
    CONDENSATION_ADJOINT_REFRESH,
    CONDENSATION_ADJOINT_SERIES_RTOL,
    CONDENSATION_CG_MAX_ITER,
    CONDENSATION_CG_RTOL,
    CONDENSATION_CG_SHIFT,
    CONDENSATION_DUAL_CG_RTOL,
    CONDENSATION_DUAL_FALL,
    CONDENSATION_DUAL_ROUNDOFF,
    CONDENSATION_FIXED_INTERFACE_LOBPCG_ITER,
    CONDENSATION_FIXED_INTERFACE_LOBPCG_RTOL,
    CONDENSATION_FIXED_INTERFACE_LOBPCG_VECTORS,
    CONDENSATION_FIXED_INTERFACE_UNCONVERGED,
    CONDENSATION_REFRESH_FALL,
    CONDENSATION_RESIDUAL_ROUNDOFF,
)
from .._linalg._gauss_newton import bounded_gauss_newton_step
from .._linalg.factorization import factorize
from ..errors import ReductionError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ._direct_condensation import _DirectCondensation
from ._subspace import subspace_memory_limit

__all__ = ["IterativeCondensation", "NotDefinite", "Unsuited", "block_conjugate_gradients"]


class NotDefinite(ReductionError):
    """The iterative elimination cannot run: some ``D_dd(theta, lambda_i)`` is not positive definite at the
    start, its conjugate gradients did not converge, or its adjoint would not fit in memory."""


class Unsuited(NotDefinite):
    """Under ``elimination="auto"``: a mode's conjugate gradients took more than CONDENSATION_CG_AUTO_ITER
    iterations, theta far from where the factorization and the adjoint were formed (where the chord crawls:
    noisy modes that the data do not determine)."""


class IterativeCondensation(_DirectCondensation):
    """Every mode's condensation residual (exact) and the shifted adjoint's Jacobian at any theta, from a
    factorization of ``K_dd - sigma M_dd`` at ``reference`` (and, ``refined``, at a later theta)."""

    elimination = "iterative"

    def __init__(
        self,
        model: ParameterizedModel,
        data: ModalData,
        reference: np.ndarray,
        backend: str,
        max_cg_iterations: int | None = None,
        refined: bool | None = None,
    ) -> None:
        super().__init__(model, data, backend)
        #: Where a mode's conjugate gradients take more iterations, :class:`Unsuited` is raised (None: no limit
        #: but CONDENSATION_CG_MAX_ITER's, past which an evaluation is undefined).
        self.max_cg_iterations = max_cg_iterations
        a, d, r, n = self.a, self.d, self.a.size, model.n_dof
        #: Whether the adjoint is refreshed (and carries its first-order term where the fixed-interface gap calls for
        #: it): by default with at least as many groups as test DOFs (``p >= r``), where the adjoint kept at the
        #: nominal values stalls; with fewer it converges as fast without them, which cost a floor or two
        #: (RESULTS.md, "The iterative elimination refreshed").
        self.refined = model.n_groups >= r if refined is None else refined
        # The memory first: the adjoint and each group's map times it (both terms of its series) are what this
        # elimination stores.
        maps, weights = _group_maps(model)
        rows = sum(int(matrix.shape[0]) for matrix in maps)
        # (While a term Y_k is formed, Y_{k-1}, M_dd Y_{k-1} and Y_k side by side.) Counted whether or not the
        # fixed-interface bound later skips the terms: conservative, so a run that would fit may be refused.
        terms = 1 + (CONDENSATION_ADJOINT_ORDER if self.refined else 0)
        needed = 8 * ((3 if self.refined else 1) * d.size * r + terms * rows * r)
        if needed > subspace_memory_limit():
            raise NotDefinite(
                f"the adjoint's {needed / 2**30:.1f} GiB (D_dd^{{-1}} D_da at the shift and the groups' {rows} rows "
                f"times {r} test DOFs) would exceed the exact path's memory limit; use elimination='subspace'"
            )
        # One shift in the band for the factorization and the adjoint: D_dd(sigma) at the nominal values, with
        # sigma = CONDENSATION_CG_SHIFT times the highest measured eigenvalue (below the lowest fixed-interface
        # one wherever every mode's D_dd is definite, so definite too).
        self.shift = CONDENSATION_CG_SHIFT * float(self.lam.max())
        self.factorizations = 1
        self.solves = 0
        self.iterations = 0
        self.factor: Any = None
        self._adjoint = np.empty((0, 0))  # S W_0 (stacked rows, r), formed by _factor_at
        self._factored = reference.copy()  # where the factorization and S W_0 were formed
        #: How many times the factorization and ``Y_0`` were formed again at a later theta.
        self.refreshes = 0
        # Every group's map stacked (one sparse product forms S_j W for all j), split into its test and
        # unmeasured columns, and each group's rows in the stack.
        stacked = sp.csr_array(sp.vstack([_operand(matrix) for matrix in maps])) if maps else sp.csr_array((0, n))
        self._maps = stacked
        self._maps_a = sp.coo_array(stacked[:, a])
        self._maps_a.sum_duplicates()
        self._maps_d = sp.csr_array(stacked[:, d])
        counts = [int(matrix.shape[0]) for matrix in maps]
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(int)
        self._group_rows = [slice(int(lo), int(hi)) for lo, hi in itertools.pairwise(offsets)]
        self._row_group = np.repeat(np.arange(len(maps)), counts)  # each stacked row's group
        # The forces diag(k_j) B_j psi of every group in one product through the stacked maps (elements), or psi's
        # rows (K_j's rows, ``_force_rows``): one call for the p of a Python loop (0.03 s of the truss's 0.23 s
        # evaluation at p = 1000).
        self._force_weights = np.concatenate(weights) if weights else np.zeros((0, 1))
        self._force_rows: np.ndarray | None = None
        if maps and isinstance(maps[0], _RowsOf):
            self._force_rows = np.concatenate([matrix.rows for matrix in maps])
        k_dd, k_da, _ = self.stiffness.blocks(reference)
        try:
            y = self._factor_at(reference, k_dd, k_da)  # Y_0
        except ReductionError as error:
            raise NotDefinite(
                f"K_dd - sigma M_dd at the nominal values (sigma = {self.shift:.6g}, {CONDENSATION_CG_SHIFT:g} times "
                f"the highest measured eigenvalue) is not positive definite, so neither is the highest mode's "
                f"D_dd (the model with the test DOFs fixed has an eigenvalue below it); use elimination='direct' or "
                f"'subspace' ({error})"
            ) from error
        # The series' higher terms S W_k = -S_d Y_k (formed once, here): Y_1 = D_dd(sigma)^{-1} (M_dd Y_0 - M_da),
        # Y_k = D_dd(sigma)^{-1} M_dd Y_{k-1}; only where the zeroth-order term's error bound calls for them.
        self._ritz_vectors: np.ndarray | None = None  # the last LOBPCG's, where it ran
        #: ``max_i |lambda_i - sigma| / (mu_1 - sigma)`` at the nominal values (None: not estimated, or unrefined).
        self.series_bound: float | None = None
        taken = 0
        if self.refined:
            lowest = self._lowest_fixed_interface(k_dd)
            if lowest is not None and lowest[1] and lowest[0][0] > self.shift:  # converged: an upper bound is close
                self.series_bound = float(np.max(np.abs(self.lam - self.shift))) / (float(lowest[0][0]) - self.shift)
            if self.series_bound is None or self.series_bound > CONDENSATION_ADJOINT_SERIES_RTOL:
                taken = CONDENSATION_ADJOINT_ORDER
        #: ``S W_k`` for k = 1 .. the order taken (none unless refined, or where the bound is small).
        self._adjoint_terms: list[np.ndarray] = []
        for order in range(1, taken + 1):
            rhs = np.asarray(self.m_dd @ y)
            if order == 1 and self.m_da.nnz:  # zero for a lumped mass
                rhs -= self.m_da.toarray()
            del y
            y = self._solve_adjoint(rhs)
            del rhs
            self._adjoint_terms.append(self._mapped(y, identity=False))
        del y
        self._expansions: np.ndarray | None = None
        self._duals: np.ndarray | None = None
        self._norm: float | None = None  # the residual's norm where the Jacobian was last formed
        self._with_duals = False  # the duals solved whatever the residual (stationarity_step)

    def _solve_adjoint(self, rhs: Any) -> np.ndarray:
        """``D_dd(sigma)^{-1} rhs`` (n_d, r) by the current factorization, a block at a time."""
        out = np.empty((self.d.size, rhs.shape[1]))
        for columns, solution in self.factor.solve_blocks(rhs):
            out[:, columns] = solution
        self.solves += rhs.shape[1]
        return out

    def _mapped(self, y: np.ndarray, identity: bool) -> np.ndarray:
        """Every group's map times ``[I; -y]`` (``identity``) or ``[0; -y]``, stacked (rows, r)."""
        out = -np.asarray(self._maps_d @ y)
        if identity:
            coo = self._maps_a
            out[coo.row, coo.col] += coo.data  # each (row, column) once: duplicates summed
        return out

    def _factor_at(self, theta: np.ndarray, k_dd: Any, k_da: Any) -> np.ndarray:
        """Factor ``K_dd(theta) - sigma M_dd`` (``k_dd``, ``k_da``: ``K(theta)``'s blocks) and form ``Y_0`` and the
        maps times ``W_0 = [I; -Y_0]`` there (``S W_0 = S_a - S_d Y_0``); returns ``Y_0``. Raises
        ReductionError, with nothing changed, where that matrix is not positive definite."""
        self.factor = factorize(k_dd - self.shift * self.m_dd, self.backend, name="K_dd - sigma M_dd")
        self._factored = theta.copy()
        y0 = self._solve_adjoint(k_da - self.shift * self.m_da)
        self._adjoint = np.empty((0, 0))  # the old one released before the new one is formed
        self._adjoint = self._mapped(y0, identity=True)
        return y0

    def _refresh(self, theta: np.ndarray, k_dd: Any, k_da: Any) -> None:
        """:meth:`_factor_at` a later theta; the old factorization and adjoint are kept where that matrix is not
        positive definite (a chord from farther off, still exact in its residual)."""
        try:
            self._factor_at(theta, k_dd, k_da)
        except ReductionError:
            self._factored = theta.copy()  # not tried again until theta moves as far once more
            return
        self.factorizations += 1
        self.refreshes += 1

    def _relative(self, change: np.ndarray, at: np.ndarray) -> float:
        """The largest ``|change_j|`` over the group's size at ``at``, ``max(|at_j|, |theta0_j|)`` (1 where zero)."""
        size = np.maximum(np.abs(at), np.abs(self.model.nominal))
        return float(np.max(np.abs(change) / np.where(size > 0, size, 1.0), initial=0.0))

    def _far_from_factored(self, theta: np.ndarray) -> bool:
        """Whether any group lies more than CONDENSATION_ADJOINT_REFRESH (relative) from the factored values."""
        return self._relative(theta - self._factored, self._factored) > CONDENSATION_ADJOINT_REFRESH

    def _precondition(self, residual: np.ndarray) -> np.ndarray:
        self.solves += residual.shape[1]
        return self.factor.solve(residual)

    def _cg(self, k_dd: Any, rhs: np.ndarray, start: np.ndarray | None, rtol: float) -> np.ndarray | None:
        lam = self.lam

        def apply(vectors: np.ndarray, columns: np.ndarray) -> np.ndarray:
            return np.asarray(k_dd @ vectors) - np.asarray(self.m_dd @ vectors) * lam[columns]

        solved = block_conjugate_gradients(
            apply, self._precondition, rhs, np.zeros_like(rhs) if start is None else start, rtol
        )
        limit = self.max_cg_iterations
        if limit is not None and (solved is None or solved[1] > limit):
            raise Unsuited(
                f"a mode's conjugate gradients took more than {limit} iterations (theta far from the factored "
                "values, where the shift's adjoint steers the steps poorly)"
            )
        if solved is None:
            return None
        self.iterations += solved[1]
        return solved[0]

    def evaluate(self, theta: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, Any, np.ndarray] | None:
        """The stacked residual (r m,), the shifted adjoint's Jacobian with the exact gradient (r m, p; None
        unless ``jacobian``) and the expansions ``u`` (n_d, m); None where some ``D_dd(theta, lambda_i)`` is
        not positive definite or its conjugate gradients did not converge."""
        k_dd, k_da, k_aa = self.stiffness.blocks(theta)
        lam, phi = self.lam, self.phi
        loads = -(np.asarray(k_da @ phi) - np.asarray(self.m_da @ phi) * lam)
        unmeasured = self._cg(k_dd, loads, self._expansions, CONDENSATION_CG_RTOL)
        if unmeasured is None:
            return None
        self._expansions = unmeasured
        k_ad = k_da.T
        kaa_phi = np.asarray(k_aa @ phi)
        errors = kaa_phi - np.asarray(self.m_aa @ phi) * lam
        errors = errors + np.asarray(k_ad @ unmeasured) - np.asarray(self.m_da.T @ unmeasured) * lam
        stacked = errors.T.ravel()  # mode by mode, as the direct elimination's
        if not jacobian:
            return stacked, None, unmeasured
        n, m, p = self.model.n_dof, lam.size, self.model.n_groups
        psi = np.empty((n, m))
        psi[self.a], psi[self.d] = phi, unmeasured
        duals = None
        # The duals where the residual has stopped falling tenfold per step, well above its round-off: there
        # the exact gradient decides where the steps end (noisy modes). Where it still falls (exact modes) the
        # steps go to its zero, and near round-off the correction's ratio of two round-off sized terms is
        # noise (on the benchmark truss at p = 100 it left theta 1.2e-8 off where the plain chord came to 1.9e-9).
        norm = float(np.linalg.norm(errors))
        falling = self._norm is None or norm < CONDENSATION_DUAL_FALL * self._norm  # the start: not yet known
        # The adjoint formed again where the chord no longer contracts the residual fast and theta has left the
        # factored values (the expansions above are exact with either factorization; only their iterations
        # depend on it).
        contracting = self._norm is not None and norm < CONDENSATION_REFRESH_FALL * self._norm
        if self.refined and not contracting and not self._with_duals and self._far_from_factored(theta):
            self._refresh(theta, k_dd, k_da)
        self._norm = norm
        above = norm > CONDENSATION_DUAL_ROUNDOFF * CONDENSATION_RESIDUAL_ROUNDOFF * float(np.linalg.norm(kaa_phi))
        if (above and not falling) or self._with_duals:
            dual_loads = np.asarray(k_da @ errors) - np.asarray(self.m_da @ errors) * lam
            duals = self._cg(k_dd, dual_loads, self._duals, CONDENSATION_DUAL_CG_RTOL)
            if duals is None:
                return None
            self._duals = duals
        approximate = np.empty((m, self.a.size, p))
        gradient = np.zeros(p)
        adjoint_weights = np.empty((n, m))
        if duals is not None:
            adjoint_weights[self.a], adjoint_weights[self.d] = errors, -duals
        # The k-th term's factor per mode: (lambda_i - sigma)^k.
        powers = [(term, (lam - self.shift) ** k) for k, term in enumerate(self._adjoint_terms, start=1)]
        # (R, m): diag(k_j) B_j psi_i, or psi's rows that K_j reaches
        forces = self._force_weights * (self._maps @ psi if self._force_rows is None else psi[self._force_rows])
        for j, rows in enumerate(self._group_rows):
            block = self._adjoint[rows].T @ forces[rows]
            for term, power in powers:
                block += term[rows].T @ (forces[rows] * power)
            approximate[:, :, j] = block.T
        if duals is not None:  # psi_i^T K_j [e_i; -z_i] = sum of forces * S_j [e_i; -z_i], over the modes
            products = np.einsum("ij,ij->i", forces, np.asarray(self._maps @ adjoint_weights))
            gradient = np.bincount(self._row_group, weights=products, minlength=p).astype(np.float64)
        matrix_ = approximate.reshape(m * self.a.size, p)
        norm2 = float(stacked @ stacked)
        if duals is not None and norm2 > 0:
            # The rank-one correction that makes J^T e the exact gradient (a chord's fixed point is then where
            # the exact gradient vanishes).
            matrix_ = matrix_ + np.outer(stacked, (gradient - matrix_.T @ stacked) / norm2)
        return stacked, matrix_, unmeasured

    def stationarity_step(self, theta: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
        """The largest move, relative to each group's size, of the bounded Gauss-Newton step at ``theta`` whose
        gradient is the exact one (the duals solved, the rank-one correction applied): about zero where the
        exact gradient vanishes, and where the chord's steps settled elsewhere (their Jacobian's own fixed point,
        which the duals below round-off do not correct) the way on. Infinite where the residual is undefined
        at ``theta``."""
        # One evaluation with the duals, not limited by the auto path's conjugate-gradient budget (a check
        # that raised Unsuited would throw away the result it checks).
        self._with_duals, limit, self.max_cg_iterations = True, self.max_cg_iterations, None
        try:
            state = self.evaluate(theta)
        finally:
            self._with_duals, self.max_cg_iterations = False, limit
        if state is None:
            return float("inf")
        return self._relative(bounded_gauss_newton_step(state[1], state[0], theta, lower, upper), theta)

    def fixed_interface(self, theta: np.ndarray, below: float) -> tuple[np.ndarray, np.ndarray]:
        """As the direct elimination's (:meth:`_DirectCondensation.fixed_interface`), where the lowest ratio is
        below ``below``; above it only the lowest few Ritz values of ``(K_dd(theta), M_dd)`` by LOBPCG
        preconditioned by the current factorization (upper bounds, to ``CONDENSATION_FIXED_INTERFACE_LOBPCG_RTOL``
        of their residual's scale;
        the full eigensolution took 5.3 s, two floors, on the 100,800-DOF plate), and no DOFs."""
        lowest = self._lowest_fixed_interface(self.stiffness.unmeasured(theta))
        if lowest is not None:
            values, converged = lowest
            ratios = values / float(self.lam.max())
            # An upper bound that missed its tolerance is trusted only well above ``below`` (far from the factored
            # values ten iterations left the lowest 12 % high in a review's experiment).
            if ratios[0] >= (below if converged else CONDENSATION_FIXED_INTERFACE_UNCONVERGED * below):
                return ratios, np.zeros(0, dtype=int)
        return super().fixed_interface(theta, below)

    def _lowest_fixed_interface(self, k_dd: Any) -> tuple[np.ndarray, bool] | None:
        """The lowest CONDENSATION_FIXED_INTERFACE_LOBPCG_VECTORS Ritz values of ``(k_dd, M_dd)`` by LOBPCG
        preconditioned by the current factorization, ascending (upper bounds of the eigenvalues), and whether
        the lowest one's residual met the tolerance; None where the model is too small for them or LOBPCG fails."""
        n = self.d.size
        count = min(CONDENSATION_FIXED_INTERFACE_LOBPCG_VECTORS, n // 5)
        if count < 1:
            return None
        # From the last call's Ritz vectors (the start's, for the report at the result), else a fixed start: a
        # reproducible report.
        start = self._ritz_vectors
        if start is None:
            start = np.random.default_rng(0).standard_normal((n, count))
        # The residual's scale for M-normalized vectors at the band's top (units of K_dd x).
        scale = float(self.lam.max()) * float(np.sqrt(np.abs(self.m_dd.diagonal()).max()))
        operator = spla.LinearOperator((n, n), matvec=self.factor.solve, matmat=self.factor.solve, dtype=float)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # a run that misses the tolerance is judged by the caller
                values, vectors = spla.lobpcg(
                    k_dd,
                    start,
                    B=self.m_dd,
                    M=operator,
                    largest=False,
                    tol=CONDENSATION_FIXED_INTERFACE_LOBPCG_RTOL * scale,
                    maxiter=CONDENSATION_FIXED_INTERFACE_LOBPCG_ITER,
                )
        except (np.linalg.LinAlgError, ValueError):
            return None
        values, vectors = np.asarray(values), np.asarray(vectors)
        if not (np.all(np.isfinite(values)) and np.all(np.isfinite(vectors))):
            return None
        self._ritz_vectors = vectors
        # Whether the lowest (the one the callers judge by) met the tolerance; the higher ones settle more slowly.
        first = vectors[:, int(np.argmin(values))]
        residual = float(np.linalg.norm(np.asarray(k_dd @ first) - np.asarray(self.m_dd @ first) * float(values.min())))
        return np.sort(values), residual <= CONDENSATION_FIXED_INTERFACE_LOBPCG_RTOL * scale

    def undefined_at_start(self) -> Exception:
        return NotDefinite(
            "the iterative elimination cannot run at the start (the nominal values moved into the bounds): some "
            "measured eigenvalue lies above the lowest eigenvalue of the model with the test DOFs fixed (its "
            "D_dd = K_dd - lambda M_dd is not positive definite), or a mode's conjugate gradients did not "
            f"converge in {CONDENSATION_CG_MAX_ITER} iterations; use elimination='direct' or 'subspace'"
        )

    def counts(self) -> dict[str, Any]:
        return {
            "factorizations": self.factorizations,
            "solves": self.solves,
            "cg_iterations": self.iterations,
            "adjoint_refreshes": self.refreshes,
            "adjoint_order": len(self._adjoint_terms),
            "series_bound": self.series_bound,
        }

    def summary(self) -> str:
        jacobian = "the Jacobian through that shift's adjoint"
        if self._adjoint_terms:
            jacobian += f" to order {len(self._adjoint_terms)} in lambda_i - sigma"
        if self.refined:
            jacobian += f", formed again {self.refreshes} time(s) where theta moved"
        return (
            f"each mode's expansion by conjugate gradients preconditioned by a factorization of K_dd - sigma M_dd "
            f"({self.factorizations} in all; {self.iterations} block iterations, {self.solves} solved columns), "
            f"{jacobian}"
        )


def block_conjugate_gradients(
    apply: Any, precondition: Any, rhs: np.ndarray, start: np.ndarray, rtol: float, max_iter: int | None = None
) -> tuple[np.ndarray, int] | None:
    """Preconditioned conjugate gradients on each column of ``rhs`` at once (each its own coefficients).

    ``apply(vectors, columns)`` is the operator on those columns of the block (``columns`` their indices:
    a column that has converged is neither applied nor preconditioned again). Stops where every column's
    preconditioned residual ``||M^{-1} r_i||`` is at most ``rtol`` times ``||x_i||``; None where a search
    direction meets a curvature that is not positive (the operator is not definite) or ``max_iter``
    (``CONDENSATION_CG_MAX_ITER``) iterations pass first. Returns the solutions and the iterations taken.
    """
    limit = CONDENSATION_CG_MAX_ITER if max_iter is None else max_iter
    x = np.array(start, dtype=np.float64, order="F", copy=True)
    active = np.arange(x.shape[1])
    residual = rhs - apply(x, active)
    z = precondition(residual)
    direction = z.copy()
    rz = _column_dots(residual, z)
    for iteration in range(limit + 1):
        waiting = _column_dots(z, z) > rtol**2 * _column_dots(x[:, active], x[:, active])
        if not np.any(waiting):
            return x, iteration
        if iteration == limit:
            return None
        if not np.all(waiting):  # the columns that have converged drop out
            active, residual, direction, rz = active[waiting], residual[:, waiting], direction[:, waiting], rz[waiting]
        product = apply(direction, active)
        curvature = _column_dots(direction, product)
        moving = _column_dots(direction, direction) > 0
        if np.any(moving & ~(curvature > 0)):
            return None
        alpha = np.divide(rz, curvature, out=np.zeros_like(rz), where=moving)
        x[:, active] += direction * alpha
        residual -= product * alpha
        z = precondition(residual)
        rz_next = _column_dots(residual, z)
        beta = np.divide(rz_next, rz, out=np.zeros_like(rz), where=rz != 0)
        direction = z + direction * beta
        rz = rz_next
    return None  # pragma: no cover (the loop returns)


def _column_dots(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Each column's inner product."""
    return np.einsum("ij,ij->j", left, right)


def _group_maps(model: ParameterizedModel) -> tuple[list[Any], list[np.ndarray]]:
    """Each group's ``(S_j, w_j)`` with ``K_j = S_j^T diag(w_j) S_j`` on the rows it acts through: its elements'
    deformations where the model has them, else ``S_j`` the rows it reaches of ``K_j`` itself and ``w_j = 1``
    (``K_j psi = S_j^T ...`` is then not formed: only ``W_0^T K_j psi = (S_j W_0)^T (S_j psi)`` restricted
    to those rows, with ``S_j`` the selection of the rows)."""
    if model.deformations is not None:
        return (
            [sp.csr_array(B) for B, _ in model.deformations],
            [np.asarray(k, dtype=np.float64)[:, None] for _, k in model.deformations],
        )
    maps, weights = [], []
    for group in model.groups:
        csr = sp.csr_array(group)
        rows = np.flatnonzero(np.diff(csr.indptr))
        maps.append(_RowsOf(csr, rows))
        weights.append(np.ones((rows.size, 1)))
    return maps, weights


class _RowsOf:
    """``K_j``'s rows that are not empty (shape ``(rows, n)``), for the groups of a model without element data:
    the adjoint is mapped through them and the forces are ``psi``'s ``rows``, since ``(K_j W_0)[rows]^T
    psi[rows]`` is ``W_0^T K_j psi``."""

    def __init__(self, matrix: sp.csr_array, rows: np.ndarray) -> None:
        self.matrix, self.rows = matrix[rows], rows
        self.shape = (rows.size, matrix.shape[1])

    def operand(self) -> sp.csr_array:
        return self.matrix


def _operand(matrix: Any) -> sp.csr_array:
    """The sparse map ``S_j`` (rows, n), or for a model without element data ``K_j``'s rows."""
    return matrix.operand() if isinstance(matrix, _RowsOf) else sp.csr_array(matrix)
