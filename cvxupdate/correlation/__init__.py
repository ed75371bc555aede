"""Correlation of measured and analytical modes, and checks of an updated model.

Workflow:

1. :func:`mac` and :func:`pair_modes` tell which measured mode is which model mode;
2. :func:`orthogonality` checks the measured shapes against the mass matrix,
   :func:`orthogonalize` and :func:`mass_normalize` fix them up;
3. :func:`compare_frequencies`, :func:`strain_energy_distribution` and
   :func:`consistency` judge a model before and after the update.
"""

from ._consistency import Consistency, consistency
from ._energy import group_modal_stiffness, strain_energy_distribution
from ._frequencies import FrequencyComparison, compare_frequencies
from ._mac import mac, modal_scale_factor
from ._orthogonality import Orthogonality, mass_normalize, orthogonality, orthogonalize
from ._pairing import ModePairing, pair_modes

__all__ = [
    "Consistency",
    "FrequencyComparison",
    "ModePairing",
    "Orthogonality",
    "compare_frequencies",
    "consistency",
    "group_modal_stiffness",
    "mac",
    "mass_normalize",
    "modal_scale_factor",
    "orthogonality",
    "orthogonalize",
    "pair_modes",
    "strain_energy_distribution",
]
