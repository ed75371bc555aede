"""Iterative sensitivity updating: Gauss-Newton on eigenvalue and mode-shape residuals."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.optimize
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._defaults import (
    DAMPING_DECREASE,
    DAMPING_INCREASE,
    DENSE_EIGEN_LIMIT,
    MAX_DAMPING,
    MIN_DAMPING,
    ML_TRUST_RADIUS,
    SENSITIVITY_ACTIVE_RTOL,
    STEP_TEST_DAMPING,
)
from .._linalg._checks import flag, index_scalar, is_choice, readonly, real_scalar
from .._linalg._gauss_newton import LevenbergMarquardt, damped_gauss_newton
from ..correlation._mac import model_mac
from ..errors import DataError, IdentifiabilityError, ModelError, SolverError
from ..modal._modal_data import ModalData
from ..modal._normal_modes import lowest_modes
from ..model._parameterized import ParameterizedModel, require_model
from ..result import MAX_ITER, OPTIMAL, STALLED, IterationRecord, UpdateResult, group_result
from ..solvers.bounds import Bounds, resolve_bounds, snap_to_bounds, value_tolerance
from ..system._identifiability import diagnose_matrix
from ..updating._ml import scaled_step_record
from ._common import require_data

__all__ = ["DERIVATIVES", "sensitivity"]

#: How eigenvector derivatives are computed for the mode-shape residuals.
DERIVATIVES = ("modal", "nelson")


class _State(NamedTuple):
    theta: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray  # with respect to x = theta / scale
    partners: np.ndarray
    macs: np.ndarray
    eigenvalues: np.ndarray

    @property
    def norm(self) -> float:
        return float(np.linalg.norm(self.residual))


def sensitivity(
    model: ParameterizedModel,
    data: ModalData,
    *,
    bounds: Bounds = None,
    max_iter: int = 50,
    tol: float = 1e-8,
    residual_tol: float = 1e-10,
    shapes: bool = True,
    shape_weight: float = 1.0,
    derivative: str = "modal",
    n_modes: int | None = None,
    damping: float = 1e-3,
) -> UpdateResult:
    """Update the group values by Gauss-Newton on eigenvalue (and mode-shape) residuals.

    The iterative penalty method of commercial updating tools (Friswell and
    Mottershead, *Finite Element Model Updating in Structural Dynamics*, 1995,
    ch. 7; Collins et al., AIAA J. 12, 1974, without the statistical weights).
    Each iteration solves the model's eigenproblem once
    (:func:`cvxupdate.normal_modes`; shift-invert Lanczos for sparse models),
    pairs its modes with the measured ones by MAC at the test DOFs, and takes
    a Gauss-Newton step on

    - the relative eigenvalue residuals ``(lambda_i - lambda_i(theta)) / lambda_i``,
      with ``d lambda_i / d theta_j = phi_i^T K_j phi_i`` (mass-normalized modes);
    - when ``shapes``, the differences of the unit-norm measured and model
      shapes at the test DOFs, with eigenvector derivatives from the modal
      method (the computed modes, truncated) or Nelson's method (exact, one
      sparse factorization per mode and iteration).

    The Gauss-Newton step is damped (Levenberg-Marquardt, Marquardt's scaling
    ``mu diag(J^T J)``; ``mu`` shrinks after a step that lowers the residual
    and grows until one does), held to a trust region (no group changes by
    more than ``ML_TRUST_RADIUS`` of ``|theta0|`` per step, the safeguard of the
    maximum-likelihood refinement), and bounded (``scipy.optimize.lsq_linear``)
    when bounds are given. When the run ends with model modes paired out of
    frequency order (two modes swapped partners on the way), it continues from
    the fit of the lowest half of the modes and keeps the lower residual. It stops when the relative step
    ``||delta theta / |theta0| ||`` falls below ``tol`` or the residual norm
    below ``residual_tol``.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model; iterations start from its nominal values.
    data : ModalData
        Measured modes (at any subset of DOFs) and their eigenvalues.
    bounds : None or (lower, upper)
        Bounds on ``theta``, as for :func:`cvxupdate.update`. The start is
        projected onto them.
    max_iter : int, default 50
        Most iterations (eigensolutions after the first).
    tol : float, default 1e-8
        Stop when the relative step is below this.
    residual_tol : float, default 1e-10
        Stop when the residual norm is below this.
    shapes : bool, default True
        Include mode-shape residuals. Without them there are only ``m``
        equations, so ``m >= p`` eigenvalues are needed.
    shape_weight : float, default 1
        Weight of the shape residuals against the eigenvalue residuals.
    derivative : {"modal", "nelson"}, default "modal"
        Eigenvector derivative for the shape residuals.
    n_modes : int, optional
        How many model modes each eigensolution computes (the pairing and the
        modal derivative use them); ``min(n, 2 m + 6)`` when None.
    damping : float, default 1e-3
        The initial Levenberg-Marquardt damping ``mu`` (0 starts with a plain
        Gauss-Newton step).

    Returns
    -------
    UpdateResult
        ``method="sensitivity"``; ``status`` is ``"optimal"`` when the stopping
        rule was met, ``"stalled"`` when no damped step lowers the residual and
        ``"max_iter"`` otherwise (both with ``converged=False`` and a warning).
        ``history`` holds one :class:`~cvxupdate.iterated.IterationRecord` per step;
        ``residual_norm`` is the final weighted residual norm. ``details``:
        ``"pairs"`` (the model mode paired with each measured mode), ``"mac"``,
        ``"eigenvalues"`` (of the paired model modes), ``"n_eigensolutions"``,
        ``"jacobian"`` (at the solution, with respect to ``theta``).

    Raises
    ------
    DataError
        On bad options or data that do not fit the model.
    BoundsError
        On malformed bounds.
    IdentifiabilityError
        If the residuals cannot determine every group at the start.
    SolverError
        If an eigensolution or a Nelson solve fails.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> res = cu.methods.sensitivity(problem.model, problem.exact_modes(2))
    >>> res.converged, res.theta.round(6).tolist()
    (True, [1000.0, 10.0, 900.0, 100.0, 1.5, 2.0])
    """
    model = require_model(model)
    data = require_data(data)
    dofs = data.model_dofs(model.n_dof)
    max_iter = index_scalar(max_iter, "max_iter", DataError)
    shapes = flag(shapes, "shapes", DataError)
    for name, value in (
        ("tol", tol),
        ("residual_tol", residual_tol),
        ("shape_weight", shape_weight),
        ("damping", damping),
    ):
        real_scalar(value, name, DataError, low=0.0)
    if not is_choice(derivative, DERIVATIVES):
        raise DataError(f"unknown derivative {derivative!r}; choose one of {list(DERIVATIVES)}")
    m = data.n_modes
    n = model.n_dof
    if n_modes is None:
        n_modes = min(n, 2 * m + 6)
    n_modes = index_scalar(n_modes, "n_modes", DataError, upper=n + 1)
    if n_modes < m:
        raise DataError(f"n_modes = {n_modes} is fewer than the {m} measured modes")
    if n > DENSE_EIGEN_LIMIT and n_modes >= n:
        n_modes = n - 1
    lower, upper = resolve_bounds(bounds, model.nominal, model.names)
    scale = np.where(model.nominal != 0, np.abs(model.nominal), 1.0)
    problem = _Problem(model, data, dofs, shapes, float(shape_weight), derivative, n_modes, scale)

    theta = np.clip(np.array(model.nominal, dtype=np.float64), lower, upper)
    state = problem.evaluate(theta)
    assert state is not None, "evaluate() raises a SolverError rather than returning None without reject_failure"
    _check_identifiable(state.jacobian, model.names, shapes, data)
    history: list[IterationRecord] = []
    schedule = (DAMPING_DECREASE, DAMPING_INCREASE, MIN_DAMPING, MAX_DAMPING)
    lm = LevenbergMarquardt(
        lambda state: state.jacobian,
        lambda state: state.residual,
        lambda state: state.norm,
        lower,
        upper,
        scale,
        damping=float(damping),
        schedule=schedule,
        radius=ML_TRUST_RADIUS,
    )

    def step_taken(iteration: int, previous: np.ndarray, theta: np.ndarray, state: _State) -> bool:
        record, step_norm = scaled_step_record(iteration, previous, theta, state, scale, lm.mu)
        history.append(record)
        # A short step counts only when it is (nearly) the Gauss-Newton step, not one shortened by damping.
        small = step_norm <= tol * max(1.0, float(np.linalg.norm(theta / scale))) and lm.mu <= STEP_TEST_DAMPING
        return small or state.norm <= residual_tol

    converged = state.norm <= residual_tol
    stalled = False
    if not converged:
        end = damped_gauss_newton(
            lambda trial: problem.evaluate(trial, reject_failure=True),
            theta,
            state,
            lm,
            max_iter=max_iter,
            step_taken=step_taken,
        )
        theta, state, converged, stalled = end.theta, end.state, end.converged, end.stalled
        order = np.argsort(data.eigenvalues)
        if not state.norm <= residual_tol and m > 1 and np.any(np.diff(state.partners[order]) <= 0):
            # Model modes paired out of frequency order: two modes swapped partners on the way (a local
            # minimum). Continue from the fit of the lowest half of the modes, whose pairing is unambiguous.
            lowest = sorted(order[: (m + 1) // 2].tolist())
            try:
                part = sensitivity(
                    model, data.select(lowest), bounds=bounds, max_iter=max_iter, tol=tol,
                    residual_tol=residual_tol, shapes=shapes, shape_weight=shape_weight, derivative=derivative,
                    damping=damping,
                )  # fmt: skip
            except (DataError, IdentifiabilityError, SolverError):  # the half may not determine every group
                part = None
            restart = None if part is None else problem.evaluate(np.array(part.theta), reject_failure=True)
            if restart is not None:
                lm.mu = float(damping)
                again = damped_gauss_newton(
                    lambda trial: problem.evaluate(trial, reject_failure=True),
                    restart.theta,
                    restart,
                    lm,
                    max_iter=max_iter,
                    step_taken=step_taken,
                )
                if again.state.norm < state.norm:
                    theta, state, converged, stalled = again.theta, again.state, again.converged, again.stalled

    warnings: tuple[str, ...] = ()
    if stalled:
        warnings = (
            f"sensitivity stalled after {len(history)} iterations: no step reduces the residual "
            f"{state.norm:.3g} (a local minimum, or modes that swap partners)",
        )
    elif not converged:
        warnings = (f"sensitivity did not meet its stopping rule in {len(history)} iterations (max_iter={max_iter})",)
    if state.macs.min() < 0.5:
        warnings += (f"a measured mode pairs with MAC {state.macs.min():.3f} < 0.5; check the pairing",)
    theta, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, SENSITIVITY_ACTIVE_RTOL, scale))
    return group_result(
        model,
        theta,
        method="sensitivity",
        message=(
            f"Gauss-Newton on {m} eigenvalue{' and mode-shape' if shapes else ''} residuals ({derivative} "
            f"derivatives), {len(history)} iterations, {problem.eigensolutions} eigensolutions"
        ),
        residual_norm=state.norm,
        active_bounds=active,
        status=OPTIMAL if converged else (STALLED if stalled else MAX_ITER),
        history=tuple(history),
        converged=bool(converged),
        warnings=warnings,
        details={
            "pairs": readonly(state.partners.copy()),
            "mac": readonly(state.macs.copy()),
            "eigenvalues": readonly(state.eigenvalues.copy()),
            "n_eigensolutions": problem.eigensolutions,
            "jacobian": readonly(state.jacobian / scale),
        },
    )


class _Problem:
    """Residuals and Jacobian of the measured data against the model at ``theta``."""

    def __init__(self, model, data, dofs, shapes, shape_weight, derivative, n_modes, scale) -> None:
        self.model = model
        self.measured = data.eigenvalues
        measured = np.array(data.shapes)
        self.measured_shapes = measured / np.linalg.norm(measured, axis=0)
        self.dofs = dofs
        self.shapes = shapes
        self.shape_weight = shape_weight
        self.derivative = derivative
        self.n_modes = n_modes
        self.scale = scale
        self.eigensolutions = 0

    def evaluate(self, theta: np.ndarray, reject_failure: bool = False) -> _State | None:
        model = self.model
        try:
            modes = lowest_modes(model, theta, n_modes=self.n_modes, definite=reject_failure)
        except ModelError as exc:
            if reject_failure:  # a trial point with a mechanism: the step was too long
                return None
            raise SolverError(
                f"the eigensolution at theta = {np.array2string(theta, precision=6)} failed: {exc}"
            ) from None
        except (RuntimeError, spla.ArpackError) as exc:
            raise SolverError(f"the eigensolution did not converge: {exc}") from None
        self.eigensolutions += 1
        phi = np.array(modes.shapes)
        lam = np.array(modes.eigenvalues)
        macs_all = model_mac(self.measured_shapes, phi[self.dofs])
        rows, cols = scipy.optimize.linear_sum_assignment(macs_all, maximize=True)
        partners = cols[np.argsort(rows)]
        macs = macs_all[np.arange(partners.size), partners]
        paired = phi[:, partners]
        k_phi = [group @ paired for group in model.groups]  # K_j phi_i for the paired modes
        d_lambda = np.column_stack([np.einsum("ij,ij->j", paired, kp) for kp in k_phi])  # (m, p)
        residual = [(self.measured - lam[partners]) / self.measured]
        jacobian = [d_lambda / self.measured[:, None]]
        if self.shapes:
            shape_res, shape_jac = self._shape_terms(theta, phi, lam, partners, k_phi, d_lambda)
            residual.append(self.shape_weight * shape_res)
            jacobian.append(self.shape_weight * shape_jac)
        return _State(
            theta=theta,
            residual=np.concatenate(residual),
            jacobian=np.vstack(jacobian) * self.scale,
            partners=partners,
            macs=macs,
            eigenvalues=lam[partners],
        )

    def _shape_terms(self, theta, phi, lam, partners, k_phi, d_lambda):
        """Unit-norm shape differences at the test DOFs and their derivatives."""
        p = len(k_phi)
        residuals, jacobians = [], []
        # phi_k^T K_j phi_i for every computed mode k, paired mode i and group j: (modes, m, p), with
        # no (n, p) block per mode (the modal method needs only these and the shapes at the test DOFs).
        coupling = np.stack([phi.T @ kp for kp in k_phi], axis=2) if self.derivative == "modal" else None
        for i, mode in enumerate(partners):
            at_dofs = phi[self.dofs, mode]
            norm = np.linalg.norm(at_dofs)
            unit = at_dofs / norm
            target = self.measured_shapes[:, i]
            sign = 1.0 if unit @ target >= 0 else -1.0
            residuals.append(sign * target - unit)
            d_at = self._eigenvector_derivatives(theta, phi, lam, mode, i, k_phi, d_lambda, coupling)  # (r, p)
            # d(unit) = (I - u u^T) d(phi_d) / ||phi_d||; the Jacobian is that of the model side.
            jacobians.append((d_at - np.outer(unit, unit @ d_at)) / norm)
        return np.concatenate(residuals), np.vstack(jacobians).reshape(-1, p)

    def _eigenvector_derivatives(self, theta, phi, lam, mode, i, k_phi, d_lambda, coupling) -> np.ndarray:
        """``d phi_mode / d theta_j`` at the test DOFs for every group j, as an (r, p) array."""
        if self.derivative == "modal":
            others = np.array([k for k in range(phi.shape[1]) if k != mode])
            if others.size == 0:
                return np.zeros((self.dofs.size, len(k_phi)))
            gaps = lam[mode] - lam[others]
            # A repeated eigenvalue has no unique eigenvector derivative: leave that partner out.
            close = np.abs(gaps) <= 1e-10 * abs(lam[mode])
            inverse = np.divide(1.0, gaps, out=np.zeros_like(gaps), where=~close)
            return phi[np.ix_(self.dofs, others)] @ (coupling[others, i, :] * inverse[:, None])
        forces = np.column_stack([kp[:, i] for kp in k_phi])  # K_j phi_i
        return self._nelson(theta, phi[:, mode], lam[mode], forces, d_lambda[i])[self.dofs]

    def _nelson(self, theta, vector, value, forces, d_value) -> np.ndarray:
        """Nelson's method (AIAA J. 14, 1976) for a mass-normalized mode and constant mass."""
        model = self.model
        pivot = int(np.argmax(np.abs(vector)))
        operator = sp.lil_array(model.stiffness(theta) - value * model.mass)
        operator[pivot, :] = 0
        operator[:, pivot] = 0
        operator[pivot, pivot] = 1.0
        rhs = -(forces - (model.mass @ vector)[:, None] * d_value)
        rhs[pivot] = 0
        try:
            solution = spla.splu(sp.csc_array(operator)).solve(rhs)
        except RuntimeError as exc:
            raise SolverError(f"Nelson's method: K - lambda M is singular with DOF {pivot} removed ({exc})") from None
        if solution.ndim == 1:
            solution = solution[:, None]
        weight = vector @ (model.mass @ solution)  # c_j = -phi^T M v_j
        return solution - np.outer(vector, weight)


def _check_identifiable(jacobian: np.ndarray, names: tuple[str, ...], shapes: bool, data: ModalData) -> None:
    """The package's one identifiability diagnosis, on the Jacobian of the residuals (columns in theta0 units)."""
    rows, p = jacobian.shape
    if rows < p:
        raise IdentifiabilityError(
            f"{rows} residuals cannot determine {p} groups; measure more modes"
            + ("" if shapes else " or use shapes=True")
        )
    diagnosis = diagnose_matrix(jacobian, np.ones(p), names, n_test_dofs=data.n_rows, n_modes=data.n_modes, subject="S")
    if diagnosis.silent:
        raise IdentifiabilityError(f"groups {list(diagnosis.silent)} do not affect the residuals")
    if not diagnosis.identifiable:
        raise IdentifiabilityError(
            f"the sensitivity matrix has rank < {p}: the residuals cannot tell every group apart"
            + ("" if shapes else "; use shapes=True")
        )
