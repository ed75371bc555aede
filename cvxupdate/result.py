"""The result of a stiffness update: one result type, its history record, its status and method names."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp

from ._linalg._checks import readonly, readonly_sparse
from .model._parameterized import ParameterizedModel
from .system._linear_system import LinearSystem

__all__ = [
    "DYNAMIC_RESIDUAL",
    "MAX_ITER",
    "METHOD_ALIASES",
    "OPTIMAL",
    "SKIPPED",
    "STALLED",
    "STATUSES",
    "IterationRecord",
    "UpdateResult",
    "canonical_method",
    "relative_change",
]

#: An update that met its stopping rule (or a direct solve that succeeded).
OPTIMAL = "optimal"
#: An iterative update that used up ``max_iter`` before its stopping rule was met.
MAX_ITER = "max_iter"
#: An iterative update whose line search or damping could not lower the residual.
STALLED = "stalled"
#: Every status an :class:`UpdateResult` carries.
STATUSES = (OPTIMAL, MAX_ITER, STALLED)
#: A start of the dynamic residual that did not run (its ``details["starts"]`` records).
SKIPPED = "skipped"

#: The method name of the modal dynamic residual (:func:`cvxupdate.methods.dynamic_residual`).
DYNAMIC_RESIDUAL = "dynamic-residual"

#: The one spelling of each method name (hyphens, as ``method="dynamic-residual"``), keyed by
#: the other spellings that are accepted wherever a method is named (underscores, as in 0.1's
#: ``"white_maytum"`` and ``"berman_nagy"`` results and the Python function names).
METHOD_ALIASES = {
    "dynamic_residual": DYNAMIC_RESIDUAL,
    "white_maytum": "white-maytum",
    "berman_nagy": "berman-nagy",
}


def canonical_method(name: Any) -> Any:
    """The one spelling of a method name (see :data:`METHOD_ALIASES`); anything else is returned as it is."""
    return METHOD_ALIASES.get(name, name) if isinstance(name, str) else name


def relative_change(new: np.ndarray, old: np.ndarray) -> float:
    """``||new - old|| / ||new||`` (the absolute change when ``new`` is zero): the ``relative_change`` of a record."""
    size = float(np.linalg.norm(new))
    change = float(np.linalg.norm(new - old))
    return change / size if size > 0 else change


class IterationRecord(NamedTuple):
    """One step of an iterative update: the one entry type of :attr:`UpdateResult.history`.

    Every iterative path records it: the iterated TAM (one fit per entry), the
    dynamic residual and sensitivity updating (one accepted Gauss-Newton step
    per entry).

    Attributes
    ----------
    iteration : int
        1 for the first step.
    theta : (p,) numpy.ndarray
        The group values after this step.
    relative_change : float
        ``||theta_k - theta_{k-1}|| / ||theta_k||`` (``theta_0`` = nominal).
    residual_norm : float
        The residual norm after this step: ``||L s - r||`` of its stacked
        system for the iterated TAM, the dynamic residual for that method, the
        weighted eigen-residual for sensitivity updating, the condensation
        residual (without the prior's rows) for the exact path.
    step_norm : float or None
        Sensitivity updating: ``||delta theta / |theta0| ||`` of the accepted step.
    damping : float or None
        Sensitivity updating: the Levenberg-Marquardt damping ``mu`` after the step. The exact path's
        direct elimination: the prior's weight in the step over ``||J diag(|theta0|)||_2^2`` (None once
        the prior is released or where the steps were not regularized).
    min_mac : float or None
        Sensitivity updating: the smallest MAC of the paired modes after the step.
    """

    iteration: int
    theta: np.ndarray
    relative_change: float
    residual_norm: float
    step_norm: float | None = None
    damping: float | None = None
    min_mac: float | None = None


@dataclass(frozen=True, eq=False)
class UpdateResult:
    """What an update returns, whatever the method.

    Attributes
    ----------
    theta : (p,) numpy.ndarray or None
        The updated group values ``theta0 + s``; None for methods without group
        parameters.
    s : (p,) numpy.ndarray or None
        The scaling factors ``s = theta - theta0`` (Eq. 3, 17).
    model : ParameterizedModel or None
        The updated model: the same matrices with ``theta`` as nominal values.
    stiffness : scipy.sparse.csr_array
        The updated (n, n) stiffness matrix ``K(theta)`` (Eq. 3 / 23).
    residual_norm : float
        ``||L s - r||_2`` of the stacked system (Eq. 18); for
        ``method="dynamic-residual"``, the norm of the dynamic residual.
    status : str
        ``"optimal"``: the solver's status (cvxpy's for ``method="cvxpy"``); a
        solve that ends otherwise raises :class:`~cvxupdate.SolverError` instead.
        Iterative updates that stop before their rule is met return
        ``"max_iter"`` or ``"stalled"`` with ``converged=False`` and a warning.
    message : str
        What the solver said.
    method : str
        ``"normal"``, ``"lstsq"``, ``"cvxpy"`` or ``"dynamic-residual"`` from
        :func:`cvxupdate.update`; the peer method's name for :mod:`cvxupdate.methods`
        (``"white-maytum"``, ``"kabe"``, ``"baruch"``, ``"berman-nagy"``, ``"sensitivity"``; see ``METHOD_ALIASES``).
    active_bounds : (p,) numpy.ndarray of int8
        ``-1`` on the lower bound, ``+1`` on the upper bound, ``0`` free (as in
        ``scipy.optimize.lsq_linear``).
    system : LinearSystem or None
        The stacked system that was solved.
    lam : float or None
        The regularization weight used, when the fit was regularized.
    covariance : (p, p) numpy.ndarray or None
        First-order covariance of ``theta``, when it can be estimated.
    history : tuple
        One entry per iteration for iterative methods (empty otherwise).
    converged : bool or None
        Whether an iterative method met its stopping rule; None for direct ones.
    warnings : tuple of str
        Things the user should know that did not stop the update (for example
        eigenvalues that look like Hz, or nearly collinear measured modes).
    details : mapping
        Method-specific extras (read-only), documented by each method.
    reduction_error : float or None
        For a one-shot fit through a test-analysis model (:func:`cvxupdate.update`
        with a reduction, not every DOF measured): an a-posteriori estimate of
        the TAM's reduction error, the largest relative correction
        ``||K_dd^{-1} [(K(theta) - lambda_i M) psi_i]_d|| / ||psi_i||`` that
        the updated full model makes to the TAM's expansions ``psi_i = T phi_i``
        (zero for an exact fit); above ``REDUCTION_ERROR_WARN`` a warning names
        the exact path, ``reduction="dynamic"``. None otherwise.
    """

    theta: np.ndarray | None
    s: np.ndarray | None
    model: ParameterizedModel | None
    stiffness: sp.csr_array
    residual_norm: float
    status: str
    message: str
    method: str
    active_bounds: np.ndarray
    system: LinearSystem | None = None
    lam: float | None = None
    covariance: np.ndarray | None = None
    history: tuple[IterationRecord, ...] = ()
    converged: bool | None = None
    warnings: tuple[str, ...] = ()
    details: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    reduction_error: float | None = None

    @property
    def standard_errors(self) -> np.ndarray | None:
        """``sqrt(diag(covariance))``: the standard error of each group value; None without a covariance.

        With a noise model (``cu.update(..., noise=...)``) it is the Cramer-Rao
        bound at the solution for ``refine="ml"``, and the sandwich form of the
        equation-error estimate for the plain stacked-system fits.
        """
        if self.covariance is None:
            return None
        return np.sqrt(np.maximum(np.diag(self.covariance), 0.0))

    @property
    def relative_residual(self) -> float | None:
        """``||L s - r|| / ||r||``: how much of the nominal model's misfit is left.

        None when the result carries no stacked system.
        """
        if self.system is None:
            return None
        norm = float(np.linalg.norm(self.system.rhs))
        return self.residual_norm / norm if norm > 0 else 0.0

    def __repr__(self) -> str:
        theta = None if self.theta is None else np.array2string(self.theta, precision=6)
        return (
            f"UpdateResult(method={self.method!r}, status={self.status!r}, theta={theta}, "
            f"residual_norm={self.residual_norm:.6g}, active_bounds={self.active_bounds.tolist()})"
        )


def group_result(
    model: ParameterizedModel,
    theta: np.ndarray,
    *,
    method: str,
    message: str,
    residual_norm: float,
    active_bounds: np.ndarray | None = None,
    details: Mapping[str, Any] | None = None,
    **fields: Any,
) -> UpdateResult:
    """An UpdateResult for a method that finds group values ``theta`` (the peers, the dynamic residual, the exact
    path, the maximum-likelihood refinement): the updated model and stiffness formed, ``details`` frozen."""
    theta = readonly(np.array(theta, dtype=np.float64))
    updated = model.with_nominal(theta)
    active = np.zeros(model.n_groups, dtype=np.int8) if active_bounds is None else active_bounds
    return UpdateResult(
        theta=theta,
        s=readonly(theta - model.nominal),
        model=updated,
        stiffness=readonly_sparse(updated.stiffness()),
        residual_norm=float(residual_norm),
        status=fields.pop("status", OPTIMAL),
        message=message,
        method=method,
        active_bounds=readonly(np.asarray(active, dtype=np.int8)),
        details=frozen_details(details),
        **fields,
    )


def frozen_details(details: Mapping[str, Any] | None) -> Mapping[str, Any]:
    """The ``details`` of a result, frozen as the rest of an UpdateResult is.

    A read-only mapping whose arrays are read-only copies (CSR for sparse
    matrices), also inside nested mappings, lists and tuples (which become
    tuples): writing to any of them raises, and none is the caller's array.
    """
    return MappingProxyType({key: _frozen(value) for key, value in (details or {}).items()})


def _frozen(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value if not value.flags.writeable else readonly(np.array(value))
    if sp.issparse(value):
        return readonly_sparse(sp.csr_array(value, copy=True))
    if isinstance(value, Mapping):
        return frozen_details(value)
    if isinstance(value, (list, tuple)) and not hasattr(value, "_fields"):
        return tuple(_frozen(item) for item in value)
    return value
