"""Eigenvalue and eigenvector derivatives of ``K(theta) phi = lambda M phi`` with respect to the group values.

For a mass-normalized mode with a simple eigenvalue and a constant mass matrix
(only the stiffness depends on ``theta``, Eq. 3):

- ``d lambda / d theta_j = phi^T K_j phi`` (Fox and Kapoor, AIAA J. 6, 1968);
- ``d phi / d theta_j = v_j`` from the bordered (shifted) system
  ``[[K - lambda M, M phi], [phi^T M, 0]] [v_j; mu_j] = [-(K_j - dlambda_j M) phi; 0]``,
  which is nonsingular for a simple eigenvalue and keeps ``phi^T M v_j = 0``
  (the derivative of the mass normalization): Nelson's result (AIAA J. 14,
  1976) by one solve per mode for all ``p`` groups at once, dense up to
  ``DENSE_EIGEN_LIMIT`` DOFs and by a sparse LU (SuperLU) above.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._defaults import (
    DENSE_EIGEN_LIMIT,
    MODAL_DERIVATIVE_MAX_TERMS,
    MODAL_DERIVATIVE_RTOL,
    REPEATED_EIGENVALUE_RTOL,
)
from ..errors import ModelError
from ..model._parameterized import ParameterizedModel

__all__ = ["eigen_derivatives", "modal_acceleration_derivatives"]


def eigen_derivatives(
    model: ParameterizedModel,
    theta: np.ndarray,
    shapes: np.ndarray,
    eigenvalues: np.ndarray,
    dofs: np.ndarray | None = None,
    *,
    vectors: bool = True,
    dense: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Derivatives of mass-normalized modes of ``model`` at ``theta`` with respect to every group value.

    Parameters
    ----------
    model : ParameterizedModel
    theta : (p,) numpy.ndarray
        Where the modes were computed.
    shapes : (n, m) numpy.ndarray
        Mass-normalized modes at every DOF.
    eigenvalues : (m,) numpy.ndarray
    dofs : (r,) numpy.ndarray of int, optional
        The eigenvector derivatives are returned at these DOFs (all when None).
    vectors : bool, default True
        Compute the eigenvector derivatives (one bordered solve per mode).
    dense : (K(theta), M, groups) of dense arrays, optional
        The model's matrices at ``theta`` as dense ``(n, n)``, ``(n, n)`` and
        ``(p, n, n)`` arrays, for repeated calls on a small model (saves the
        sparse assembly).

    Returns
    -------
    d_lambda : (m, p) numpy.ndarray
        ``phi_i^T K_j phi_i``.
    d_phi : (m, r, p) numpy.ndarray or None
        ``d phi_i / d theta_j`` at ``dofs``; None when ``vectors`` is False.

    Raises
    ------
    ModelError
        If the bordered matrix is singular (a repeated eigenvalue: its
        eigenvectors have no unique derivative).
    """
    n, m = shapes.shape
    p = model.n_groups
    groups = model.groups if dense is None else dense[2]
    k_phi = [group @ shapes for group in groups]  # K_j phi_i, (n, m) each
    d_lambda = np.column_stack([np.einsum("ij,ij->j", shapes, kp) for kp in k_phi]) if p else np.zeros((m, 0))
    if not vectors:
        return d_lambda, None
    rows = np.arange(n) if dofs is None else np.asarray(dofs)
    d_phi = np.empty((m, rows.size, p))
    mass = model.mass
    small = dense is not None or n <= DENSE_EIGEN_LIMIT
    if dense is not None:
        k_dense, m_dense = dense[0], dense[1]
        mass = m_dense
    else:
        stiffness = model.stiffness(theta)
        if small:
            k_dense, m_dense = stiffness.toarray(), mass.toarray()
    if small and p:  # every mode's bordered system in one batched dense solve
        k_stack = np.stack(k_phi, axis=2)  # (n, m, p): K_j phi_i
        m_phis = m_dense @ shapes  # (n, m)
        bordered = np.zeros((m, n + 1, n + 1))
        bordered[:, :n, :n] = k_dense[None] - eigenvalues[:, None, None] * m_dense[None]
        bordered[:, :n, n] = m_phis.T
        bordered[:, n, :n] = m_phis.T
        rhs = np.zeros((m, n + 1, p))
        rhs[:, :n] = -(k_stack.transpose(1, 0, 2) - m_phis.T[:, :, None] * d_lambda[:, None, :])
        try:
            solution = np.linalg.solve(bordered, rhs)
        except np.linalg.LinAlgError:
            solution = np.full(rhs.shape, np.nan)
        bad = np.flatnonzero(~np.all(np.isfinite(solution), axis=(1, 2)))
        if bad.size:
            raise ModelError(
                f"mode {bad[0] + 1} (eigenvalue {eigenvalues[bad[0]]:.6g}) is repeated: its eigenvector has no "
                "unique derivative"
            )
        return d_lambda, solution[:, :n][:, rows]
    for i in range(m):
        phi, value = shapes[:, i], float(eigenvalues[i])
        m_phi = mass @ phi
        rhs = np.zeros((n + 1, p))
        rhs[:n] = -(np.column_stack([kp[:, i] for kp in k_phi]) - np.outer(m_phi, d_lambda[i]))
        if small:
            bordered = np.zeros((n + 1, n + 1))
            bordered[:n, :n] = k_dense - value * m_dense
            bordered[:n, n] = m_phi
            bordered[n, :n] = m_phi
            try:
                solution = np.linalg.solve(bordered, rhs)
            except np.linalg.LinAlgError:
                raise ModelError(
                    f"mode {i + 1} (eigenvalue {value:.6g}) is repeated: its eigenvector has no unique derivative"
                ) from None
        else:
            column = sp.csc_array(m_phi[:, None])
            bordered_sparse = sp.block_array([[stiffness - value * mass, column], [column.T, None]], format="csc")
            try:
                solution = spla.splu(bordered_sparse).solve(rhs)
            except RuntimeError as exc:
                message = f"mode {i + 1}: the bordered eigenvector-derivative system is singular ({exc})"
                raise ModelError(message) from None
        if not np.all(np.isfinite(solution)):
            raise ModelError(
                f"mode {i + 1} (eigenvalue {value:.6g}) is repeated: its eigenvector has no unique derivative"
            )
        d_phi[i] = solution[:n][rows]
    return d_lambda, d_phi


