"""The stacked system ``L s = r`` (Eq. 14-20) and what it can determine.

Workflow:

1. :func:`build_system` stacks, for every measured mode and test DOF, one row
   of ``L`` and ``r`` from (model, data, reduction) into a :class:`LinearSystem`;
2. :func:`check_identifiable` (and the :class:`Identifiability` diagnosis it
   returns) says whether ``L`` determines every group (Eq. 21 and the rank of
   the column-scaled ``L``), and names the groups it does not;
3. :mod:`.validation` checks that the measured modes make sense for this model.
"""

from . import validation
from ._build import ASSEMBLIES, build_system
from ._diagnosis import check_identifiable, diagnose
from ._fisher import CramerRao, crlb, equation_error_covariance, fisher_information
from ._identifiability import Identifiability, diagnose_matrix
from ._linear_system import LinearSystem
from ._noise import NoiseModel, as_noise_model

__all__ = [
    "ASSEMBLIES",
    "CramerRao",
    "Identifiability",
    "LinearSystem",
    "NoiseModel",
    "as_noise_model",
    "build_system",
    "check_identifiable",
    "crlb",
    "diagnose",
    "diagnose_matrix",
    "equation_error_covariance",
    "fisher_information",
    "validation",
]
