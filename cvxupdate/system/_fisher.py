"""The output-error measurement model, its Fisher information and the Cramer-Rao lower bound.

The measured data are modelled as the model's modes plus Gaussian noise
(:class:`~cvxupdate.NoiseModel`):

- eigenvalues ``lambda_i = lambda_i(theta) + e_i``;
- shapes at the test DOFs ``y_i = c_i phi_i(theta)[dofs] + n_i`` with an
  unknown scale ``c_i`` per mode (a measured shape has no known normalization).

With ``W`` the whitening of each covariance (``W Sigma W^T = I``), the
noise-weighted residuals are ``W_l (lambda - lambda(theta))`` and, with the
scales projected out (variable projection, Golub and Pereyra 1973),
``(I - P_a) W y_i`` where ``a = W phi_i[dofs]``. Their Jacobian with respect to
``theta`` uses ``d lambda_i / d theta_j = phi_i^T K_j phi_i`` and the
eigenvector derivatives of :func:`~cvxupdate.modal._derivatives.eigen_derivatives` (dense, up to
``ML_DENSE_LIMIT`` DOFs) or :func:`~cvxupdate.modal._derivatives.modal_acceleration_derivatives`
(above: the computed modes and an iterated static correction, one factorization of ``K(theta)``).
The Fisher information of ``theta`` (the scales eliminated by their Schur
complement) is ``F = sum_i J_i^T J_i + D^T Sigma_l^-1 D`` with
``J_i = (I - P_a) W (c_i d phi_i[dofs] / d theta)`` and ``D = d lambda / d theta``;
its inverse is the Cramer-Rao lower bound on the covariance of any unbiased
estimator (Kay, *Fundamentals of Statistical Signal Processing: Estimation
Theory*, 1993, ch. 3). The maximum-likelihood refinement minimizes the same
residuals (``cvxupdate.updating._ml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg
import scipy.optimize

from .._defaults import ML_DENSE_LIMIT, RANK_RTOL, RIGID_EIGENVALUE_RTOL
from .._linalg._checks import finite_vector, integer_scalar, readonly
from .._linalg.factorization import factorize
from ..correlation._mac import model_mac
from ..errors import DataError, ModelError, ReductionError
from ..modal._derivatives import eigen_derivatives, modal_acceleration_derivatives
from ..modal._modal_data import ModalData
from ..modal._normal_modes import lowest_modes_and_factor
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction
from ._identifiability import Identifiability, diagnose_matrix
from ._noise import NoiseModel, as_noise_model

__all__ = [
    "CramerRao",
    "OutputError",
    "OutputErrorState",
    "bound_from_information",
    "crlb",
    "equation_error_covariance",
    "fisher_information",
]


class OutputErrorState(NamedTuple):
    """The output-error residuals and their derivatives at one ``theta``."""

    theta: np.ndarray
    residual: np.ndarray  # whitened data minus model, scales projected out
    jacobian: np.ndarray  # d(model prediction)/d theta, variable projection (with the residual term)
    information: np.ndarray  # rows whose Gram matrix is the Fisher information (no residual term)
    partners: np.ndarray
    macs: np.ndarray
    eigenvalues: np.ndarray
    scales: np.ndarray

    @property
    def cost(self) -> float:
        """The negative log-likelihood up to a constant, times 2: ``||residual||^2``."""
        return float(self.residual @ self.residual)

    @property
    def norm(self) -> float:
        return float(np.linalg.norm(self.residual))


class OutputError:
    """The noise-weighted output-error residuals of ``data`` against ``model``, evaluated at any ``theta``.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
    noise : NoiseModel
    n_modes : int, optional
        Model modes computed per evaluation (the MAC pairing picks among them);
        ``min(n, 2 m + 6)`` when None.

    Raises
    ------
    DataError
        If the noise model does not fit the data, or a used covariance is singular.
    """

    def __init__(self, model: ParameterizedModel, data: ModalData, noise: NoiseModel, n_modes: int | None = None):
        self.model = model
        self.data = data
        self.noise = noise
        self.dofs = data.model_dofs(model.n_dof)
        n, m = model.n_dof, data.n_modes
        if n_modes is not None:
            n_modes = integer_scalar(n_modes, "n_modes", DataError, low=1, expected="a positive number of model modes")
        self.n_modes = min(n if n_modes is None else n_modes, max(2 * m + 6, m)) if n_modes is None else n_modes
        self.n_modes = min(self.n_modes, n if n <= 2000 else n - 1)
        if self.n_modes < m:
            raise DataError(f"n_modes = {self.n_modes} is fewer than the {m} measured modes")
        self.eigen_white = None
        if noise.uses_eigenvalues:
            self._eigen_cov = noise.eigenvalue_covariance_of(data)
            self.eigen_white = _whitening(self._eigen_cov, "the eigenvalue covariance")
        self.shape_white: list[np.ndarray] = []
        if noise.uses_shapes:
            self.shape_white = [
                _whitening(noise.shape_covariance_of(data, i), f"the shape covariance of mode {i + 1}")
                for i in range(m)
            ]
        self.white_data = [_apply(w, data.shapes[:, i]) for i, w in enumerate(self.shape_white)]
        self.measured_unit = data.shapes / np.linalg.norm(data.shapes, axis=0)
        self.eigensolutions = 0
        self.dense = None
        if n <= ML_DENSE_LIMIT:  # small models: dense matrices once, no sparse assembly per evaluation
            self.dense = (
                model.fixed.toarray(),
                model.mass.toarray(),
                np.stack([_dense(group) for group in model.groups]),
            )

    def evaluate(self, theta: np.ndarray, *, reject_failure: bool = False) -> OutputErrorState | None:
        """The state at ``theta``; None when ``reject_failure`` and K(theta) is not positive definite.

        Raises
        ------
        ModelError
            If K(theta) has no elastic modes there (unless ``reject_failure``) or a
            paired eigenvalue is repeated.
        """
        model, data = self.model, self.data
        factor: Any = None  # the eigensolver's factorization of K(theta), on the sparse path
        if self.dense is not None:
            fixed, mass, groups = self.dense
            stiffness = fixed + np.tensordot(theta, groups, axes=1)
            lam, phi = scipy.linalg.eigh(stiffness, mass, subset_by_index=(0, self.n_modes - 1))
            if lam[0] <= RIGID_EIGENVALUE_RTOL * np.abs(lam).max():
                if reject_failure:
                    return None
                raise ModelError(f"K(theta) is not positive definite at theta = {np.array2string(theta, precision=6)}")
            dense: tuple[np.ndarray, np.ndarray, np.ndarray] | None = (stiffness, mass, groups)
        else:
            try:
                modes, factor = lowest_modes_and_factor(model, theta, n_modes=self.n_modes, definite=reject_failure)
            except ModelError:
                if reject_failure:
                    return None
                raise
            phi, lam = np.array(modes.shapes), np.array(modes.eigenvalues)
            dense = None
        self.eigensolutions += 1
        large = self.dense is None and bool(self.shape_white)
        macs_all = model_mac(self.measured_unit, phi[self.dofs])
        rows, cols = scipy.optimize.linear_sum_assignment(self._pair_costs(phi, lam, macs_all))
        partners = cols[np.argsort(rows)]
        macs = macs_all[np.arange(partners.size), partners]
        try:
            d_phi: np.ndarray | None
            if large:  # one factorization of K(theta) (the eigensolver's) instead of one bordered one per mode
                if factor is None:
                    factor = factorize(model.stiffness(theta), name="K(theta)")
                d_lambda, d_phi = modal_acceleration_derivatives(
                    model, phi, lam, partners, self.dofs, factor.solve, theta=theta
                )
            else:
                vectors = bool(self.shape_white)
                d_lambda, d_phi = eigen_derivatives(
                    model, theta, phi[:, partners], lam[partners], self.dofs, vectors=vectors, dense=dense
                )
        except (ModelError, ReductionError):
            if reject_failure:
                return None
            raise
        residuals, jacobians, information = [], [], []
        if self.eigen_white is not None:
            rows_l = _apply(self.eigen_white, np.column_stack([data.eigenvalues - lam[partners], d_lambda]))
            residuals.append(rows_l[:, 0])
            jacobians.append(rows_l[:, 1:])
            information.append(rows_l[:, 1:])
        scales = np.ones(data.n_modes)
        if self.shape_white:
            assert d_phi is not None
            if all(w.ndim == 1 for w in self.shape_white):  # diagonal covariances: every mode at once
                w = np.stack(self.shape_white)  # (m, r)
                a = w * phi[self.dofs][:, partners].T  # (m, r)
                b = np.stack(self.white_data)
                da = w[:, :, None] * d_phi  # (m, r, p)
                aa = np.einsum("ir,ir->i", a, a)
                scales = np.einsum("ir,ir->i", a, b) / aa
                e = b - scales[:, None] * a
                a_da = np.einsum("ir,irp->ip", a, da) / aa[:, None]
                e_da = np.einsum("ir,irp->ip", e, da) / aa[:, None]
                projected = scales[:, None, None] * (da - a[:, :, None] * a_da[:, None, :])
                p = model.n_groups
                residuals.append(e.ravel())
                jacobians.append((projected + a[:, :, None] * e_da[:, None, :]).reshape(-1, p))
                information.append(projected.reshape(-1, p))
            else:
                for i, mode in enumerate(partners):
                    w = self.shape_white[i]
                    a = _apply(w, phi[self.dofs, mode])
                    b = self.white_data[i]
                    da = _apply(w, d_phi[i])  # (r, p)
                    aa = float(a @ a)
                    c = float(a @ b) / aa
                    scales[i] = c
                    e = b - c * a
                    projected = c * (da - np.outer(a, a @ da) / aa)  # (I - P_a) W c d phi
                    residuals.append(e)
                    jacobians.append(projected + np.outer(a, e @ da) / aa)
                    information.append(projected)
        p = model.n_groups
        return OutputErrorState(
            theta=theta,
            residual=np.concatenate(residuals) if residuals else np.zeros(0),
            jacobian=np.vstack(jacobians) if jacobians else np.zeros((0, p)),
            information=np.vstack(information) if information else np.zeros((0, p)),
            partners=partners,
            macs=macs,
            eigenvalues=lam[partners],
            scales=scales,
        )

    def _pair_costs(self, phi: np.ndarray, lam: np.ndarray, macs: np.ndarray) -> np.ndarray:
        """``(m, K)``: the weighted residual of each measured mode against each computed one.

        The pairing that minimizes their sum (an assignment problem) maximizes the
        likelihood over the pairings; it agrees with the largest-MAC pairing where
        that is unambiguous, and where two modes look alike it also weighs their
        eigenvalues. Without a shape noise model the shapes count by ``1 - MAC``.
        """
        data = self.data
        if self.eigen_white is not None:
            weight = self.eigen_white if self.eigen_white.ndim == 1 else 1.0 / np.sqrt(np.diag(self._eigen_cov))
            costs = ((data.eigenvalues[:, None] - lam[None, :]) * weight[:, None]) ** 2
        else:
            costs = np.zeros(macs.shape)
        if not self.shape_white:
            return costs + (1.0 - macs) * data.n_rows
        at_dofs = phi[self.dofs]
        for i, w in enumerate(self.shape_white):
            a = _apply(w, at_dofs)
            b = self.white_data[i]
            costs[i] += b @ b - (b @ a) ** 2 / np.maximum(np.einsum("ij,ij->j", a, a), 1e-300)
        return costs


@dataclass(frozen=True, eq=False)
class CramerRao:
    """The Cramer-Rao lower bound of the group values for given data and noise.

    Attributes
    ----------
    theta : (p,) numpy.ndarray
        Where the bound is evaluated.
    names : tuple of str
    bound : (p,) numpy.ndarray
        The smallest standard deviation an unbiased estimator of each group
        can have; ``inf`` for a group the data cannot determine.
    covariance : (p, p) numpy.ndarray
        The bound on the covariance, ``F^-1`` (the pseudo-inverse on the
        determined groups; rows and columns of undetermined groups are ``inf``).
    fisher : (p, p) numpy.ndarray
        The Fisher information ``F``.
    identifiability : Identifiability
        The diagnosis of the noise-weighted Jacobian (subject ``"F"``), in the
        words of :func:`cvxupdate.identifiability`.
    undetermined : tuple of tuple of str
        The group combinations the data cannot separate (infinite bound).
    """

    theta: np.ndarray
    names: tuple[str, ...]
    bound: np.ndarray
    covariance: np.ndarray
    fisher: np.ndarray
    identifiability: Identifiability
    undetermined: tuple[tuple[str, ...], ...]

    @property
    def relative(self) -> np.ndarray:
        """``bound / |theta|`` (inf where theta is 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.theta != 0, self.bound / np.abs(self.theta), math.inf)

    def explain(self) -> str:
        """What the data cannot determine, as :meth:`Identifiability.explain` says it (empty when all are)."""
        return self.identifiability.explain()

    def __repr__(self) -> str:
        rows = ", ".join(f"{name}: {value:.4g}" for name, value in zip(self.names, self.bound, strict=True))
        return f"CramerRao({rows}; undetermined={list(self.undetermined)})"


