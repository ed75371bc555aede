"""The exception hierarchy of cvxupdate.

Every error the package raises on bad input is a :class:`CvxUpdateError`, which
is a :class:`ValueError`, so ``except ValueError`` keeps working for callers that
do not care which stage failed. Each message names the offending input and says
what would fix it.
"""

from __future__ import annotations

__all__ = [
    "BoundsError",
    "CvxUpdateError",
    "DataError",
    "IdentifiabilityError",
    "ModelError",
    "ProblemFileError",
    "ReductionError",
    "SolverError",
]


class CvxUpdateError(ValueError):
    """Base class of every error raised by cvxupdate."""


class ModelError(CvxUpdateError):
    """The mass matrix, the fixed stiffness or a group submatrix is invalid."""


class DataError(CvxUpdateError):
    """The measured modal data are invalid or do not fit the model."""


class ProblemFileError(CvxUpdateError):
    """A problem file (TOML) is malformed: a missing or unknown key, a wrong type or value."""


class ReductionError(CvxUpdateError):
    """The model cannot be reduced to the test DOFs (e.g. a singular dependent block)."""


class IdentifiabilityError(CvxUpdateError):
    """The stacked system ``L s = r`` cannot determine every group parameter (Eq. 21)."""


class BoundsError(CvxUpdateError):
    """The bounds on the group parameters are malformed or infeasible."""


class SolverError(CvxUpdateError):
    """A solver did not return an optimal solution."""
