"""Kabe's sparsity-preserving minimal-change stiffness adjustment."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._defaults import DENSE_CONSTRAINT_LIMIT, DENSE_METHOD_LIMIT, LSMR_ITERATIONS_PER_UNKNOWN, LSMR_TOL
from ..errors import ModelError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..result import UpdateResult
from ._common import eigen_residual, full_shapes, matrix_result, require_data

__all__ = ["kabe"]


def kabe(model: ParameterizedModel, data: ModalData) -> UpdateResult:
    """Adjust every nonzero stiffness coefficient by the smallest symmetric relative change.

    Kabe, A. M., "Stiffness Matrix Adjustment Using Mode Data", AIAA Journal
    23 (9), 1985 (the paper's Ref. 8). Each nonzero coefficient of the
    analytical stiffness is scaled, ``K_ik = Ka_ik (1 + gamma_ik)`` with
    ``gamma`` symmetric and zero wherever ``Ka`` is zero, and ``gamma`` is the
    minimum-Frobenius-norm solution of ``K Phi = M Phi Lambda`` (least squares
    when no ``gamma`` satisfies it exactly). Zero coefficients stay zero, so the
    connectivity is kept; the group structure is not, so the consistency
    conditions of the paper's Table 1 (e.g. ``K_11 = -K_12``) are in general
    broken.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model; ``Ka = model.stiffness()``, ``M = model.mass``.
    data : ModalData
        Measured modes at every DOF, with their eigenvalues.

    Returns
    -------
    UpdateResult
        ``theta`` and ``s`` are None (the method has no group parameters);
        ``stiffness`` is the adjusted K; ``residual_norm`` is
        ``||K Phi - M Phi Lambda||_F``. ``details``: ``"gamma"`` the symmetric
        sparse matrix of relative changes, ``"n_unknowns"``.

    Raises
    ------
    DataError
        If the modes do not cover every DOF.
    ModelError
        If the model is too large for the dense formulation
        (``DENSE_METHOD_LIMIT`` DOFs).

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> res = cu.methods.kabe(problem.model, problem.orthogonalized.select([0]))
    >>> K = res.stiffness.toarray()
    >>> round(float(K[0, 0]), 1), round(float(K[0, 1]), 1)   # Table 7: not consistent
    (1.7, -2.1)
    """
    model = require_model(model)
    data = require_data(data)
    shapes = full_shapes(model, data, "kabe")
    n = model.n_dof
    if n > DENSE_METHOD_LIMIT:
        raise ModelError(f"kabe works with every coefficient of K; {n} DOFs exceed the limit {DENSE_METHOD_LIMIT}")
    analytical = sp.csr_array(model.stiffness())
    upper = sp.triu(analytical, format="coo")
    rows, cols, values = upper.row, upper.col, upper.data
    keep = values != 0
    rows, cols, values = rows[keep], cols[keep], values[keep]
    m = data.n_modes
    # Equation (i, mode l): sum_k Ka_ik gamma_ik phi_kl = (M Phi Lambda - Ka Phi)_il.
    # Unknown c = gamma at upper-triangular entry (i, k) enters row i with phi_k and row k with phi_i.
    eq_rows, eq_cols, eq_vals = [], [], []
    unknown = np.arange(rows.size)
    for mode in range(m):
        eq_rows.append(rows * m + mode)
        eq_cols.append(unknown)
        eq_vals.append(values * shapes[cols, mode])
        off = rows != cols
        eq_rows.append(cols[off] * m + mode)
        eq_cols.append(unknown[off])
        eq_vals.append(values[off] * shapes[rows[off], mode])
    constraint = sp.csr_array(
        (np.concatenate(eq_vals), (np.concatenate(eq_rows), np.concatenate(eq_cols))), shape=(n * m, rows.size)
    )
    rhs = ((model.mass @ shapes) * data.eigenvalues - analytical @ shapes).ravel()
    # ||Gamma||_F^2 counts each off-diagonal gamma twice: weight those unknowns by sqrt(2).
    weight = np.where(rows == cols, 1.0, np.sqrt(2.0))
    scaled = constraint @ sp.diags_array(1.0 / weight)
    if scaled.shape[0] * scaled.shape[1] <= DENSE_CONSTRAINT_LIMIT:
        z = np.linalg.lstsq(scaled.toarray(), rhs, rcond=None)[0]
        how = "dense SVD"
    else:
        z = spla.lsmr(scaled, rhs, atol=LSMR_TOL, btol=LSMR_TOL, maxiter=LSMR_ITERATIONS_PER_UNKNOWN * rows.size)[0]
        how = "LSMR"
    gamma_upper = z / weight
    gamma = sp.coo_array((gamma_upper, (rows, cols)), shape=(n, n))
    gamma = sp.csr_array(gamma + sp.triu(gamma, k=1).T)
    adjusted = analytical + analytical.multiply(gamma)
    adjusted = sp.csr_array((adjusted + adjusted.T) / 2)
    return matrix_result(
        adjusted,
        method="kabe",
        message=f"minimum-norm symmetric coefficient changes, {rows.size} unknowns, {n * m} equations ({how})",
        residual_norm=eigen_residual(adjusted, model.mass, shapes, data.eigenvalues),
        details={"gamma": gamma, "n_unknowns": int(rows.size)},
    )
