"""The stacked linear system ``L s = r`` (Eq. 18-20) with a label per row."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._linalg._checks import finite_vector, index_vector, readonly, real_array
from ..errors import DataError
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction
from ._identifiability import Identifiability, diagnose_matrix, influence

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
        """Relative effect of each group on the equations (see :func:`diagnosis`: the one rule)."""
        return influence(self.matrix, self.model.nominal)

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

    def diagnosis(self) -> Identifiability:
        """What ``L`` determines (Eq. 21 and the rank of the column-scaled ``L``).

        The one identifiability rule of the package (:func:`cvxupdate.identifiability`,
        :func:`cvxupdate.check_identifiable`, the peer methods): groups whose
        influence is below round-off are silent, the rank is judged on the
        column-scaled matrix.
        """
        return diagnose_matrix(
            self.matrix, self.model.nominal, self.names, n_test_dofs=self.reduction.n_test_dofs, n_modes=self.n_modes
        )

    def scaled_singular_values(self) -> np.ndarray:
        """Singular values of ``L`` with its columns scaled to unit norm, largest first (:meth:`diagnosis`).

        The column scaling makes the rank judgement independent of the units of
        the group values; a silent group's column counts as zero.
        """
        return self.diagnosis().singular_values

    def condition_number(self) -> float:
        """Condition number of the column-scaled ``L`` (inf when rank-deficient, by :meth:`diagnosis`'s rule)."""
        return self.diagnosis().condition_number
