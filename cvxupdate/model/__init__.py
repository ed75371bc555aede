"""The model: ``K(theta) = K_fixed + sum_j theta_j K_j`` with a mass matrix (Eq. 3).

Workflow:

1. build a :class:`ParameterizedModel` from matrices (your FE code's), or
2. assemble one from elements with a group label each (:func:`assemble` with
   :class:`Spring`, :class:`Bar`, :class:`Frame2D`, :class:`Frame3D`), or from a
   scikit-fem basis (:func:`from_skfem`);
3. evaluate it: :meth:`ParameterizedModel.stiffness` at any ``theta``.
"""

from ._frames import Frame2D, Frame3D
from ._parameterized import ParameterizedModel, require_model
from .elements import Bar, Deformation, Element, Spring, assemble, free_dofs, from_deformations
from .fem import from_skfem, subdomain_elements

__all__ = [
    "Bar",
    "Deformation",
    "Element",
    "Frame2D",
    "Frame3D",
    "ParameterizedModel",
    "Spring",
    "assemble",
    "elements",
    "fem",
    "free_dofs",
    "from_deformations",
    "from_skfem",
    "require_model",
    "subdomain_elements",
]
