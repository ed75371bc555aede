"""White and Maytum's first-order eigenvalue sensitivity with analytical modes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .._linalg._checks import describe, finite_vector, index_vector
from .._linalg._scaling import unit_columns, vector_norm
from ..correlation._energy import group_modal_stiffness
from ..errors import DataError, IdentifiabilityError, SolverError
from ..modal._modal_data import ModalData
from ..modal._normal_modes import normal_modes
from ..model._parameterized import ParameterizedModel, require_model
from ..result import UpdateResult, group_result
from ..system._identifiability import diagnose_matrix

__all__ = ["white_maytum"]


def white_maytum(
    model: ParameterizedModel,
    eigenvalues: Any,
    modes: Sequence[int] | np.ndarray,
    *,
    exclude: Sequence[int | str] = (),
) -> UpdateResult:
    """Scaling factors from measured eigenvalues and the analytical modes (White and Maytum).

    White, C. W., and Maytum, B. D., "Eigensolution Sensitivity to Parametric
    Model Perturbations", Shock and Vibration Bulletin 46 (5), 1976 (the
    paper's Ref. 11). The measured mode shapes are approximated by the
    analytical (mass-normalized) ones, so that one first-order equation per mode,

    ``sum_j s_j phi_ai^T K_j phi_ai = lambda_i - lambda_ai``,

    determines the scaling factors ``s`` by least squares. The paper's Table 6
    compares it with the submatrix method; Eq. (24) (see
    :func:`cvxupdate.strain_energy_distribution`) is how modes are chosen.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model.
    eigenvalues : (k,) array_like or ModalData
        Measured eigenvalues ``omega**2`` in (rad/s)**2, one per entry of
        ``modes`` (a ModalData gives its eigenvalues).
    modes : sequence of int
        The analytical mode (0-based) each measured eigenvalue belongs to.
    exclude : sequence of int or str, default ()
        Groups (index or name) left out of the fit; their ``s`` is 0.

    Returns
    -------
    UpdateResult
        ``method="white-maytum"``; ``residual_norm`` is the norm of the
        first-order equations' residual. ``details``: ``"sensitivity"`` (k, p)
        the matrix ``phi_ai^T K_j phi_ai``, ``"analytical_eigenvalues"``,
        ``"modes"``, ``"excluded"`` (indices).

    Raises
    ------
    DataError
        If the eigenvalues and modes do not match, or a mode is out of range.
    IdentifiabilityError
        If the chosen modes cannot determine the remaining groups (fewer modes
        than groups, or collinear sensitivities).

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> exact = problem.exact_modes()
    >>> modes = [0, 1, 3, 6, 7]                      # Table 6, five modes, s2 left out
    >>> res = cu.methods.white_maytum(problem.model, exact.eigenvalues[modes], modes, exclude=["k2"])
    >>> res.s.round(1)
    array([-461.8,    0. ,  463.1, -164.6,   -0.5,   -2. ])
    """
    model = require_model(model)
    if isinstance(eigenvalues, ModalData):
        eigenvalues = eigenvalues.eigenvalues
    measured = finite_vector(eigenvalues, "eigenvalues", DataError)
    index = index_vector(modes, "modes", DataError, upper=model.n_dof, what="mode")
    if index.size == 0 or index.size != measured.size:
        raise DataError(
            f"eigenvalues has {measured.size} entries and modes {index.size}; give one analytical mode per "
            "measured eigenvalue"
        )
    if np.any(measured <= 0):
        raise DataError("eigenvalues must be positive (rad/s)^2")
    if not isinstance(exclude, (list, tuple, np.ndarray)):
        raise DataError(f"exclude must be a list of group names or indices, got {describe(exclude)}")
    excluded = sorted({model.group_index(group) for group in exclude})
    free = np.array([j for j in range(model.n_groups) if j not in excluded], dtype=np.int64)
    if free.size == 0:
        raise IdentifiabilityError("every group is excluded; nothing is left to identify")
    analytical = normal_modes(model, n_modes=int(index.max()) + 1)
    sensitivity = group_modal_stiffness(model, analytical.shapes[:, index])
    rhs = measured - analytical.eigenvalues[index]
    matrix = sensitivity[:, free]
    if index.size < free.size:
        raise IdentifiabilityError(
            f"{index.size} eigenvalues cannot determine {free.size} groups; use at least {free.size} modes "
            "or exclude groups with little strain energy (cvxupdate.strain_energy_distribution)"
        )
    diagnosis = diagnose_matrix(
        matrix, model.nominal[free], [model.names[j] for j in free], n_test_dofs=1, n_modes=index.size, subject="E"
    )
    if not diagnosis.identifiable:
        raise IdentifiabilityError(
            "the chosen modes' eigenvalue sensitivities are collinear; choose other modes or exclude groups"
        )
    scaled, norms = unit_columns(matrix)
    with np.errstate(over="ignore"):
        solution = np.linalg.lstsq(scaled, rhs, rcond=None)[0] / norms
        theta = model.nominal[free] + solution
    if not np.all(np.isfinite(theta)):
        raise SolverError("the correction overflows: the eigenvalues are far too large for the model; check their unit")
    s = np.zeros(model.n_groups)
    s[free] = solution
    return group_result(
        model,
        model.nominal + s,
        method="white-maytum",
        message=f"first-order eigenvalue sensitivity with {index.size} analytical modes, {free.size} groups",
        residual_norm=vector_norm(matrix @ solution - rhs),
        details={
            "sensitivity": sensitivity,
            "analytical_eigenvalues": analytical.eigenvalues[index],
            "modes": index,
            "excluded": tuple(excluded),
        },
    )
