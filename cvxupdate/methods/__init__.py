"""Peer updating methods, each returning a :class:`~cvxupdate.UpdateResult`.

The submatrix method itself is :func:`cvxupdate.update`; the methods here are
the ones the paper compares against and the ones commercial tools use. They
build on the system and solve stages, never on :func:`cvxupdate.update`.
:func:`dynamic_residual` is the exact incomplete-DOF path of
:func:`cvxupdate.update` (``method="dynamic-residual"``), listed here too.
"""

from ..updating import dynamic_residual
from ._baruch import baruch, berman_nagy, count_new_nonzeros
from ._kabe import kabe
from ._sensitivity import sensitivity
from ._white_maytum import white_maytum

__all__ = [
    "baruch",
    "berman_nagy",
    "count_new_nonzeros",
    "dynamic_residual",
    "kabe",
    "sensitivity",
    "white_maytum",
]
