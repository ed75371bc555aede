"""Element builders with a group label each (a documented import path; the code is in :mod:`cvxupdate.model`)."""

from .model import Bar, Deformation, Element, Spring, assemble, free_dofs, from_deformations

__all__ = ["Bar", "Deformation", "Element", "Spring", "assemble", "free_dofs", "from_deformations"]
