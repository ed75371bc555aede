"""Closed-form minimal-change corrections for a correct mass matrix: Baruch / Bar-Itzhack, Berman-Nagy."""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from .._defaults import DENSE_METHOD_LIMIT, NONZERO_RTOL, ORTHONORMAL_TOL
from .._linalg._checks import flag, square_sparse
from ..correlation._orthogonality import orthogonality, orthogonalize
from ..errors import DataError, ModelError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..result import UpdateResult
from ._common import eigen_residual, full_shapes, matrix_result, require_data

__all__ = ["baruch", "berman_nagy", "count_new_nonzeros"]


def baruch(model: ParameterizedModel, data: ModalData, *, orthogonalize_modes: bool = True) -> UpdateResult:
    """The minimal mass-weighted stiffness change that reproduces the measured modes.

    Baruch, M., "Optimization Procedure to Correct Stiffness and Flexibility
    Matrices Using Vibration Tests", AIAA Journal 16 (11), 1978 (the paper's
    Ref. 4), after Baruch and Bar-Itzhack's optimal orthogonalization of the
    modes (Ref. 3); the stiffness step of Berman and Nagy's AMI (Ref. 6).
    With mass-orthonormal modes ``Phi`` (``Phi^T M Phi = I``), the symmetric K
    closest to ``Ka`` in ``||M^-1/2 (K - Ka) M^-1/2||`` with ``K Phi = M Phi Lambda`` is

    ``K = Ka - Ka Phi Phi^T M - M Phi Phi^T Ka + M Phi Phi^T Ka Phi Phi^T M + M Phi Lambda Phi^T M``.

    The change is dense in general: it fills zero coefficients and so adds
    load paths the structure does not have (see :func:`count_new_nonzeros`).

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model; its mass matrix is taken as correct.
    data : ModalData
        Measured modes at every DOF, with their eigenvalues.
    orthogonalize_modes : bool, default True
        Make the modes mass-orthonormal first (Baruch and Bar-Itzhack's optimal
        weighted orthogonalization, :func:`cvxupdate.orthogonalize`). When
        False the modes must already be mass-orthonormal.

    Returns
    -------
    UpdateResult
        ``theta`` and ``s`` are None; ``residual_norm`` is
        ``||K Phi_c - M Phi_c Lambda||_F`` for the modes used. ``details``:
        ``"shapes"`` the modes used, ``"new_nonzeros"`` the number of
        coefficients that were zero in ``Ka`` and are not in K,
        ``"orthogonality"`` the largest normalized off-diagonal generalized
        mass of the data.

    Raises
    ------
    DataError
        If the modes do not cover every DOF, or are not mass-orthonormal when
        ``orthogonalize_modes=False``.
    ModelError
        If the model exceeds ``DENSE_METHOD_LIMIT`` DOFs (the result is dense).

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> res = cu.methods.baruch(problem.model, problem.exact_modes(2))
    >>> res.residual_norm < 1e-9, res.details["new_nonzeros"] > 0
    (True, True)
    """
    model = require_model(model)
    data = require_data(data)
    orthogonalize_modes = flag(orthogonalize_modes, "orthogonalize_modes", DataError)
    shapes = _mass_orthonormal(model, data, model.mass, orthogonalize_modes, "baruch")
    mass = model.mass.toarray()
    stiffness = _stiffness_update(model.stiffness().toarray(), mass, shapes, data.eigenvalues)
    return _result(model, data, stiffness, shapes, model.mass, "baruch", "Baruch (1978) closed form", {})


