"""The scikit-fem adapter (a documented import path; the code is in :mod:`cvxupdate.model`)."""

from .model import from_skfem, subdomain_elements

__all__ = ["from_skfem", "subdomain_elements"]
