"""Files: the model's matrices, DOF labels, measured modes, problem files, result files.

Workflow:

1. :func:`read_matrix` reads Matrix Market, NumPy ``.npz`` (dense or sparse)
   and Nastran OP4 (pyNastran); :class:`DofLabels` and :func:`read_labels` give
   node and component of every DOF;
2. :func:`read_modes` reads CSV and UFF dataset 55 (pyuff), mapped to model DOFs;
3. :func:`load_problem` reads a TOML problem file into a :class:`Problem`;
4. :func:`rebuild_model` rebuilds the updated model from a ``result.json``.
"""

from ._labels import COMPONENTS, DofLabels, parse_label, read_labels
from ._matrices import read_matrix
from ._modes import UNITS, ModeFile, read_modes, write_modes_csv, write_modes_uff
from ._problem_file import Problem, load_problem, update_options
from ._result_file import SCHEMA, rebuild_model

__all__ = [
    "COMPONENTS",
    "SCHEMA",
    "UNITS",
    "DofLabels",
    "ModeFile",
    "Problem",
    "load_problem",
    "parse_label",
    "read_labels",
    "read_matrix",
    "read_modes",
    "rebuild_model",
    "update_options",
    "write_modes_csv",
    "write_modes_uff",
]
