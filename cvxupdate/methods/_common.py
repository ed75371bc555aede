"""What the peer methods share: checks of their inputs, and the result they return."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._linalg._checks import readonly, readonly_sparse
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ..result import OPTIMAL, UpdateResult, frozen_details


def require_data(data: Any) -> ModalData:
    """Return ``data`` if it is a ModalData, else raise DataError."""
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    return data


def full_shapes(model: ParameterizedModel, data: ModalData, method: str) -> np.ndarray:
    """The measured shapes at every DOF of the model, in DOF order; DataError if some are missing."""
    dofs = data.model_dofs(model.n_dof)
    if dofs.shape[0] != model.n_dof or len(set(dofs.tolist())) != model.n_dof:
        raise DataError(
            f"{method} needs the modes at every DOF ({model.n_dof}); the data have {dofs.shape[0]} rows. "
            "Expand the measured modes to every DOF first, or use cvxupdate.update with a reduction"
        )
    shapes = np.empty((model.n_dof, data.n_modes))
    shapes[dofs] = data.shapes
    return shapes


def matrix_result(
    stiffness: Any, *, method: str, message: str, residual_norm: float, details: Mapping[str, Any] | None = None
) -> UpdateResult:
    """An UpdateResult for a method that adjusts matrix coefficients directly (no ``theta``)."""
    matrix = sp.csr_array(stiffness)
    matrix.eliminate_zeros()
    return UpdateResult(
        theta=None,
        s=None,
        model=None,
        stiffness=readonly_sparse(matrix),
        residual_norm=float(residual_norm),
        status=OPTIMAL,
        message=message,
        method=method,
        active_bounds=readonly(np.zeros(0, dtype=np.int8)),
        details=frozen_details(details),
    )


def eigen_residual(stiffness: Any, mass: Any, shapes: np.ndarray, eigenvalues: np.ndarray) -> float:
    """``||K Phi - M Phi Lambda||_F``: how well a stiffness reproduces the measured modes (Eq. 2)."""
    return float(np.linalg.norm(stiffness @ shapes - (mass @ shapes) * eigenvalues))
