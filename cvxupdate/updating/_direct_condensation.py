"""The exact path with no subspace: each mode's dynamic condensation by its own factorization.

The residual is the subspace path's (:mod:`._dynamic_condensation`): with the test
DOFs ``a``, the others ``d`` and ``D = K(theta) - lambda_i M``,

    e_i(theta) = D_aa phi_a,i + D_ad u_i,   u_i = -D_dd^{-1} D_da phi_a,i,

zero at the exact parameters. Here every evaluation factors ``D_dd(theta, lambda_i)``
for every mode (Cholesky where it is definite; where the model with the test DOFs
fixed has eigenvalues below ``lambda_i``, a failed Cholesky and then LU) and forms the exact Jacobian by the adjoint
of all ``p`` columns at once,

    J_i = [K_j psi_i]_a - Z_i^T [K_j psi_i]_d,   Z_i = D_dd^{-1} D_da   (r solves),

with ``psi_i = [phi_a,i; u_i]`` (or, with fewer groups than test DOFs, ``D_dd^{-1}``
of the ``p`` columns ``[K_j psi_i]_d`` directly). An evaluation costs ``m``
factorizations and ``m min(p, r)`` solves, however many groups there are. The
subspace path instead needs its subspace to hold the expansions' derivatives along
every direction its steps take, and at p = 1000 (the benchmark truss, RESULTS.md)
its Galerkin Jacobian led the steps astray; this path is the one for many groups.
The steps are the subspace path's: bounded Gauss-Newton in a trust region,
iteratively regularized toward the nominal values where the first step would leave
it (:class:`~cvxupdate._linalg._iterative_regularization.IterativeRegularization`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._defaults import (
    CONDENSATION_FIXED_INTERFACE_MODES,
    CONDENSATION_FIXED_INTERFACE_RTOL,
    CONDENSATION_NEAR_BAND,
    CONDENSATION_PRIOR_DECAY,
    CONDENSATION_PRIOR_FLOOR,
    CONDENSATION_PRIOR_RELEASE,
    CONDENSATION_RESIDUAL_ROUNDOFF,
    CONDENSATION_ROUNDOFF_FLAT,
    CONDENSATION_ROUNDOFF_STEPS,
    CONDENSATION_TRUST,
    DENSE_EIGEN_LIMIT,
    DYNAMIC_RESIDUAL_ACTIVE_RTOL,
)
from .._linalg._iterative_regularization import IterativeRegularization
from .._linalg.factorization import PatternFactorizer, SingularMatrixError, lu_solver
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ..model._partitioned import PartitionedStiffness, group_entries
from ..result import MAX_ITER, OPTIMAL, STALLED, IterationRecord, UpdateResult, group_result
from ..solvers.bounds import snap_to_bounds, value_tolerance
from ..system._identifiability import Identifiability, diagnose_matrix
from ._condensation_warnings import (
    fixed_interface_warnings,
    moving_dofs,
    relative_residual,
    residual_warnings,
    stop_warnings,
)
from ._dynamic_residual import bounded_descent

__all__ = ["at_box_edge", "direct_condensation", "steps_at_roundoff"]

#: Why a fixed-interface eigenvalue just above the band matters here: the condensations' poles are near.
NEAR_POLES = (
    "each mode's condensation has a pole there, near enough to bend the residual between the start and the solution"
)


class _DirectCondensation:
    """Every mode's condensation residual and its exact Jacobian at any theta, one factorization per mode."""

    #: The ``details["elimination"]`` of its results.
    elimination = "direct"

    def __init__(self, model: ParameterizedModel, data: ModalData, backend: str) -> None:
        self.model, self.backend = model, backend
        self.phi, self.lam = np.asarray(data.shapes), np.asarray(data.eigenvalues)
        self.a = np.asarray(data.model_dofs(model.n_dof))
        self.d = np.setdiff1d(np.arange(model.n_dof), self.a)
        self.m_dd, self.m_da, self.m_aa = self._blocks(model.mass.tocsr())
        #: K(theta)'s blocks at any theta, on one pattern; every group's entries with their owner (K_j psi for
        #: all j is one sparse (n, p) matrix).
        self.stiffness = PartitionedStiffness(model, self.a, self.d)
        self.group_entries = group_entries(model)
        self.factorizations = 0
        # Every mode's D_dd at every theta has one pattern (K_dd's and M_dd's, unless an entry cancels to
        # zero or a group is at zero): one symbolic analysis serves them while it lasts, where the backend
        # keeps one (CHOLMOD); another pattern is analyzed afresh.
        self.factorizer = PatternFactorizer(backend)

    def _blocks(self, matrix: sp.csr_array) -> tuple[Any, Any, Any]:
        rows_d = matrix[self.d]
        return rows_d[:, self.d].tocsc(), rows_d[:, self.a], matrix[self.a][:, self.a]

    def _solver(self, matrix: sp.csc_array) -> Callable[[np.ndarray], np.ndarray] | None:
        """``D_dd^{-1}``: Cholesky where definite, else LU (both counted in ``factorizations``); None where
        singular (a pole)."""
        self.factorizations += 1
        factor = self.factorizer.factor_if_definite(matrix)
        if factor is not None:
            return factor.solve
        self.factorizations += 1
        try:
            return lu_solver(matrix, scale=float(abs(matrix).max()))
        except SingularMatrixError:
            return None

    def residual_scale(self, theta: np.ndarray) -> float:
        """``||K_aa(theta) phi||``: the size of the terms that cancel in the residual."""
        k_aa = self.stiffness.measured(theta)
        return float(np.linalg.norm(k_aa @ self.phi))

    def evaluate(self, theta: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, Any, np.ndarray] | None:
        """The stacked residual (r m,), its exact Jacobian (r m, p; None unless ``jacobian``) and the
        expansions ``u`` (n_d, m); None where some ``D_dd(theta, lambda_i)`` is singular."""
        k_dd, k_da, k_aa = self.stiffness.blocks(theta)
        try:
            return self._evaluate(k_dd, k_da, k_aa, jacobian)
        except SingularMatrixError:  # an LU solve that was not finite: a pole, like a singular block
            return None

    def _evaluate(self, k_dd: Any, k_da: Any, k_aa: Any, jacobian: bool) -> tuple[np.ndarray, Any, np.ndarray] | None:
        n, p, m = self.model.n_dof, self.model.n_groups, self.lam.size
        residuals, jacobians = [], []
        unmeasured = np.empty((self.d.size, m))
        for i, lam in enumerate(self.lam):
            solve = self._solver((k_dd - lam * self.m_dd).tocsc())
            if solve is None:
                return None
            d_da = k_da - lam * self.m_da
            phi = self.phi[:, i]
            unmeasured[:, i] = -solve(d_da @ phi)
            residuals.append((k_aa - lam * self.m_aa) @ phi + d_da.T @ unmeasured[:, i])
            if jacobian:
                psi = np.empty(n)
                psi[self.a], psi[self.d] = phi, unmeasured[:, i]
                rows, cols, entries, owner = self.group_entries
                loads = sp.coo_array((entries * psi[cols], (rows, owner)), shape=(n, p)).tocsr()  # column j: K_j psi_i
                if p < self.a.size:  # D_ad D_dd^{-1} [K_j psi_i]_d: p solves
                    jacobians.append(loads[self.a].toarray() - d_da.T @ solve(loads[self.d].toarray()))
                else:  # by the adjoint Z_i = D_dd^{-1} D_da: r solves
                    adjoint = solve(d_da.toarray())
                    jacobians.append(loads[self.a].toarray() - (loads[self.d].T @ adjoint).T)
        return np.concatenate(residuals), (np.vstack(jacobians) if jacobian else None), unmeasured

    def fixed_interface(self, theta: np.ndarray, below: float) -> tuple[np.ndarray, np.ndarray]:
        """The lowest ``CONDENSATION_FIXED_INTERFACE_MODES`` eigenvalues of the model with the test DOFs fixed,
        ``(K_dd(theta), M_dd)``, over the highest measured one (ascending), and, for those below ``below``,
        the model DOFs at which their modes move most (each once). ``[-inf]`` (and no DOFs) where
        ``K_dd(theta)`` is not positive definite beyond the dense eigensolution's size (its factorization
        fails; the eigenvalues below zero are then not computed); empty where the eigensolution fails."""
        k_dd = self.stiffness.unmeasured(theta)
        try:
            modes = self._lowest_modes(k_dd)
        except (np.linalg.LinAlgError, ValueError, spla.ArpackError):  # SingularMatrixError is a LinAlgError
            return np.zeros(0), np.zeros(0, dtype=int)
        if modes is None:
            return np.array([-np.inf]), np.zeros(0, dtype=int)
        values, vectors = modes
        order = np.argsort(values)
        ratios, vectors = values[order] / float(self.lam.max()), vectors[:, order]
        return ratios, moving_dofs(vectors[:, ratios < below], self.d)

    def _lowest_modes(self, k_dd: sp.csc_array) -> tuple[np.ndarray, np.ndarray] | None:
        """The lowest eigenpairs of ``(K_dd, M_dd)``: dense up to ``DENSE_EIGEN_LIMIT`` DOFs (where ``M_dd`` is
        definite), else by shift-invert about zero with the Cholesky factorization of ``K_dd`` (``M_dd``
        semi-definite is enough), to ``CONDENSATION_FIXED_INTERFACE_RTOL``; None where that factorization
        finds ``K_dd`` not positive definite (shift-invert about zero would return the eigenvalues nearest
        zero, not the lowest)."""
        n = self.d.size
        if n <= DENSE_EIGEN_LIMIT:
            last = min(CONDENSATION_FIXED_INTERFACE_MODES, n) - 1
            try:
                return scipy.linalg.eigh(k_dd.toarray(), self.m_dd.toarray(), subset_by_index=(0, last))
            except np.linalg.LinAlgError:  # M_dd not definite (massless DOFs): shift-invert, below
                if n < 2:
                    raise
        factor = self.factorizer.factor_if_definite(k_dd, strict=True)
        if factor is None:
            return None
        inverse = spla.LinearOperator((n, n), matvec=factor.solve, dtype=np.float64)
        start = np.random.default_rng(0).standard_normal(n)  # a fixed start vector: a reproducible report
        return spla.eigsh(
            k_dd,
            k=min(CONDENSATION_FIXED_INTERFACE_MODES, n - 1),
            M=self.m_dd,
            sigma=0.0,
            which="LM",
            OPinv=inverse,
            v0=start,
            tol=CONDENSATION_FIXED_INTERFACE_RTOL,
        )

    def undefined_at_start(self) -> Exception:
        """What to raise where the residual is undefined at the start."""
        return DataError(
            "a measured eigenvalue coincides with an eigenvalue of the model with the test DOFs fixed at the "
            "start (the nominal values moved into the bounds): its unmeasured components are not determined; "
            "measure other DOFs"
        )

    def summary(self) -> str:
        """How the unmeasured DOFs were eliminated, for the result's message."""
        return f"each mode's block factored at every evaluation ({self.factorizations} factorizations in all)"

    def counts(self) -> dict[str, Any]:
        """What the elimination did, for the result's details."""
        return {"factorizations": self.factorizations}

    def diagnose(self, jacobian: np.ndarray) -> Identifiability:
        """The identifiability diagnosis of the Jacobian (``J``, its columns the groups)."""
        model = self.model
        return diagnose_matrix(
            jacobian, model.nominal, model.names, n_test_dofs=self.a.size, n_modes=self.lam.size, subject="J"
        )


