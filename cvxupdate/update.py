"""One call from model and measured modes to the updated model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from .bounds import Bounds, resolve_bounds
from .modal import ModalData
from .model import ParameterizedModel
from .reduction import ReductionSpec
from .result import UpdateResult
from .solvers import check_method, solve
from .system import build_system
from .validation import check_modes

__all__ = ["update"]


def update(
    model: ParameterizedModel,
    data: ModalData,
    *,
    reduction: ReductionSpec = "guyan",
    method: str = "normal",
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
) -> UpdateResult:
    """Correct the group values of ``model`` so that it reproduces the measured modes.

    The submatrix method: reduce the model to the test DOFs (Eq. 7-13), stack
    ``L s = r`` (Eq. 14-20), check identifiability (Eq. 21), solve in the
    least-squares sense (Eq. 22 or its alternatives) and return
    ``K = K_a + sum_j s_j K_j`` (Eq. 3). No eigensolution, no iteration.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model; its nominal values are ``theta0``.
    data : ModalData
        Measured shapes at the test DOFs and eigenvalues.
    reduction : None, "guyan", Reduction or callable, default "guyan"
        The test-analysis model. Ignored when the modes cover every DOF.
    method : {"normal", "lstsq", "cvxpy"}, default "normal"
        See :func:`cvxupdate.solve`.
    bounds : None or (lower, upper)
        Bounds on ``theta`` (``method="cvxpy"``); e.g. ``(0, None)`` keeps every
        group value non-negative.
    solver_options : mapping, optional
        Passed to ``cvxpy.Problem.solve`` (``method="cvxpy"``).

    Returns
    -------
    UpdateResult

    Raises
    ------
    DataError, ReductionError, IdentifiabilityError, BoundsError, SolverError
        Before any solve, on bad input; see each stage.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> data = problem.simulated.select([0])
    >>> res = cu.update(problem.model, data)
    >>> round(float(res.theta[5]), 1)        # k6 < 0: physically unrealizable
    -2.5
    >>> res = cu.update(problem.model, data, method="cvxpy", bounds=(0, None))
    >>> float(res.theta[5]), int(res.active_bounds[5])
    (0.0, -1)
    """
    if isinstance(model, ParameterizedModel):
        # Reject a bad method or bad bounds before the reduction does any work.
        check_method(method)
        resolve_bounds(bounds, model.nominal, model.names)
    system = build_system(model, data, reduction, check=False)
    notes = check_modes(system.model, data, system.reduction)  # warnings: eigenvalue units, look-alike modes
    result = solve(system, method, bounds=bounds, solver_options=solver_options)
    return replace(result, warnings=result.warnings + notes) if notes else result