def fisher_information(
    model: ParameterizedModel, data: ModalData, noise: Any, *, theta: Any = None, n_modes: int | None = None
) -> np.ndarray:
    """The (p, p) Fisher information of the group values in the measured modes.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        The measured modes (at every DOF or at test DOFs); their shapes set the
        noise of ``shape_units="peak"`` and the scale of each mode.
    noise : NoiseModel, mapping, float or (shapes, frequency)
        See :func:`cvxupdate.crlb`.
    theta : (p,) array_like, optional
        Where the information is evaluated; the model's nominal values when None.
    n_modes : int, optional
        Model modes computed for the MAC pairing.

    Returns
    -------
    (p, p) numpy.ndarray

    Raises
    ------
    DataError, ModelError
        As :func:`cvxupdate.crlb`.
    """
    state, _ = _state_at(model, data, noise, theta, n_modes)
    return state.information.T @ state.information


def crlb(
    model: ParameterizedModel, data: ModalData, noise: Any, *, theta: Any = None, n_modes: int | None = None
) -> CramerRao:
    """The Cramer-Rao lower bound of the group values: the best any unbiased update can do with these data.

    The Fisher information of the output-error model (eigenvalues with their
    noise, shapes at the test DOFs up to an unknown scale per mode with
    theirs; module :mod:`cvxupdate.system._fisher`), inverted.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        The measured modes, at every DOF or at test DOFs only.
    noise : NoiseModel, mapping, float or (shapes, frequency)
        The noise of the data (a mapping gives the fields of
        :class:`~cvxupdate.NoiseModel`; a pair is ``(shape level of the peak,
        relative frequency noise)`` as in :func:`cvxupdate.monte_carlo`).
    theta : (p,) array_like, optional
        Where the bound is evaluated (the true values in a simulation, the
        estimate in practice); the model's nominal values when None.
    n_modes : int, optional
        Model modes computed for the MAC pairing; ``min(n, 2 m + 6)`` when None.

    Returns
    -------
    CramerRao

    Raises
    ------
    DataError
        If the noise does not fit the data or a used covariance is singular
        (zero noise: the bound would be zero).
    ModelError
        If ``K(theta)`` is not positive definite or a paired eigenvalue is repeated.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> kabe = cu.problems.kabe_8dof()
    >>> bound = cu.crlb(kabe.model, kabe.exact_modes(3), cu.NoiseModel(frequency=0.005, shapes=0.03),
    ...                 theta=kabe.exact_theta)
    >>> (100 * bound.relative).round(1).tolist()      # percent of each spring
    [0.6, 10.4, 1.4, 16.8, 2.5, 3.6]
    >>> cu.crlb(kabe.model, kabe.exact_modes(1), cu.NoiseModel(frequency=0.005)).undetermined
    (('k1', 'k2', 'k3', 'k4', 'k5', 'k6'),)
    """
    state, theta_ = _state_at(model, data, noise, theta, n_modes)
    return bound_from_information(state.information, theta_, model.names, data)