def direct_condensation(
    model: ParameterizedModel,
    data: ModalData,
    reference: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    tol: float,
    max_iter: int,
    backend: str,
    method: str,
    start: np.ndarray | None = None,
    problem: _DirectCondensation | None = None,
    start_name: str = "subspace",
) -> UpdateResult:
    """Minimize ``sum_i ||e_i(theta)||^2`` (Eq. 2 at the test DOFs, each mode's unmeasured DOFs eliminated
    exactly) by Gauss-Newton with the exact Jacobian, one factorization per mode and evaluation.

    Reached as ``cu.update(model, data, reduction="dynamic", elimination="direct")``; the
    inputs are checked there (:func:`~cvxupdate.updating._dynamic_condensation.dynamic_condensation`).

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Measured shapes at a subset of the DOFs and their eigenvalues.
    reference : (p,) numpy.ndarray
        The nominal values moved into the bounds: the start, and the prior's center.
    lower, upper : (p,) numpy.ndarray
        Held in every step.
    tol : float
        Stop when the relative change of theta falls to ``tol`` (or the residual to its round-off).
    max_iter : int
        At most this many Gauss-Newton steps.
    backend : str
        The factorization of each ``D_dd`` where it is definite (:func:`cvxupdate.factorize`).
    method : str
        The method name the result carries (the exact path's).
    start : (p,) numpy.ndarray, optional
        Where the steps start, within the bounds (a subspace run's result that did not converge), unless
        its residual is undefined there (a pole); else, and by default, at ``reference``. From ``start``
        the steps are not regularized toward ``reference``.
    start_name : str, default "subspace"
        What ``start`` is, for ``details["start"]``: a subspace run's result, or ``"iterative"`` (an iterative
        elimination's that did not converge).
    problem : optional
        The residual and its Jacobian at any theta: by default each mode's block factored
        (``elimination="direct"``); the iterative elimination passes its own
        (:class:`~cvxupdate.updating._iterative_condensation.IterativeCondensation`).

    Returns
    -------
    UpdateResult
        ``details["elimination"]`` is ``"direct"``,
        ``details["factorizations"]`` how many ``D_dd`` were factored, ``details["prior_weight"]``
        the first step's prior weight over ``||J diag(|theta0|)||_2^2`` (0: not regularized),
        ``details["start"]`` ``"nominal"`` or ``start_name`` (from ``start``), ``details["start_residual"]``
        the residual norm there, ``details["expanded"]``, ``details["identifiability"]``,
        ``details["relative_residual"]``,
        ``details["fixed_interface"]`` and ``details["fixed_interface_dofs"]`` as on the subspace path
        (the fixed-interface ratio from the lowest ``CONDENSATION_FIXED_INTERFACE_MODES`` eigenvalues
        of ``(K_dd(theta), M_dd)`` at the result, not from Ritz values: exact, not an upper bound; one
        factorization of ``K_dd(theta)`` and about twenty solves, about one floor on the 96,000-DOF
        benchmark truss).

    Raises
    ------
    DataError
        If a measured eigenvalue is an eigenvalue of the model with the test DOFs fixed at the start.
    IdentifiabilityError
        If the Jacobian at the start does not determine every group.
    """
    if problem is None:
        problem = _DirectCondensation(model, data, backend)
    theta, state, begun = reference.copy(), None, "nominal"
    if start is not None:
        state = problem.evaluate(start)
        if state is not None:
            theta, begun = start.copy(), start_name
    if state is None:
        state = problem.evaluate(reference)
    if state is None:
        raise problem.undefined_at_start()
    problem.diagnose(state[1]).require()
    start_residual = float(np.linalg.norm(state[0]))
    # From a given start no prior: it would pull the steps back toward the nominal values the start has left
    # (the trust region still bounds each step).
    prior = None
    if begun == "nominal":
        prior = IterativeRegularization.start(
            state[1],
            state[0],
            theta,
            reference,
            max_step=CONDENSATION_TRUST,
            decay=CONDENSATION_PRIOR_DECAY,
            floor=CONDENSATION_PRIOR_FLOOR,
            release=CONDENSATION_PRIOR_RELEASE,
        )
    prior_weight = prior.relative if prior is not None else 0.0
    history: list[IterationRecord] = []
    status, at_roundoff = MAX_ITER, False
    for _ in range(max_iter):
        floor = (CONDENSATION_RESIDUAL_ROUNDOFF * problem.residual_scale(theta)) ** 2
        reach = CONDENSATION_TRUST * _sizes(theta, model.nominal)
        box_lower, box_upper = np.maximum(lower, theta - reach), np.minimum(upper, theta + reach)
        if prior is not None and prior.released(state[1], state[0], theta):
            prior = None  # in the linearization's reach: plain Gauss-Newton converges quadratically from here
        theta, state, status = _step(problem, theta, state, box_lower, box_upper, tol, history, floor, prior)
        prior = prior.decayed() if prior is not None else None
        # Settled only once the prior is gone: a weakly determined direction it still holds moves little
        # per step, and a short step there is not the answer.
        settled = status == OPTIMAL and prior is None and not at_box_edge(theta, box_lower, box_upper, lower, upper)
        if status == STALLED or settled:
            break
        if prior is None and steps_at_roundoff(history):
            status, at_roundoff = STALLED, True
            break
        status = MAX_ITER
    return _result(
        problem,
        theta,
        state,
        status,
        history,
        lower,
        upper,
        tol,
        prior_weight,
        method,
        begun,
        start_residual,
        at_roundoff,
    )


