"""Peer updating methods, each returning a :class:`~cvxupdate.UpdateResult`.

The submatrix method itself is :func:`cvxupdate.update`; the methods here are
the ones the paper compares against and the ones commercial tools use. They
build on the system and solver stages, never on :func:`cvxupdate.update`.

Workflow (each takes the model and the measured data):

1. :func:`white_maytum`: first-order eigenvalue sensitivities, one solve;
2. :func:`kabe`: the stiffness closest to the analytical one that keeps its
   sparsity and reproduces the modes (modes at every DOF);
3. :func:`baruch` and :func:`berman_nagy`: the closed-form minimum-change
   corrections (modes at every DOF);
4. :func:`sensitivity`: Levenberg-Marquardt on eigenvalue and shape residuals,
   a local iterative method;
5. :func:`dynamic_residual`: the exact incomplete-DOF path of
   :func:`cvxupdate.update` (``method="dynamic-residual"``), listed here too;
6. :func:`count_new_nonzeros` tells how far a matrix-correcting method moved
   off the model's connectivity.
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