def bound_from_information(rows: np.ndarray, theta: np.ndarray, names: tuple[str, ...], data: ModalData) -> CramerRao:
    """:class:`CramerRao` from the rows whose Gram matrix is the Fisher information."""
    p = theta.size
    fisher = rows.T @ rows
    diagnosis = diagnose_matrix(
        rows if rows.shape[0] else np.zeros((1, p)),
        theta,
        names,
        n_test_dofs=data.n_rows,
        n_modes=data.n_modes,
        subject="F",
    )
    undetermined = np.zeros(p, dtype=bool)
    for combination in diagnosis.unidentifiable:
        undetermined[[names.index(name) for name in combination]] = True
    covariance = np.full((p, p), math.inf)
    keep = np.flatnonzero(~undetermined)
    if keep.size:
        sub = fisher[np.ix_(keep, keep)]
        scale = np.sqrt(np.maximum(np.diag(sub), 1e-300))
        values, vectors = np.linalg.eigh(sub / np.outer(scale, scale))
        good = values > RANK_RTOL**2 * max(float(values[-1]), 1e-300)
        inverse = (vectors[:, good] / values[good]) @ vectors[:, good].T
        covariance[np.ix_(keep, keep)] = inverse / np.outer(scale, scale)
    bound = np.sqrt(np.where(np.isfinite(np.diag(covariance)), np.maximum(np.diag(covariance), 0.0), math.inf))
    return CramerRao(
        theta=readonly(theta.copy()),
        names=names,
        bound=readonly(bound),
        covariance=readonly(covariance),
        fisher=readonly(fisher),
        identifiability=diagnosis,
        undetermined=tuple(diagnosis.unidentifiable),
    )


