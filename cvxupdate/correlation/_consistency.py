"""Is a stiffness matrix consistent with the model's structure (the paper's Table 1 conditions)?"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import CONSISTENCY_RTOL
from .._linalg._checks import readonly, square_sparse
from ..errors import ModelError
from ..model._parameterized import ParameterizedModel, require_model

__all__ = ["Consistency", "consistency"]


@dataclass(frozen=True, eq=False)
class Consistency:
    """How far a stiffness matrix is from every ``K_fixed + sum_j theta_j K_j``.

    Attributes
    ----------
    theta : (p,) numpy.ndarray
        The group values of the closest consistent matrix (least squares over
        the coefficients).
    defect : float
        ``min_theta ||K - K(theta)||_F / ||K||_F``: 0 for a matrix the groups
        can make (the paper's consistency conditions hold), positive otherwise.
    """

    theta: np.ndarray
    defect: float

    @property
    def consistent(self) -> bool:
        """True when ``defect <= CONSISTENCY_RTOL``."""
        return self.defect <= CONSISTENCY_RTOL


def consistency(model: ParameterizedModel, stiffness: Any) -> Consistency:
    """Check a stiffness matrix against the model's group structure.

    The paper's "consistency conditions" (Table 1; e.g. ``K_11 = -K_12 = k5``
    for a spring that is the only element between DOFs 1 and 2) are exactly
    the statement that ``K`` lies in the span of the group submatrices: the
    stiffness of springs, bars and beams whose properties are the groups'
    values. Methods that adjust coefficients one by one (Kabe) or add a dense
    change (Baruch, Berman-Nagy) leave that span; the submatrix method does not.

    Parameters
    ----------
    model : ParameterizedModel
    stiffness : (n, n) array_like or sparse matrix
        Symmetric, of the model's size.

    Returns
    -------
    Consistency

    Raises
    ------
    ModelError
        If ``stiffness`` is not a finite symmetric matrix of the model's size.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> check = cu.consistency(problem.model, problem.exact_model.stiffness())
    >>> check.consistent, check.theta.round(6).tolist()
    (True, [1000.0, 10.0, 900.0, 100.0, 1.5, 2.0])
    """
    model = require_model(model)
    matrix = square_sparse(stiffness, "stiffness", ModelError, size=model.n_dof)
    target = sp.csr_array(matrix - model.fixed)
    pattern = abs(target)
    for group in model.groups:
        pattern = pattern + abs(group)
    pattern = sp.coo_array(pattern)
    rows, cols = pattern.row, pattern.col

    def entries(a: sp.csr_array) -> np.ndarray:
        return np.asarray(sp.csr_array(a)[rows, cols]).ravel()

    design = np.column_stack([entries(group) for group in model.groups])
    values = entries(target)
    theta, *_ = np.linalg.lstsq(design, values, rcond=None)
    scale = float(np.linalg.norm(matrix.data)) or 1.0
    defect = float(np.linalg.norm(design @ theta - values)) / scale
    return Consistency(theta=readonly(theta), defect=defect)
