"""cvxupdate: stiffness matrix correction from modal test data by the submatrix method.

``K(theta) = K_fixed + sum_j theta_j K_j``; the group values ``theta`` come from
one stacked least-squares problem ``L s = r`` built from measured modes, solved
by the paper's normal equations, an orthogonal factorization, or cvxpy with
Clarabel and bounds that keep the model physically realizable.
"""

from . import elements, errors, problems
from .bounds import resolve_bounds
from .elements import Bar, Spring, assemble
from .errors import (
    BoundsError,
    CvxUpdateError,
    DataError,
    IdentifiabilityError,
    ModelError,
    ReductionError,
    SolverError,
)
from .modal import ModalData, normal_modes
from .model import ParameterizedModel
from .reduction import Reduction, guyan
from .result import UpdateResult
from .solvers import METHODS, solve
from .system import LinearSystem, build_system, check_identifiable
from .update import update

# correlation and peer methods (issue 3)
# isort: split
from . import methods
from .consistency import Consistency, consistency
from .correlation import (
    FrequencyComparison,
    ModePairing,
    Orthogonality,
    compare_frequencies,
    mac,
    mass_normalize,
    modal_scale_factor,
    orthogonality,
    orthogonalize,
    pair_modes,
)
from .energy import strain_energy_distribution

# reductions, expansions, identifiability (issue 4)
# isort: split
from . import iterated
from .expansion import expand_dynamic, expand_guyan, expand_serep
from .identifiability import Identifiability, identifiability
from .irs import irs
from .serep import serep

# convex variants and uncertainty (issue 5)
# isort: split
from . import bounds, regularization, uncertainty, weights
from .monte_carlo import MonteCarloResult, monte_carlo

# large models (issue 6)
# isort: split
from . import factorization
from .factorization import factorize

# files and problem files (issue 7)
# isort: split
from . import io
from .errors import ProblemFileError
from .frames import Frame2D, Frame3D
from .io import DofLabels, read_matrix, read_modes
from .problem_file import Problem, load_problem
from .reporting import rebuild_model

# input checks and plausibility of measured modes (issue 8)
# isort: split
from . import validation

__version__ = "0.1.0"

__all__ = [
    "METHODS",
    "Bar",
    "BoundsError",
    "Consistency",
    "CvxUpdateError",
    "DataError",
    "DofLabels",
    "Frame2D",
    "Frame3D",
    "FrequencyComparison",
    "Identifiability",
    "IdentifiabilityError",
    "LinearSystem",
    "ModalData",
    "ModePairing",
    "ModelError",
    "MonteCarloResult",
    "Orthogonality",
    "ParameterizedModel",
    "Problem",
    "ProblemFileError",
    "Reduction",
    "ReductionError",
    "SolverError",
    "Spring",
    "UpdateResult",
    "__version__",
    "assemble",
    "bounds",
    "build_system",
    "check_identifiable",
    "compare_frequencies",
    "consistency",
    "elements",
    "errors",
    "expand_dynamic",
    "expand_guyan",
    "expand_serep",
    "factorization",
    "factorize",
    "guyan",
    "identifiability",
    "io",
    "irs",
    "iterated",
    "load_problem",
    "mac",
    "mass_normalize",
    "methods",
    "modal_scale_factor",
    "monte_carlo",
    "normal_modes",
    "orthogonality",
    "orthogonalize",
    "pair_modes",
    "problems",
    "read_matrix",
    "read_modes",
    "rebuild_model",
    "regularization",
    "resolve_bounds",
    "serep",
    "solve",
    "strain_energy_distribution",
    "uncertainty",
    "update",
    "validation",
    "weights",
]
