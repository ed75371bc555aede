"""cvxupdate: stiffness matrix correction from modal test data by the submatrix method.

``K(theta) = K_fixed + sum_j theta_j K_j``; the group values ``theta`` come from
one stacked least-squares problem ``L s = r`` built from measured modes, solved
by the paper's normal equations, an orthogonal factorization, or cvxpy with
Clarabel and bounds that keep the model physically realizable.

The namespace follows the pipeline, one stage package each:
model -> modal data -> reduction -> stacked system -> result -> solvers ->
update (the entry points) -> peer methods; beside them correlation, files
(``io``) and the command line (``app``). Importing runs nothing.
"""

import sys as _sys

# errors and the version: every stage raises these
from . import errors
from ._version import __version__
from .errors import (
    BoundsError,
    CvxUpdateError,
    DataError,
    IdentifiabilityError,
    ModelError,
    OptionError,
    ProblemFileError,
    ReductionError,
    SolverError,
)

# isort: split
# numerical kernels
from ._linalg import factorization
from ._linalg.factorization import factorize

# isort: split
# 1. the model
from .model import Bar, Frame2D, Frame3D, ParameterizedModel, Spring, assemble, elements, fem

# isort: split
# 2. modal data
from .modal import ModalData, normal_modes

# isort: split
# correlation of modes and checks of models
from .correlation import (
    Consistency,
    FrequencyComparison,
    ModePairing,
    Orthogonality,
    compare_frequencies,
    consistency,
    mac,
    mass_normalize,
    modal_scale_factor,
    orthogonality,
    orthogonalize,
    pair_modes,
    strain_energy_distribution,
)

# isort: split
# the paper's problems and model generators
from . import problems

# isort: split
# 3. reduction to the test DOFs
from .reduction import Reduction, expand_dynamic, expand_guyan, expand_serep, guyan, irs, serep

# isort: split
# 4. the stacked system and what it determines
from .system import (
    CramerRao,
    Identifiability,
    LinearSystem,
    NoiseModel,
    build_system,
    check_identifiable,
    crlb,
    fisher_information,
    validation,
)

# isort: split
# 5. the result type (what every solver returns)
from .result import UpdateResult

# isort: split
# 6. solvers and their options
from .solvers import METHODS, bounds, regularization, solve, uncertainty, weights
from .solvers.bounds import resolve_bounds

# isort: split
# 7. the entry points
from .updating import MonteCarloResult, identifiability, iterated, monte_carlo, update

# isort: split
# 8. peer methods
from . import methods

# isort: split
# files in and out
from . import io
from .io import DofLabels, Problem, load_problem, read_matrix, read_modes, rebuild_model

# isort: split
# The public modules that live inside a stage package are importable by their short path too
# (``import cvxupdate.bounds``, ``from cvxupdate.factorization import factorize``): the same
# module objects, so that ``cu.bounds is sys.modules["cvxupdate.bounds"]``.
for _alias, _module in {
    "bounds": bounds,
    "elements": elements,
    "factorization": factorization,
    "fem": fem,
    "iterated": iterated,
    "regularization": regularization,
    "uncertainty": uncertainty,
    "validation": validation,
    "weights": weights,
}.items():
    _sys.modules.setdefault(f"{__name__}.{_alias}", _module)
del _alias, _module

__all__ = [
    "METHODS",
    "Bar",
    "BoundsError",
    "Consistency",
    "CramerRao",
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
    "NoiseModel",
    "OptionError",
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
    "crlb",
    "elements",
    "errors",
    "expand_dynamic",
    "expand_guyan",
    "expand_serep",
    "factorization",
    "factorize",
    "fisher_information",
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