def berman_nagy(model: ParameterizedModel, data: ModalData) -> UpdateResult:
    """Berman and Nagy's analytical model improvement (AMI): mass first, then stiffness.

    Berman, A., and Nagy, E. J., "Improvement of a Large Analytical Model Using
    Test Data", AIAA Journal 21 (8), 1983 (the paper's Ref. 6). The mass matrix
    is changed least (Berman 1979, Ref. 5) so that the measured modes become
    mass-orthonormal,

    ``M = Ma + Ma Phi m^-1 (I - m) m^-1 Phi^T Ma`` with ``m = Phi^T Ma Phi``,

    then the stiffness as in :func:`baruch` with that mass.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Measured modes at every DOF, with their eigenvalues.

    Returns
    -------
    UpdateResult
        As :func:`baruch`; ``details["mass"]`` is the corrected (dense) mass
        matrix, which the stiffness and ``residual_norm`` refer to.

    Raises
    ------
    DataError, ModelError
        As :func:`baruch`; also DataError if the modes are linearly dependent.
    """
    model = require_model(model)
    data = require_data(data)
    shapes = full_shapes(model, data, "berman-nagy")
    _check_size(model, "berman-nagy")
    mass_a = model.mass.toarray()
    generalized = shapes.T @ mass_a @ shapes
    try:
        inverse = scipy.linalg.inv(generalized)
    except np.linalg.LinAlgError:
        raise DataError("the measured modes are linearly dependent (Phi^T M Phi is singular)") from None
    weighted = mass_a @ shapes
    mass = mass_a + weighted @ inverse @ (np.eye(data.n_modes) - generalized) @ inverse @ weighted.T
    mass = (mass + mass.T) / 2
    stiffness = _stiffness_update(model.stiffness().toarray(), mass, shapes, data.eigenvalues)
    return _result(
        model, data, stiffness, shapes, mass, "berman-nagy", "Berman-Nagy AMI (1983) closed form", {"mass": mass}
    )


def count_new_nonzeros(reference: sp.sparray | np.ndarray, stiffness: sp.sparray | np.ndarray) -> int:
    """How many coefficients are zero in ``reference`` but not in ``stiffness`` (new load paths).

    An entry counts as nonzero above ``NONZERO_RTOL * max|stiffness|``; both
    triangles are counted.

    Parameters
    ----------
    reference, stiffness : (n, n) array_like or sparse matrix
        Real, finite, symmetric stiffness matrices of the same size: the
        analytical one and the corrected one.

    Returns
    -------
    int

    Raises
    ------
    ModelError
        If either is not a real, finite, square, symmetric matrix (naming it),
        or their shapes differ.
    """
    ref = square_sparse(reference, "reference", ModelError)
    new = square_sparse(stiffness, "stiffness", ModelError)
    if new.shape != ref.shape:
        raise ModelError(
            f"stiffness has shape {new.shape} but reference has shape {ref.shape}; give matrices of one model"
        )
    if new.nnz == 0:
        return 0
    n = new.shape[0]
    threshold = NONZERO_RTOL * float(abs(new).max())
    entries, known = new.tocoo(), ref.tocoo()
    large = np.abs(entries.data) > threshold
    pattern = entries.row[large].astype(np.int64) * n + entries.col[large]
    return int(np.setdiff1d(pattern, known.row.astype(np.int64) * n + known.col).size)


def _check_size(model: ParameterizedModel, method: str) -> None:
    if model.n_dof > DENSE_METHOD_LIMIT:
        raise ModelError(f"{method} gives a dense stiffness; {model.n_dof} DOFs exceed the limit {DENSE_METHOD_LIMIT}")


def _mass_orthonormal(model, data, mass, orthogonalize_modes: bool, method: str) -> np.ndarray:
    shapes = full_shapes(model, data, method)
    _check_size(model, method)
    if orthogonalize_modes:
        return orthogonalize(shapes, mass, method="baruch")
    generalized = shapes.T @ (mass @ shapes)
    error = np.abs(generalized - np.eye(data.n_modes)).max()
    if error > ORTHONORMAL_TOL:
        raise DataError(
            f"the modes are not mass-orthonormal (max |Phi^T M Phi - I| = {error:.3g}); "
            "pass orthogonalize_modes=True or orthogonalize them first"
        )
    return shapes


def _stiffness_update(ka: np.ndarray, mass: np.ndarray, shapes: np.ndarray, eigenvalues: np.ndarray) -> np.ndarray:
    projector = mass @ shapes  # M Phi
    ka_phi = ka @ shapes
    stiffness = (
        ka
        - ka_phi @ projector.T
        - projector @ ka_phi.T
        + projector @ (shapes.T @ ka_phi) @ projector.T
        + (projector * eigenvalues) @ projector.T
    )
    return (stiffness + stiffness.T) / 2


def _result(model, data, stiffness, shapes, mass, method, label, extra) -> UpdateResult:
    return matrix_result(
        stiffness,
        method=method,
        message=f"{label} with {data.n_modes} mode(s)",
        residual_norm=eigen_residual(stiffness, mass, shapes, data.eigenvalues),
        details={
            "shapes": shapes,
            "new_nonzeros": count_new_nonzeros(model.stiffness(), stiffness),
            "orthogonality": orthogonality(full_shapes(model, data, method), model.mass).max_off_diagonal,
            **extra,
        },
    )
