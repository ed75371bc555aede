"""Files in: the model's matrices, DOF labels and measured modes.

- :func:`read_matrix`: Matrix Market, NumPy ``.npz`` (dense or sparse), Nastran OP4 (pyNastran).
- :class:`DofLabels`, :func:`read_labels`: node and component of every DOF.
- :func:`read_modes`: CSV and UFF dataset 55 (pyuff), mapped to model DOFs.
"""

from .labels import COMPONENTS, DofLabels, parse_label, read_labels
from .matrices import read_matrix
from .modes import UNITS, ModeFile, read_modes, write_modes_csv, write_modes_uff

__all__ = [
    "COMPONENTS",
    "UNITS",
    "DofLabels",
    "ModeFile",
    "parse_label",
    "read_labels",
    "read_matrix",
    "read_modes",
    "write_modes_csv",
    "write_modes_uff",
]
