"""Reductions to the test DOFs (the test-analysis model, TAM) and expansions back.

Workflow:

1. a builder maps the model to the ``r`` test DOFs and returns a
   :class:`Reduction`, the transformation ``T`` of Eq. (10): :func:`guyan`
   (Eq. 7-11, the paper's), :func:`irs`, :func:`serep`;
2. :func:`resolve_reduction` turns a ``reduction=`` argument (a name,
   ``(name, options)``, a Reduction or a callable) into one;
3. :func:`expand_guyan`, :func:`expand_serep` and :func:`expand_dynamic` expand
   measured shapes to every DOF.
"""

from ._base import Reduction, ReductionSpec, identity
from ._expansion import expand_dynamic, expand_guyan, expand_serep
from ._guyan import StaticCondensation, guyan, static_condensation
from ._irs import irs
from ._lookup import REDUCTIONS, resolve_reduction, serep_modes
from ._serep import serep

__all__ = [
    "REDUCTIONS",
    "Reduction",
    "ReductionSpec",
    "StaticCondensation",
    "expand_dynamic",
    "expand_guyan",
    "expand_serep",
    "guyan",
    "identity",
    "irs",
    "resolve_reduction",
    "serep",
    "serep_modes",
    "static_condensation",
]
