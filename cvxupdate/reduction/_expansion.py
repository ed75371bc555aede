"""Expansion of measured modes from the test DOFs to every DOF of the model.

Users plot and correlate expanded modes (MAC against the model's modes, strain
energy), and the dynamic residual compares its fitted shapes with them.

- :func:`expand_guyan`: static expansion ``phi = T_G phi_a`` (Eq. 10-11).
- :func:`expand_dynamic`: the dynamic (frequency-dependent) expansion, one
  solve per mode: ``phi_d = -(K_dd - lambda M_dd)^{-1} (K_da - lambda M_da) phi_a``.
- :func:`expand_serep`: ``phi = Phi Phi_a^+ phi_a`` from the model's modes
  (O'Callahan, Avitabile and Riemer 1989).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from .._linalg.factorization import SingularMatrixError, lu_solver
from ..errors import DataError, ReductionError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ._base import Reduction
from ._guyan import guyan
from ._serep import serep

__all__ = ["expand_dynamic", "expand_guyan", "expand_serep"]


def expand_guyan(model: ParameterizedModel, data: ModalData, theta: Any = None) -> ModalData:
    """Guyan (static) expansion of the measured shapes to every DOF (Eq. 10-11).

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Shapes at the test DOFs.
    theta : (p,) array_like, optional
        Group values of the stiffness used; nominal when None.

    Returns
    -------
    ModalData
        Shapes at every DOF (in model order, ``dofs=None``), the same eigenvalues.

    Raises
    ------
    DataError, ReductionError
        As :func:`cvxupdate.guyan`.
    """
    _check(model, data)
    return _expand(guyan(model, data.model_dofs(model.n_dof), theta), data)


def expand_serep(
    model: ParameterizedModel, data: ModalData, theta: Any = None, *, n_modes: int | None = None
) -> ModalData:
    """SEREP expansion: the measured shapes as combinations of the model's lowest modes.

    ``phi = Phi (Phi_a^+ phi_a)``, the least-squares fit of the retained modes
    to the measured shapes at the test DOFs. Parameters as
    :func:`cvxupdate.serep`; returns shapes at every DOF as :func:`expand_guyan`.
    """
    _check(model, data)
    return _expand(serep(model, data.model_dofs(model.n_dof), theta, n_modes=n_modes), data)


def expand_dynamic(model: ParameterizedModel, data: ModalData, theta: Any = None) -> ModalData:
    """Dynamic expansion: the unmeasured part of each mode from the dependent rows of Eq. (2).

    For mode ``i``, ``(K_dd - lambda_i M_dd) phi_d = -(K_da - lambda_i M_da) phi_a``:
    one sparse factorization per mode. Exact for an exact mode of the model
    with ``theta``; with ``lambda = 0`` it is the Guyan expansion.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Shapes at the test DOFs and their eigenvalues.
    theta : (p,) array_like, optional
        Group values of the stiffness used; nominal when None.

    Returns
    -------
    ModalData
        Shapes at every DOF (in model order, ``dofs=None``), the same eigenvalues.

    Raises
    ------
    DataError
        If the data do not fit the model.
    ReductionError
        If ``K_dd - lambda_i M_dd`` is singular: the measured eigenvalue is
        one of the model with the test DOFs held, and the unmeasured part is
        not determined by the measured one.
    """
    _check(model, data)
    n = model.n_dof
    active = data.model_dofs(n)
    dependent = np.setdiff1d(np.arange(n), active)
    shapes = np.zeros((n, data.n_modes))
    shapes[active] = data.shapes
    stiffness = model.stiffness(theta)
    if dependent.size == 0:
        return ModalData(shapes, data.eigenvalues)
    # The shift can cancel K_dd and lambda M_dd: pivots are judged against the size of the terms.
    largest_stiffness = float(abs(stiffness[dependent][:, dependent]).max())
    largest_mass = float(abs(model.mass[dependent][:, dependent]).max())
    for i, eigenvalue in enumerate(data.eigenvalues):
        terms = max(largest_stiffness, eigenvalue * largest_mass)
        dynamic = sp.csr_array(stiffness - eigenvalue * model.mass)
        rows = dynamic[dependent]
        try:
            solve = lu_solver(rows[:, dependent], scale=terms)
        except SingularMatrixError:
            raise ReductionError(
                f"mode {i}: K_dd - lambda M_dd is singular at lambda = {eigenvalue:.6g} (an eigenvalue of the "
                "model with the test DOFs held), so the unmeasured part is not determined; use expand_serep"
            ) from None
        shapes[dependent, i] = solve(-(rows[:, active] @ data.shapes[:, i]))
    return ModalData(shapes, data.eigenvalues)


def _check(model: ParameterizedModel, data: ModalData) -> None:
    require_model(model)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")


def _expand(reduction: Reduction, data: ModalData) -> ModalData:
    return ModalData(reduction.expand(data.shapes), data.eigenvalues)
