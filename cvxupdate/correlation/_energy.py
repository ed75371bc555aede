"""Modal strain energy per group: which groups each mode can identify (Eq. 24, Table 5)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._linalg._checks import readonly
from ..modal._modal_data import ModalData
from ..modal._normal_modes import normal_modes
from ..model._parameterized import ParameterizedModel, require_model

__all__ = ["group_modal_stiffness", "strain_energy_distribution"]


def group_modal_stiffness(model: ParameterizedModel, shapes: Any) -> np.ndarray:
    """The modal stiffness of every group, ``S_ij = phi_i^T K_j phi_i``.

    For mass-normalized modes this is the eigenvalue sensitivity
    ``d lambda_i / d theta_j`` (the mass does not depend on ``theta``). One
    sparse product per group: no dense matrix is formed.

    Parameters
    ----------
    model : ParameterizedModel
    shapes : (n, m) array_like or ModalData
        Modes at every DOF of the model.

    Returns
    -------
    (m, p) numpy.ndarray
    """
    model = require_model(model)
    phi = np.asarray(shapes.shapes if isinstance(shapes, ModalData) else shapes, dtype=np.float64)
    if phi.ndim == 1:
        phi = phi[:, None]
    return np.column_stack([np.einsum("ij,ij->j", phi, group @ phi) for group in model.groups])


def strain_energy_distribution(
    model: ParameterizedModel, theta: Any = None, *, n_modes: int | None = None
) -> np.ndarray:
    """The fractional modal strain energy of each group in each mode, in percent (Eq. 24).

    ``E_ij = 100 theta_j phi_i^T K_j phi_i / lambda_i`` with the model's own
    mass-normalized modes ``phi_i`` and eigenvalues ``lambda_i``. Each row sums
    to 100 less the share of the fixed stiffness. White and Maytum use it to
    choose the modes that identify each group; the paper's Table 5 is this
    array for Problem 1's analytical model.

    Parameters
    ----------
    model : ParameterizedModel
    theta : (p,) array_like, optional
        Group values; the model's nominal ones when None.
    n_modes : int, optional
        How many of the lowest modes; all of them when None (dense models).

    Returns
    -------
    (n_modes, p) numpy.ndarray
        Row ``i`` is mode ``i``, column ``j`` group ``j`` (Table 5 layout).

    Raises
    ------
    ModelError
        As :func:`cvxupdate.normal_modes`, or on a bad ``theta``.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> cu.strain_energy_distribution(problem.model)[0].round(2).tolist()   # Table 5, mode 1
    [7.87, 0.05, 70.98, 21.09, 0.0, 0.0]
    """
    model = require_model(model)
    values = model.parameters(theta)
    modes = normal_modes(model, values, n_modes=n_modes)
    energy = 100.0 * group_modal_stiffness(model, modes) * values / modes.eigenvalues[:, None]
    return readonly(energy)
