"""The a-posteriori reduction error of a one-shot TAM fit, and its warning.

Every fit through a reduction (Guyan, IRS, SEREP, a user's) reports how far
the TAM's expansions are from satisfying the unmeasured rows of Eq. (2) in the
updated full model, so that a reduction error large enough to dominate theta
is never silent.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._defaults import REDUCTION_ERROR_WARN
from .._linalg.factorization import factorize
from ..errors import ReductionError
from ..modal._modal_data import ModalData
from ..result import UpdateResult
from ..system._linear_system import LinearSystem

__all__ = ["reduction_error", "with_reduction_error"]


def reduction_error(system: LinearSystem, theta: np.ndarray | None, data: ModalData) -> float | None:
    """The a-posteriori reduction error of a one-shot TAM fit (``UpdateResult.reduction_error``).

    The TAM's expansions ``psi_i = T phi_i`` leave, in the updated full model,
    the unmeasured rows ``rho_i = [(K(theta) - lambda_i M) psi_i]_d``; the
    exact expansions differ from ``psi_i`` by about ``K_dd^{-1} rho_i`` (the
    first step of the exact path). Returns the largest
    ``||K_dd^{-1} rho_i|| / ||psi_i||``: zero for an exact fit, the relative
    error of the TAM's expansions otherwise. None when every DOF is measured.
    ``K_dd`` is the Guyan reduction's factor when there is one, else factored
    here (IRS, SEREP, a user's reduction).
    """
    model, reduction = system.model, system.reduction
    dofs = reduction.dofs
    if dofs.size == model.n_dof or theta is None:
        return None
    dependent = np.setdiff1d(np.arange(model.n_dof), dofs)
    condensation = reduction.condensation
    if condensation is not None:
        factor = condensation.factor
    else:
        try:
            factor = factorize(model.stiffness()[dependent][:, dependent], name="K_dd")
        except ReductionError:
            return None
    psi = reduction.expand(data.shapes)
    rho = (model.stiffness(theta) @ psi)[dependent] - (model.mass @ psi)[dependent] * data.eigenvalues
    correction = factor.solve(rho)
    norms = np.linalg.norm(psi, axis=0)
    return float(np.max(np.linalg.norm(correction, axis=0) / np.where(norms > 0, norms, 1.0)))


def with_reduction_error(result: UpdateResult, system: LinearSystem, data: ModalData) -> UpdateResult:
    """``result`` with its :func:`reduction_error` and, when it is large, a warning naming the exact path."""
    estimate = reduction_error(system, result.theta, data)
    if estimate is None:
        return result
    warnings = result.warnings
    if estimate > REDUCTION_ERROR_WARN:
        warnings += (
            f"the {system.reduction.kind} TAM's expansions of the measured modes are off by up to "
            f"{estimate:.2g} (relative, a-posteriori estimate in the updated model): that reduction error enters "
            "theta (with exact modes too); reduction='dynamic' is the exact path for incomplete DOFs",
        )
    return dataclasses.replace(result, reduction_error=estimate, warnings=warnings)
