"""The stacked linear system ``L s = r`` of the submatrix method (Eq. 14-21)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import finite_vector, index_vector, readonly, real_array
from .errors import DataError, IdentifiabilityError
from .identifiability import Identifiability, diagnose
from .modal import ModalData
from .model import ParameterizedModel, require_model
from .reduction import Reduction, ReductionSpec, resolve_reduction
from .validation import collinear_warnings

__all__ = ["LinearSystem", "build_system", "check_identifiable"]


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """The stacked system ``L s = r`` (Eq. 18-20) with ``s = theta - theta0``.

    Attributes
    ----------
    matrix : (q, p) numpy.ndarray
        ``L``: column ``j`` stacks the columns of ``L_j = K_jR Phi_m`` (Eq. 15, 19).
    rhs : (q,) numpy.ndarray
        ``r``: the stacked columns of ``R = M_R Phi_m Lambda_m - K_aR Phi_m`` (Eq. 16, 20).
    rows : (q, 2) numpy.ndarray of int
        For each row, the model DOF (a test DOF) and the mode (0-based index
        into the data) it comes from.
    model : ParameterizedModel
        The model whose nominal values are ``theta0``.
    reduction : Reduction
        The reduction used to build the system.
    """

    matrix: np.ndarray
    rhs: np.ndarray
    rows: np.ndarray
    model: ParameterizedModel
    reduction: Reduction

    def __post_init__(self) -> None:
        model = require_model(self.model, "LinearSystem.model")
        if not isinstance(self.reduction, Reduction) or self.reduction.n_dof != model.n_dof:
            raise DataError(f"LinearSystem.reduction must be a Reduction of the model's {model.n_dof} DOFs")
        matrix = real_array(self.matrix, "LinearSystem.matrix", DataError, "must be a real (q, p) matrix")
        if matrix.ndim != 2 or matrix.shape[1] != model.n_groups or not np.all(np.isfinite(matrix)):
            raise DataError(f"LinearSystem.matrix must be a finite (q, {model.n_groups}) matrix, got {matrix.shape}")
        rhs = finite_vector(self.rhs, "LinearSystem.rhs", DataError, length=matrix.shape[0])
        rows = real_array(self.rows, "LinearSystem.rows", DataError, "must be a (q, 2) integer array")
        if rows.shape != (matrix.shape[0], 2) or matrix.shape[0] == 0:
            raise DataError(f"LinearSystem.rows must be a (q, 2) array of (DOF, mode) pairs, q = {matrix.shape[0]} > 0")
        rows = index_vector(rows.ravel(), "LinearSystem.rows", DataError, upper=model.n_dof, unique=False).reshape(
            -1, 2
        )
        if not np.all(np.isin(rows[:, 0], self.reduction.dofs)):
            raise DataError("LinearSystem.rows name DOFs that are not test DOFs of LinearSystem.reduction")
        for field, value in (("matrix", matrix), ("rhs", rhs), ("rows", rows)):
            object.__setattr__(self, field, readonly(value))

    @property
    def n_equations(self) -> int:
        """``q = r * m``."""
        return self.matrix.shape[0]

    @property
    def n_parameters(self) -> int:
        """``p``."""
        return self.matrix.shape[1]

    @property
    def n_modes(self) -> int:
        """Number of measured modes ``m`` in the system."""
        return int(self.rows[:, 1].max()) + 1

    def influence(self) -> np.ndarray:
        """Relative effect of each group on the equations: ``|theta0_j| ||L_j|| / ||L diag(theta0)||``.

        A group with a tiny influence changes the equations less than round-off
        or measurement error can: its value cannot be identified from the data.
        Groups with a zero nominal value are measured by ``||L_j||`` alone.
        """
        weights = np.where(self.model.nominal != 0, np.abs(self.model.nominal), 1.0)
        effects = np.linalg.norm(self.matrix, axis=0) * weights
        total = float(np.linalg.norm(effects))
        return effects / total if total > 0 else effects

    @property
    def names(self) -> tuple[str, ...]:
        """The group names, one per column."""
        return self.model.names

    def residual(self, s: np.ndarray) -> np.ndarray:
        """Return the residual ``L s - r`` of Eq. (18).

        Parameters
        ----------
        s : (p,) array_like
            Scaling factors ``theta - theta0``.

        Returns
        -------
        (q,) numpy.ndarray
        """
        return self.matrix @ finite_vector(s, "s", DataError, length=self.n_parameters) - self.rhs

    def scaled_singular_values(self) -> np.ndarray:
        """Singular values of ``L`` with its columns scaled to unit norm, largest first.

        The column scaling makes the rank judgement independent of the units of
        the group values.
        """
        return np.linalg.svd(unit_columns(self.matrix)[0], compute_uv=False)

    def condition_number(self) -> float:
        """Condition number of the column-scaled ``L`` (inf when rank-deficient)."""
        values = self.scaled_singular_values()
        return float(values[0] / values[-1]) if values[-1] > 0 else math.inf


def build_system(
    model: ParameterizedModel,
    data: ModalData,
    reduction: ReductionSpec = "guyan",
    *,
    check: bool = True,
) -> LinearSystem:
    """Build ``L s = r`` from the model and the measured modes (Eq. 14-20).

    With the reduction ``T`` and ``Psi = T Phi_m``, every block is formed from
    the action of the sparse matrices on ``Psi``: ``L_j = T^T (K_j Psi)`` and
    ``R = T^T (M Psi Lambda - K(theta0) Psi)``, which equals Eq. (15)-(16)
    with ``K_jR = T^T K_j T`` without forming any reduced submatrix.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Measured shapes at the test DOFs and their eigenvalues.
    reduction : None, "guyan", Reduction or callable, default "guyan"
        How to reduce the model to the test DOFs. Ignored when the data cover
        every DOF (then no reduction is done); when they do not, None is an error.
    check : bool, default True
        Check identifiability (Eq. 21 and the rank of ``L``) and raise if it fails.

    Returns
    -------
    LinearSystem

    Raises
    ------
    DataError
        If the data do not fit the model.
    IdentifiabilityError
        If ``check`` and the system cannot determine every group (see
        :func:`check_identifiable`).
    """
    require_model(model)
    if not isinstance(check, bool):
        raise DataError(f"check must be True or False, got {check!r}")
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    dofs = data.model_dofs(model.n_dof)
    reduction_ = resolve_reduction(reduction, model, dofs)
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported just below
        psi = reduction_.expand(data.shapes)
        columns = [reduction_.project(np.asarray(group @ psi)).ravel(order="F") for group in model.groups]
        matrix = np.column_stack(columns)
        inertia = np.asarray(model.mass @ psi) * data.eigenvalues
        rhs = reduction_.project(inertia - np.asarray(model.stiffness() @ psi)).ravel(order="F")
        scales = np.append(np.linalg.norm(matrix, axis=0), np.linalg.norm(rhs))
    if not (np.all(np.isfinite(matrix)) and np.all(np.isfinite(rhs)) and np.all(np.isfinite(scales))):
        raise DataError("L or r overflowed to inf: rescale the model or the mode shapes (e.g. mass-normalize them)")
    collinear_warnings(data, psi, model)  # raises DataError on the same mode twice
    rows = np.column_stack([np.tile(dofs, data.n_modes), np.repeat(np.arange(data.n_modes), dofs.size)])
    system = LinearSystem(readonly(matrix), readonly(rhs), readonly(rows), model, reduction_)
    if check:
        check_identifiable(system)
    return system


def check_identifiable(system: LinearSystem, *, allow_rank_deficient: bool = False) -> Identifiability:
    """Diagnose ``L`` and raise unless it has full column rank.

    Checks the counting condition ``q >= p`` (Eq. 21), the groups that do not
    act on the data, and then the rank of the column-scaled ``L``. This is the
    one place where a solve decides whether a rank-deficient system is an error.

    Parameters
    ----------
    system : LinearSystem
    allow_rank_deficient : bool, default False
        True for solves that pick one solution of a rank-deficient system
        (regularized ones): the diagnosis is returned without raising.

    Returns
    -------
    Identifiability
        See :func:`cvxupdate.identifiability`.

    Raises
    ------
    IdentifiabilityError
        With the number of missing equations and the modes or test DOFs that
        would supply them, or with the groups that the data cannot tell apart.
    """
    if not isinstance(system, LinearSystem):
        raise IdentifiabilityError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    return diagnose(system).require(allow_rank_deficient=allow_rank_deficient)


def unit_columns(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale the columns of ``matrix`` to unit norm; return it and the norms (zero columns stay zero)."""
    norms = np.linalg.norm(matrix, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    return matrix / safe, norms