def equation_error_covariance(
    model: ParameterizedModel,
    data: ModalData,
    noise: Any,
    reduction: Reduction,
    theta: np.ndarray,
    free: np.ndarray | None = None,
    matrix: np.ndarray | None = None,
) -> np.ndarray:
    """First-order (sandwich) covariance of the submatrix least-squares estimate under shape and eigenvalue noise.

    The estimate ``theta`` minimizes ``sum_i ||K_R(theta) y_i - lambda_i M_R y_i||^2``
    (Eq. 18-22, unweighted); the noise enters ``L`` and ``r`` alike. To first
    order ``d theta = -H^-1 L^T (A_i dy_i - M_R y_i d lambda_i)`` with
    ``H = L^T L`` and ``A_i = K_R(theta) - lambda_i M_R``, so
    ``Cov = H^-1 L^T Sigma_e L H^-1`` (the sandwich form; Huber 1967).

    Parameters
    ----------
    model, data, noise
        As for :func:`crlb`.
    reduction : Reduction
        The TAM (``kind="none"`` when the modes cover every DOF).
    theta : (p,) numpy.ndarray
        The estimate.
    free : (p,) numpy.ndarray of bool, optional
        Groups not held on a bound; the others get zero variance.
    matrix : (r m, p) numpy.ndarray, optional
        ``L`` of the fit (``LinearSystem.matrix``: rows mode by mode, each in
        the order of ``reduction.dofs``), which then is not formed again:
        without it every ``K_jR`` is reduced (``p`` products with the dense
        ``T``), with it only ``K_R(theta)`` and ``M_R``.

    Returns
    -------
    (p, p) numpy.ndarray
    """
    noise = as_noise_model(noise)
    p = model.n_groups
    free = np.ones(p, dtype=bool) if free is None else np.asarray(free, dtype=bool)
    dofs = data.model_dofs(model.n_dof)
    position = {int(d): k for k, d in enumerate(dofs)}
    order = np.array([position[int(d)] for d in reduction.dofs])
    shapes = np.asarray(data.shapes)[order]
    lam = data.eigenvalues
    mass = reduction.apply(model.mass)
    stiffness = reduction.apply(model.stiffness(theta))
    r, m = shapes.shape
    if matrix is None:
        groups = [reduction.apply(group) for group in model.groups]
        matrix = np.vstack([np.column_stack([g @ shapes[:, i] for g in groups]) for i in range(m)])
    else:  # the fit's L (T^T K_j T y_i, already in the reduction's DOF order)
        matrix = np.asarray(matrix)
    matrix = matrix[:, free]
    eig_cov = noise.eigenvalue_covariance_of(data)
    sensitivity = np.zeros((r * m, m))
    blocks = np.zeros((r * m, r * m))
    for i in range(m):
        rows = slice(i * r, (i + 1) * r)
        a = stiffness - lam[i] * mass
        cov = noise.shape_covariance_of(data, i)[np.ix_(order, order)]
        blocks[rows, rows] = a @ cov @ a.T
        sensitivity[rows, i] = -(mass @ shapes[:, i])
    sigma_e = blocks + sensitivity @ eig_cov @ sensitivity.T
    gram = matrix.T @ matrix
    try:
        gain = np.linalg.solve(gram, matrix.T)
    except np.linalg.LinAlgError:
        gain = np.linalg.pinv(gram) @ matrix.T
    covariance = np.zeros((p, p))
    covariance[np.ix_(free, free)] = gain @ sigma_e @ gain.T
    return readonly((covariance + covariance.T) / 2.0)


