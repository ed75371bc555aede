"""Files: the model's matrices, DOF labels, measured modes, problem files, result files.

Workflow:

1. :func:`read_matrix` reads Matrix Market, NumPy ``.npz`` (dense or sparse)
   and Nastran OP4 (pyyeti); :class:`DofLabels` and :func:`read_labels` give
   node and component of every DOF; the FE codes' exports come with their
   labels: :func:`read_calculix`, :func:`read_abaqus_matrix`, :func:`read_dmig`,
   :func:`read_ansys_full` and :func:`read_ansys_emat` (or :func:`read_export`);
   :func:`groups_from_differences`, :func:`groups_from_sets` and
   :func:`groups_from_elements` build the model's groups from them;
2. :func:`read_modes` reads CSV and UFF dataset 55 (pyuff), mapped to model DOFs;
3. :func:`load_problem` reads a TOML problem file into a :class:`Problem`;
4. :func:`rebuild_model` rebuilds the updated model from a ``result.json``.
"""

from ._abaqus import read_abaqus_matrix
from ._ansys import ansys_element_groups, read_ansys_emat, read_ansys_full
from ._calculix import read_calculix
from ._fe_export import FEMatrices, LabelledMatrix
from ._fe_groups import FEModel, groups_from_differences, groups_from_elements, groups_from_sets
from ._fe_read import EXPORT_FORMATS, read_export
from ._labels import COMPONENTS, DofLabels, parse_label, read_labels
from ._matrices import read_matrix
from ._modes import UNITS, ModeFile, read_modes, write_modes_csv, write_modes_uff
from ._nastran import read_dmig
from ._problem_file import Problem, load_problem, update_options
from ._result_file import SCHEMA, rebuild_model

__all__ = [
    "COMPONENTS",
    "EXPORT_FORMATS",
    "SCHEMA",
    "UNITS",
    "DofLabels",
    "FEMatrices",
    "FEModel",
    "LabelledMatrix",
    "ModeFile",
    "Problem",
    "ansys_element_groups",
    "groups_from_differences",
    "groups_from_elements",
    "groups_from_sets",
    "load_problem",
    "parse_label",
    "read_abaqus_matrix",
    "read_ansys_emat",
    "read_ansys_full",
    "read_calculix",
    "read_dmig",
    "read_export",
    "read_labels",
    "read_matrix",
    "read_modes",
    "rebuild_model",
    "update_options",
    "write_modes_csv",
    "write_modes_uff",
]
