"""Peer updating methods, each returning a :class:`~cvxupdate.UpdateResult`.

The submatrix method itself is :func:`cvxupdate.update`; the methods here are
the ones the paper compares against and the ones commercial tools use.
"""

__all__: list[str] = ["dynamic_residual"]

# White and Maytum, Kabe, Baruch / Berman-Nagy, sensitivity (issue 3)

# dynamic residual (issue 4)
from .dynamic_residual import dynamic_residual