def _state_at(model, data, noise, theta, n_modes) -> tuple[OutputErrorState, np.ndarray]:
    model = require_model(model)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    noise_model = as_noise_model(noise)
    theta_ = model.nominal.copy() if theta is None else finite_vector(theta, "theta", DataError, model.n_groups)
    problem = OutputError(model, data, noise_model, n_modes)
    state = problem.evaluate(np.array(theta_, dtype=np.float64))
    assert state is not None
    return state, np.array(theta_, dtype=np.float64)


def _whitening(covariance: np.ndarray, name: str) -> np.ndarray:
    """``W`` with ``W Sigma W^T = I``: a vector ``1/sd`` for a diagonal covariance, else ``inv(chol(Sigma))``."""
    if np.count_nonzero(covariance - np.diag(np.diag(covariance))) == 0:
        variances = np.diag(covariance)
        if np.any(variances <= 0):
            raise DataError(f"{name} has zero variance: give every used measurement a noise level > 0")
        return 1.0 / np.sqrt(variances)
    try:
        factor = np.linalg.cholesky(covariance)
    except np.linalg.LinAlgError:
        raise DataError(f"{name} is singular: give every used measurement a noise level > 0") from None
    return np.linalg.inv(factor)


def _apply(whitening: np.ndarray, values: np.ndarray) -> np.ndarray:
    if whitening.ndim == 1:
        return whitening[:, None] * values if values.ndim == 2 else whitening * values
    return whitening @ values


def _dense(matrix: Any) -> np.ndarray:
    return np.asarray(matrix.toarray() if hasattr(matrix, "toarray") else matrix, dtype=np.float64)
