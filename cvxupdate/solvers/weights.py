"""Weights of the equations of ``L s = r``: per mode, per test DOF, per equation, or a covariance.

The weighted fit minimizes ``||W^(1/2) (L s - r)||^2``. Diagonal weights scale
each equation by ``sqrt(w)``; a full covariance ``C`` of the errors in ``r`` is
whitened by its Cholesky factor ``C = G G^T``: ``W^(1/2) = G^{-1}`` (generalized
least squares, e.g. Golub & Van Loan, *Matrix Computations*, Sec. 6.1).

Weights are relative confidences (inverse variances up to a common factor), so
that a mode measured well counts more than a noisy one:

>>> import cvxupdate as cu
>>> kabe = cu.problems.kabe_8dof()
>>> data = kabe.simulated.select([0, 1])
>>> res = cu.update(kabe.model, data, method="lstsq", weights=cu.weights.per_mode([4.0, 1.0]))
>>> res.details["weights"]
'per mode'
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from .._defaults import COVARIANCE_SYMMETRY_RTOL, NOISE_JITTER
from .._linalg._checks import finite_vector, readonly, real_array
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..system._linear_system import LinearSystem

__all__ = ["Weights", "covariance", "measurement_noise", "per_dof", "per_equation", "per_mode", "whiten"]


@dataclass(frozen=True, eq=False)
class Weights:
    """Weights of the stacked equations, made by :func:`per_mode`, :func:`per_dof`,
    :func:`per_equation` or :func:`covariance`.

    Attributes
    ----------
    kind : {"per mode", "per test DOF", "per equation", "covariance", "measurement noise"}
    values : numpy.ndarray
        The weights (1-D), the (q, q) covariance of the errors in ``r``, or the
        noise levels ``(shapes, frequencies)``.
    data : ModalData or None
        The modes a measurement-noise covariance is computed from.
    """

    kind: str
    values: np.ndarray
    data: Any = None

    @property
    def known_scale(self) -> bool:
        """True for a covariance: the whitened errors have unit variance."""
        return self.kind in ("covariance", "measurement noise")


def per_mode(weights: Any) -> Weights:
    """One weight per measured mode (every equation of mode ``i`` gets ``weights[i]``).

    Parameters
    ----------
    weights : (m,) array_like
        Non-negative, not all zero.

    Returns
    -------
    Weights
        For ``weights=`` of :func:`cvxupdate.update` and :func:`cvxupdate.solve`.

    Raises
    ------
    DataError
        If the weights are not finite, negative or all zero (their count is
        checked against the system when it is solved).
    """
    return Weights("per mode", _nonnegative(weights, "weights per mode"))


def per_dof(weights: Any) -> Weights:
    """One weight per test DOF, in the order of the data's rows (``ModalData.dofs``).

    Parameters
    ----------
    weights : (r,) array_like
        Non-negative, not all zero.

    Returns
    -------
    Weights
        For ``weights=`` of :func:`cvxupdate.update` and :func:`cvxupdate.solve`.

    Raises
    ------
    DataError
        If the weights are not finite, negative or all zero (their count is
        checked against the system when it is solved).
    """
    return Weights("per test DOF", _nonnegative(weights, "weights per test DOF"))


def per_equation(weights: Any) -> Weights:
    """One weight per row of ``L s = r`` (``q = r m`` values, in the order of ``LinearSystem.rows``).

    Parameters
    ----------
    weights : (q,) array_like
        Non-negative, not all zero.

    Returns
    -------
    Weights
        For ``weights=`` of :func:`cvxupdate.update` and :func:`cvxupdate.solve`.

    Raises
    ------
    DataError
        If the weights are not finite, negative or all zero (their count is
        checked against the system when it is solved).
    """
    return Weights("per equation", _nonnegative(weights, "weights per equation"))


def covariance(matrix: Any) -> Weights:
    """The (q, q) covariance of the errors in ``r``; the system is whitened by its Cholesky factor.

    With a covariance the scale of the errors is known, so the first-order
    covariance of ``theta`` uses it instead of estimating it from the residual.

    Parameters
    ----------
    matrix : (q, q) array_like
        Symmetric positive definite (checked when the system is whitened).

    Returns
    -------
    Weights
        ``kind="covariance"``.

    Raises
    ------
    DataError
        If the matrix is not square, real, finite and symmetric.
    """
    values = real_array(
        matrix,
        "the covariance",
        DataError,
        "must be a real (q, q) matrix",
        "give a real symmetric positive definite matrix",
    )
    if values.ndim != 2 or values.shape[0] != values.shape[1] or values.size == 0:
        raise DataError(f"the covariance must be a square (q, q) matrix, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise DataError("the covariance contains NaN or inf")
    if np.abs(values - values.T).max() > COVARIANCE_SYMMETRY_RTOL * np.abs(values).max():
        raise DataError("the covariance is not symmetric")
    return Weights("covariance", readonly(values))


def measurement_noise(data: Any, shapes: float, frequencies: float = 0.0) -> Weights:
    """The covariance of ``r`` implied by noise on the measured modes, to first order.

    With shape errors ``E`` (independent, standard deviation ``shapes x`` each
    mode's largest entry) and frequency errors of relative standard deviation
    ``frequencies`` (``delta lambda = 2 lambda delta omega / omega``), the
    equations of mode ``i`` err by ``(K_R - lambda_i M_R) e_i + M_R phi_i delta lambda_i``
    (Eq. 16 linearized, with the nominal ``K_R``), so their covariance is
    ``sigma_i^2 (K_R - lambda_i M_R)^2 + (2 f lambda_i)^2 (M_R phi_i)(M_R phi_i)^T``,
    one block per mode. The shape noise enters ``r`` amplified by the stiffness:
    whitening by this covariance (generalized least squares) is what keeps noisy
    shapes from swamping a local change.

    Parameters
    ----------
    data : ModalData
        The measured modes the system is built from.
    shapes : float
        Standard deviation of the shape noise, as a fraction of each mode's peak.
    frequencies : float, default 0
        Relative standard deviation of the natural frequencies.

    Returns
    -------
    Weights
        Resolved against the system (its reduction and model) when it is solved.
    """

    if not isinstance(data, ModalData):
        raise DataError(f"measurement_noise needs the ModalData of the fit, got {type(data).__name__}")
    levels = _nonnegative([shapes, frequencies], "measurement_noise (shapes, frequencies)")
    return Weights("measurement noise", levels, data)


def resolve_weights(weights: Any) -> Weights | None:
    """Turn a ``weights=`` argument into :class:`Weights` (or None); a 1-D array is per equation."""
    if weights is None or isinstance(weights, Weights):
        return weights
    shape = real_array(weights, "weights", DataError, "must be None, one weight per equation or cu.weights.*").shape
    if len(shape) == 1:
        return per_equation(weights)
    raise DataError(
        "weights must be None, one weight per equation (a 1-D array), or made by cu.weights.per_mode, "
        f"per_dof, per_equation or covariance; got {type(weights).__name__} of shape {shape}"
    )


def whiten(system: LinearSystem, weights: Weights | None) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(W^(1/2) L, W^(1/2) r)`` for these weights (``(L, r)`` when None).

    Raises
    ------
    DataError
        If the weights do not fit the system (wrong length, all zero), or the
        covariance is not positive definite.
    """
    matrix, rhs = system.matrix, system.rhs
    if weights is None:
        return matrix, rhs
    q = system.n_equations
    if weights.kind in ("covariance", "measurement noise"):
        values = weights.values if weights.kind == "covariance" else _noise_covariance(system, weights)
        if values.shape != (q, q):
            raise DataError(f"the covariance has shape {values.shape}; the system has q = {q} equations")
        try:
            factor = scipy.linalg.cholesky(values, lower=True)
        except np.linalg.LinAlgError:
            raise DataError("the covariance is not positive definite (its Cholesky factorization failed)") from None
        # numpy's LU solve rather than scipy's triangular solve (LAPACK trtrs), which was far slower
        # on small systems whatever the memory layout.
        return np.linalg.solve(factor, matrix), np.linalg.solve(factor, rhs)
    row_weights = _row_weights(system, weights)
    root = np.sqrt(row_weights)
    return matrix * root[:, None], rhs * root


def _noise_covariance(system: LinearSystem, weights: Weights) -> np.ndarray:
    data = weights.data
    shape_noise, frequency_noise = weights.values
    if data.n_rows != system.reduction.n_test_dofs or data.n_modes != system.n_modes:
        raise DataError("measurement_noise was given other modes than the system was built from")
    reduction, model = system.reduction, system.model
    mass, stiffness = reduction.apply(model.mass), reduction.apply(model.stiffness())
    blocks = []
    for i in range(data.n_modes):
        eigenvalue, shape = data.eigenvalues[i], data.shapes[:, i]
        dynamic = stiffness - eigenvalue * mass
        inertia = mass @ shape
        sigma = shape_noise * np.abs(shape).max()
        blocks.append(
            sigma**2 * dynamic @ dynamic.T + (2 * frequency_noise * eigenvalue) ** 2 * np.outer(inertia, inertia)
        )
    values = scipy.linalg.block_diag(*blocks)
    jitter = NOISE_JITTER * max(float(np.trace(values)) / values.shape[0], 1e-300)
    return values + jitter * np.eye(values.shape[0])


def _row_weights(system: LinearSystem, weights: Weights) -> np.ndarray:
    values = weights.values
    if weights.kind == "per equation":
        index, count = np.arange(system.n_equations), system.n_equations
    elif weights.kind == "per mode":
        index, count = system.rows[:, 1], system.n_modes
    else:
        position = {int(dof): i for i, dof in enumerate(system.reduction.dofs)}
        index, count = np.array([position[int(dof)] for dof in system.rows[:, 0]]), system.reduction.n_test_dofs
    if values.shape[0] != count:
        raise DataError(f"{weights.kind} weights have {values.shape[0]} entries; the system needs {count}")
    return values[index]


def _nonnegative(values: Any, name: str) -> np.ndarray:
    vector = finite_vector(values, name, DataError)
    if np.any(vector < 0):
        raise DataError(f"{name} must be >= 0; entry {int(np.flatnonzero(vector < 0)[0])} is negative")
    if not np.any(vector > 0):
        raise DataError(f"{name} are all zero; give at least one positive weight")
    return vector
