"""The stacked linear system ``L s = r`` (Eq. 18-20) with a label per row."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._linalg._checks import finite_vector, index_vector, readonly, real_array
from .._linalg._scaling import unit_columns
from ..errors import DataError
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction

__all__ = ["LinearSystem"]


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