def steps_at_roundoff(history: list[IterationRecord]) -> bool:
    """Whether the Gauss-Newton steps stopped shrinking at the round-off of the residual's evaluation: none of
    the last ``CONDENSATION_ROUNDOFF_STEPS`` below the smallest step before them, and the residual norm flat
    over them (to ``CONDENSATION_ROUNDOFF_FLAT``, relative).

    With noisy modes and poles of the condensations in the band (the 3,000-DOF truss boom of
    ``benchmarks/bench_elimination_size.py``), the exact path's steps contracted to about 5e-8 of theta and then
    bounced between 1.3e-8 and 8.3e-8 for 18 steps, the residual norm the same to 13 digits, until
    ``max_iter``: there theta is determined only to that, and more steps cost factorizations and change
    nothing.
    """
    window = CONDENSATION_ROUNDOFF_STEPS
    if len(history) <= window:
        return False
    changes = [record.relative_change for record in history]
    norms = [record.residual_norm for record in history[-window - 1 :]]
    flat = max(norms) - min(norms) <= CONDENSATION_ROUNDOFF_FLAT * max(norms)
    return flat and min(changes[-window:]) >= min(changes[:-window])


def _step(
    problem: _DirectCondensation,
    theta: np.ndarray,
    state: tuple,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    history: list[IterationRecord],
    floor: float,
    prior: IterativeRegularization | None,
) -> tuple[np.ndarray, tuple, str]:
    """One bounded Gauss-Newton step (with a ``prior``, on the Tikhonov functional; its record carries the
    residual's own norm and the prior's relative weight as ``damping``)."""
    if prior is None:
        return bounded_descent(
            problem.evaluate, theta, state, lower, upper, tol, 1, history, floor, exact_jacobian=True
        )
    recorded = len(history)

    def regularized(trial: np.ndarray) -> tuple | None:
        evaluated = problem.evaluate(trial)
        return None if evaluated is None else prior.augment(trial, evaluated)

    theta, augmented, status = bounded_descent(
        regularized, theta, prior.augment(theta, state), lower, upper, tol, 1, history, floor, exact_jacobian=True
    )
    state = prior.strip(augmented)
    if len(history) > recorded:
        history[-1] = history[-1]._replace(residual_norm=float(np.linalg.norm(state[0])), damping=prior.relative)
    return theta, state, status


