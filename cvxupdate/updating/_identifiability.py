"""The identifiability front end: diagnose a (model, data, reduction) before any update."""

from __future__ import annotations

from typing import Any

from .._linalg._checks import is_choice
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import ReductionSpec
from ..result import DYNAMIC_RESIDUAL, canonical_method
from ..system import Identifiability, diagnose
from ..system._build import build_system
from ._dynamic_condensation import DYNAMIC_REDUCTION
from ._dynamic_residual import dynamic_residual_jacobian

__all__ = ["identifiability"]


def identifiability(
    model: ParameterizedModel,
    data: ModalData,
    reduction: ReductionSpec = "guyan",
    *,
    method: str | None = None,
    theta: Any = None,
) -> Identifiability:
    """Report what the measured modes can determine, before any solve.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
    reduction : None, "guyan", "irs", "serep", "dynamic", (name, options), Reduction or callable, default "guyan"
        The test-analysis model of the submatrix method (ignored for the
        dynamic residual, and when the modes cover every DOF). ``"dynamic"``,
        the exact path of :func:`cvxupdate.update`, fits the dynamic residual
        at the test DOFs, so it is diagnosed as ``method="dynamic-residual"``.
    method : None or "dynamic-residual", default None
        None diagnoses the stacked system ``L`` of the submatrix method (the
        same for every solve method); ``"dynamic-residual"`` the Jacobian of
        the modal dynamic residual, which keeps the unmeasured mode components
        as unknowns (:func:`cvxupdate.methods.dynamic_residual`).
    theta : (p,) array_like, optional
        For the dynamic residual: where the Jacobian is evaluated (the
        diagnosis of a nonlinear problem is local); nominal when None.

    Returns
    -------
    Identifiability
        ``rank``, ``n_parameters``, ``singular_values``, ``condition_number``
        and the unidentifiable group combinations.

    Raises
    ------
    DataError, ReductionError
        If the data do not fit the model or the reduction fails.

    Examples
    --------
    Three springs in a chain, measured at the two ends: under Guyan reduction
    the two springs in series around the middle DOF act only through their
    series stiffness.

    >>> import cvxupdate as cu
    >>> from cvxupdate.elements import Spring, assemble
    >>> model = assemble([Spring("g", 0), Spring("a", 0, 1), Spring("b", 1, 2)],
    ...                  masses=[1.0, 0.5, 1.0], nominal={"g": 10.0, "a": 5.0, "b": 8.0})
    >>> data = cu.normal_modes(model.with_nominal([12.0, 4.0, 9.0])).at_dofs([0, 2])
    >>> report = cu.identifiability(model, data)
    >>> report.rank, report.n_parameters, report.unidentifiable
    (2, 3, [('a', 'b')])
    >>> cu.identifiability(model, data, method="dynamic-residual").unidentifiable
    []
    """
    require_model(model)
    if is_choice(reduction, (DYNAMIC_REDUCTION,)) and method is None:
        method = DYNAMIC_RESIDUAL  # the exact path's residual is the dynamic residual at the test DOFs
    if is_choice(canonical_method(method), (DYNAMIC_RESIDUAL,)):
        return dynamic_residual_jacobian(model, data, theta)
    if method is not None:
        raise DataError(f"method must be None (the stacked system L) or 'dynamic-residual', got {method!r}")
    if theta is not None:
        raise DataError("theta is for method='dynamic-residual'; L of the submatrix method does not depend on it")

    return diagnose(build_system(model, data, reduction, check=False))