def modal_acceleration_derivatives(
    model: ParameterizedModel,
    shapes: np.ndarray,
    eigenvalues: np.ndarray,
    partners: np.ndarray,
    dofs: np.ndarray,
    solve: Any,
    *,
    rtol: float = MODAL_DERIVATIVE_RTOL,
    theta: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Eigen-derivatives of the modes ``partners`` from the computed modes and an iterated static correction.

    For large models, instead of one bordered factorization per mode: with
    ``F_i = -(K_j - dlambda_ij M) phi_i`` and the computed modes ``C``,
    ``d phi_i = sum_{k in C, k != i} phi_k phi_k^T F_i / (lambda_k - lambda_i)``
    plus the truncated modes' part
    ``sum_{k not in C} phi_k phi_k^T F_i / (lambda_k - lambda_i)
    = sum_n lambda_i^n (P K^-1 M)^n P K^-1 F_i``, with ``P = I - Phi_C Phi_C^T M``
    the projection off the computed modes: the modal acceleration method
    (Wang, AIAA J. 29, 1991) is its first two terms, and the series, whose
    terms fall by ``lambda_i / lambda_(K+1)`` each, is summed here until
    neither the last term nor the tail it predicts (from the ratio of the
    last two) changes a derivative at ``dofs`` by more than ``rtol`` of it.
    Each term is one block solve with one factorization of ``K(theta)`` for
    every mode and group. A mode whose series has not converged in
    ``MODAL_DERIVATIVE_MAX_TERMS`` terms (its eigenvalue close to the first
    truncated one) takes the bordered solve of :func:`eigen_derivatives`
    instead, when ``theta`` is given.

    Parameters
    ----------
    model : ParameterizedModel
    shapes : (n, K) numpy.ndarray
        Every computed mass-normalized mode (the lowest K).
    eigenvalues : (K,) numpy.ndarray
    partners : (m,) numpy.ndarray of int
        The modes whose derivatives are wanted (columns of ``shapes``).
    dofs : (r,) numpy.ndarray of int
        Rows returned.
    solve : callable
        ``solve(B)`` returns ``K(theta)^-1 B`` for an ``(n, k)`` block.
    rtol : float, default MODAL_DERIVATIVE_RTOL
        The relative size of the last term summed and of the tail it predicts.
    theta : (p,) numpy.ndarray, optional
        Where the modes were computed: the bordered solve's ``K(theta)`` for
        the modes whose series does not converge (left as summed without it).

    Raises
    ------
    ModelError
        If a differentiated mode's eigenvalue is repeated among the computed ones.

    Returns
    -------
    d_lambda : (m, p) numpy.ndarray
    d_phi : (m, r, p) numpy.ndarray
    """
    paired = shapes[:, partners]
    m, p = partners.size, model.n_groups
    k_phi = np.stack([group @ paired for group in model.groups], axis=2)  # (n, m, p)
    d_lambda = np.einsum("nm,nmp->mp", paired, k_phi)
    mass = model.mass
    m_paired = np.asarray(mass @ paired)
    n = shapes.shape[0]
    block = -(k_phi - m_paired[:, :, None] * d_lambda[None, :, :]).reshape(n, m * p)  # F, column (i, j) = i p + j
    del k_phi
    # The computed modes' share, exactly: 1 / (lambda_k - lambda_i) for k != i.
    gaps = eigenvalues[:, None] - eigenvalues[partners][None, :]  # (K, m)
    others = np.arange(gaps.shape[0])[:, None] != partners
    repeated = others & (np.abs(gaps) <= REPEATED_EIGENVALUE_RTOL * np.abs(eigenvalues).max())
    if np.any(repeated):
        i = int(np.flatnonzero(repeated.any(axis=0))[0])
        raise ModelError(
            f"mode {partners[i] + 1} (eigenvalue {eigenvalues[partners[i]]:.6g}) is repeated: its eigenvector has "
            "no unique derivative"
        )
    weights = np.divide(1.0, gaps, out=np.zeros_like(gaps), where=others)
    derivative = shapes[dofs] @ (np.repeat(weights, p, axis=1) * (shapes.T @ block))  # (r, m p)
    column_values = np.repeat(eigenvalues[partners], p)

    def off_computed(vectors: np.ndarray) -> np.ndarray:
        return vectors - shapes @ (shapes.T @ np.asarray(mass @ vectors))

    term = off_computed(solve(block))  # P K^-1 F; the n-th term carries lambda_i^n in its columns
    previous = np.full(m * p, np.inf)
    converged = np.zeros(m * p, dtype=bool)
    for count in range(MODAL_DERIVATIVE_MAX_TERMS):
        change = term[dofs]
        derivative += change
        size = np.linalg.norm(change, axis=0)
        # The terms fall geometrically (by lambda_i / lambda_(K+1)): the tail after this one is about
        # size q / (1 - q), q the ratio of the last two.
        ratio = np.divide(size, previous, out=np.zeros_like(size), where=previous > 0)
        tail = np.where(ratio < 1, size * ratio / np.maximum(1 - ratio, 1e-300), np.inf)
        scale = np.linalg.norm(derivative, axis=0)
        converged = np.maximum(size, tail) <= rtol * np.where(scale > 0, scale, np.inf)
        if np.all(converged | (size == 0)):
            converged[:] = True
            break
        previous = size
        if count + 1 < MODAL_DERIVATIVE_MAX_TERMS:
            term = off_computed(solve(np.asarray(mass @ term))) * column_values
    d_phi = derivative.reshape(dofs.size, m, p).transpose(1, 0, 2)
    slow = np.flatnonzero(~converged.reshape(m, p).all(axis=1))
    if slow.size and theta is not None:
        # A mode too close to the first truncated one for the series: its derivatives by the bordered solve.
        _, exact = eigen_derivatives(model, theta, paired[:, slow], eigenvalues[partners][slow], dofs)
        assert exact is not None
        d_phi[slow] = exact
    return d_lambda, np.ascontiguousarray(d_phi)
