"""The entry points: one call from (model, data) to an updated model.

Workflow:

1. :func:`update` builds the reduction, the stacked system and solves it; with
   ``iterate=True`` the reduction is rebuilt from the corrected stiffness
   (:mod:`.iterated`), with ``method="dynamic-residual"`` the unmeasured mode
   components become unknowns (:func:`dynamic_residual`);
2. :func:`identifiability` diagnoses the same inputs before any update;
3. :func:`monte_carlo` repeats the update over noisy copies of the data.
"""

from . import iterated
from ._dynamic_residual import dynamic_residual
from ._identifiability import identifiability
from ._monte_carlo import MonteCarloResult, monte_carlo
from ._update import UPDATE_METHODS, update

__all__ = [
    "UPDATE_METHODS",
    "MonteCarloResult",
    "dynamic_residual",
    "identifiability",
    "iterated",
    "monte_carlo",
    "update",
]
