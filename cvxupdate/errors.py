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
- :class:`DataError`: the measured shapes, eigenvalues, test DOFs and weights;
  the choices that say how the data are read and mapped to the model
  (``reduction=``, ``assembly=``, an orthogonalization kind); the noise, trial
  count, levels and seed of :func:`cvxupdate.monte_carlo`; and the options of
  the diagnosis :func:`cvxupdate.identifiability` and of the peer methods in
  :mod:`cvxupdate.methods` other than the dynamic residual (``tol=``,
  ``max_iter=``, ``derivative=``, ``n_modes=`` of sensitivity updating, ...),
  which are read with the data they shape;
- :class:`ReductionError`: a model that cannot be reduced to the test DOFs, and
  the factorization ``backend=``;
- :class:`IdentifiabilityError`: data that cannot determine every group;
- :class:`BoundsError`: bounds and ``sign=``, malformed or infeasible, or given
  to a method that cannot honour them;
- :class:`OptionError`: every other keyword option of :func:`cvxupdate.solve`,
  :func:`cvxupdate.update`, :func:`cvxupdate.monte_carlo` and the dynamic
  residual with a bad value or one that does not fit the method (``method=``,
  ``solver_options=``, ``regularization=``, ``lam=``, ``psd=``, ``iterate=``,
  ``tol=``, ``max_iter=``, ``starts=``), and a ``system`` that is not a
  :class:`~cvxupdate.LinearSystem`. Raised before any work, except where the
  option fits or not by the size of the stacked system (``lam="gcv"`` needs
  more equations than groups; ``lam="discrepancy"`` a known noise scale):
  then before the solve;
- :class:`SolverError` itself: a solver that ran and did not return a usable
  solution (a status other than optimal, a non-finite solution, an
  ill-conditioned normal-equation matrix, every Monte Carlo trial failed);
- :class:`ProblemFileError`: a problem file's structure (keys, types), and its
  ``[update]`` options, checked when the file is loaded by the same check as
  :func:`cvxupdate.update` (the message is that check's, after the file's name);
  the files it names raise the class of the stage they belong to.

When several inputs are bad, the order of the checks decides which is
reported: the options of an update (bounds and sign first) before the data and
the reduction, then what the stacked system reveals.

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