def _sizes(theta: np.ndarray, nominal: np.ndarray) -> np.ndarray:
    """Each group's size for the trust region: ``max(|theta|, |theta0|)``, or the largest of those (at least
    1) where both are zero."""
    size = np.maximum(np.abs(theta), np.abs(nominal))
    return np.where(size > 0, size, max(float(size.max()), 1.0))


def at_box_edge(
    theta: np.ndarray, box_lower: np.ndarray, box_upper: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> bool:
    """Whether theta sits on the trust region's edge where that edge is not a bound: a step cut by the trust
    region has not settled, however short (both eliminations' stopping rule)."""
    return bool(np.any(((theta <= box_lower) & (box_lower > lower)) | ((theta >= box_upper) & (box_upper < upper))))


def _result(
    problem: _DirectCondensation,
    theta: np.ndarray,
    state: tuple,
    status: str,
    history: list[IterationRecord],
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    prior_weight: float,
    method: str,
    start: str,
    start_residual: float,
    at_roundoff: bool,
) -> UpdateResult:
    model = problem.model
    theta, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, DYNAMIC_RESIDUAL_ACTIVE_RTOL))
    errors, jacobian, unmeasured = state
    if at_roundoff:  # stalled by steps_at_roundoff, not by the line search
        smallest = min(record.relative_change for record in history)
        warnings: tuple[str, ...] = (
            f"the Gauss-Newton steps stopped shrinking at about {smallest:.2g} of theta (the last "
            f"{CONDENSATION_ROUNDOFF_STEPS} no smaller, the residual flat to {CONDENSATION_ROUNDOFF_FLAT:g}): "
            "theta is determined to about that, not to tol = "
            f"{tol:g}, by the round-off of the residual's evaluation here or an oscillation the residual no "
            "longer resolves",
        )
    else:
        warnings = stop_warnings(status, history, tol, "max_iter steps")
    relative = relative_residual(errors, problem.residual_scale(theta))
    warnings += residual_warnings(relative)
    ratios, near_dofs = problem.fixed_interface(theta, CONDENSATION_NEAR_BAND)
    if status != OPTIMAL:
        warnings += fixed_interface_warnings(ratios, near_dofs, near=NEAR_POLES)
    shapes = np.empty((model.n_dof, problem.lam.size))
    shapes[problem.a], shapes[problem.d] = problem.phi, unmeasured
    details = {
        "elimination": problem.elimination,
        "expanded": ModalData(shapes, problem.lam),
        "iterations": len(history),
        "identifiability": problem.diagnose(jacobian),
        "start": start,
        "start_residual": start_residual,
        **problem.counts(),
        "prior_weight": prior_weight,
        "relative_residual": relative,
        "fixed_interface": float(ratios[0]) if ratios.size else np.inf,
        "fixed_interface_dofs": tuple(int(dof) for dof in near_dofs),
    }
    steps = len(history)
    message = f"dynamic condensation by Gauss-Newton from the {start} start, {problem.summary()}, {steps} step(s)"
    return group_result(
        model,
        theta,
        method=method,
        message=message,
        residual_norm=float(np.linalg.norm(errors)),
        active_bounds=active,
        details=details,
        status=status,
        system=None,
        history=tuple(history),
        converged=status == OPTIMAL,
        warnings=warnings,
    )
