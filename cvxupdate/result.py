"""The result of a stiffness update."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import scipy.sparse as sp

from .model._parameterized import ParameterizedModel
from .system._linear_system import LinearSystem

__all__ = ["UpdateResult"]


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
        (``"white_maytum"``, ``"kabe"``, ``"baruch"``, ``"berman_nagy"``, ``"sensitivity"``).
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
    history: tuple = ()
    converged: bool | None = None
    warnings: tuple[str, ...] = ()
    details: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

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
