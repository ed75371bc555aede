"""Modal data: what was measured, and the model's own normal modes.

Workflow:

1. wrap the measured shapes ``(r, m)`` and eigenvalues in :class:`ModalData`
   (``from_hz`` and ``from_omega`` take frequencies), at test DOFs ``dofs``;
2. compute a model's modes with :func:`normal_modes` (the eigenproblem of
   Eq. 1), e.g. to simulate a test or to compare with one.
"""

from .._defaults import DENSE_EIGEN_LIMIT
from ._modal_data import ModalData
from ._normal_modes import lowest_modes, normal_modes

__all__ = ["DENSE_EIGEN_LIMIT", "ModalData", "lowest_modes", "normal_modes"]
