"""Solvers of the stacked system: the paper's normal equations, QR, and cvxpy/Clarabel.

Workflow:

1. :func:`solve` takes a :class:`~cvxupdate.LinearSystem` and a method
   (:data:`METHODS`) with, on the convex path, :mod:`.bounds`, :mod:`.weights`
   and :mod:`.regularization`;
2. it returns an :class:`~cvxupdate.UpdateResult`, with the first-order
   covariance of :mod:`.uncertainty`.
"""

from . import bounds, regularization, uncertainty, weights
from ._solve import METHODS, solve, solve_parameters

__all__ = ["METHODS", "bounds", "regularization", "solve", "solve_parameters", "uncertainty", "weights"]
