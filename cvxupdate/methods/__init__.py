"""Peer updating methods, each returning a :class:`~cvxupdate.UpdateResult`.

The submatrix method itself is :func:`cvxupdate.update`; the methods here are
the ones the paper compares against and the ones commercial tools use.
"""

__all__: list[str] = [
    "baruch",
    "berman_nagy",
    "count_new_nonzeros",
    "dynamic_residual",
    "kabe",
    "sensitivity",
    "white_maytum",
]

# White and Maytum, Kabe, Baruch / Berman-Nagy, sensitivity (issue 3)
from .baruch import baruch, berman_nagy, count_new_nonzeros
from .kabe import kabe
from .sensitivity import sensitivity
from .white_maytum import white_maytum

# dynamic residual (issue 4)
# isort: split
from .dynamic_residual import dynamic_residual
