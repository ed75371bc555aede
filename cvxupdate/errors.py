"""The exception hierarchy of cvxupdate.

Every error the package raises on bad input is a :class:`CvxUpdateError`, which
is a :class:`ValueError`, so ``except ValueError`` keeps working for callers that
do not care which stage failed. Each message names the offending input and says
what would fix it.

Which class a bad input raises
------------------------------
The class names the stage the input belongs to, so that a caller can tell a
bad model from bad data from a solver that ran and failed:

- :class:`ModelError`: the mass matrix, the fixed stiffness, a group submatrix,
  the group names or nominal values, an element, a model file;
- :class:`DataError`: the measured shapes, eigenvalues, test DOFs and weights,
  and the choices that say how the data are read and mapped to the model
  (``reduction=``, ``assembly=``, an orthogonalization or derivative kind, the
  noise of a Monte Carlo run);
- :class:`ReductionError`: a model that cannot be reduced to the test DOFs, and
  the factorization ``backend=``;
- :class:`IdentifiabilityError`: data that cannot determine every group;
- :class:`BoundsError`: bounds and ``sign=``, malformed or infeasible;
- :class:`OptionError`: any other keyword option of a solve or an update with
  a bad value, or one that does not fit the method chosen (``method=``,
  ``solver_options=``, ``regularization=``, ``lam=``, ``psd=``, ``iterate=``,
  ``tol=``, ``max_iter=``, ``starts=``). Raised before any work;
- :class:`SolverError` itself: a solver that ran and did not return a usable
  solution (a status other than optimal, a non-finite solution, an
  ill-conditioned normal-equation matrix, every Monte Carlo trial failed);
- :class:`ProblemFileError`: a problem file's own structure (keys, types);
  what it names is checked by the stage it belongs to.

:class:`OptionError` derives from :class:`SolverError` so that code written for
0.1, which caught SolverError for both, keeps working; ``except OptionError``
tells the two apart.
"""

from __future__ import annotations

__all__ = [
    "BoundsError",
    "CvxUpdateError",
    "DataError",
    "IdentifiabilityError",
    "ModelError",
    "OptionError",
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
    """A solver ran and did not return a usable solution (see the module docstring for the rule)."""


class OptionError(SolverError):
    """A keyword option has a bad value, or does not fit the method chosen; raised before any work."""
