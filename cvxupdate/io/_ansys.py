"""ANSYS MAPDL: the ``.full`` file (K, M) and the ``.emat`` file (element matrices), without ANSYS.

Through ansys-mapdl-reader and mapdl-archive (``pip install 'cvxupdate[ansys]'``;
they pull in vtk, about 570 MB, so the extra is in no other).

- :func:`read_ansys_full`: the assembled stiffness and mass of a ``.full`` file
  (``WRFULL`` before ``SOLVE`` in a modal analysis) with the (node, component)
  of every row. The reader returns constrained DOFs as all-zero rows and
  columns (although its docstring says they are removed); they are removed here.
- :func:`read_ansys_emat`: every element's stiffness (the entry the reader calls
  ``'stress'``) and mass from a ``.emat`` file, labelled by the element's DOFs,
  for :func:`cvxupdate.io.groups_from_elements`.
- :func:`ansys_element_groups`: element -> group name from a ``.cdb`` archive
  (``CDWRITE``), by material, element type, section, real constant or component.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ModelError
from ._fe_export import FEMatrices, LabelledMatrix
from ._labels import DofLabels
from ._paths import file_path, is_file

__all__ = ["GROUP_KEYS", "ansys_element_groups", "read_ansys_emat", "read_ansys_full"]

_INSTALL = "pip install 'cvxupdate[ansys]' (ansys-mapdl-reader, mapdl-archive)"

#: What :func:`ansys_element_groups` can group elements by.
GROUP_KEYS = ("material", "type", "section", "real", "component")


def _reader(where: str) -> Any:
    try:
        from ansys.mapdl import reader
    except ImportError:
        raise ModelError(f"{where}: reading ANSYS files needs ansys-mapdl-reader; {_INSTALL}") from None
    return reader


def _open(path: Path, kind: str) -> Any:
    if not is_file(path):
        raise ModelError(f"{path}: no such file")
    reader = _reader(str(path))
    try:
        return reader.read_binary(str(path))
    except Exception as exc:  # the reader raises many types on malformed files
        raise ModelError(f"{path}: not a readable ANSYS {kind} file: {exc}") from None


def read_ansys_full(path: str | Path) -> FEMatrices:
    """Read the stiffness and mass of an ANSYS ``.full`` file, constrained DOFs removed.

    Returns
    -------
    FEMatrices
        Both triangles filled (the file holds the upper one), rows sorted by node
        and component, labelled ``(node, component)`` with components 1-6;
        ``constrained`` labels the DOFs removed.

    Raises
    ------
    ModelError
        Naming the file: the reader missing, an unreadable file, a DOF other than
        a translation or rotation, or nothing left after the constrained rows.
    """
    path = file_path(path, "the ANSYS file", ModelError)
    full = _open(path, ".full")
    try:
        dof_ref, k, m = full.load_km(as_sparse=True, sort=True)
    except Exception as exc:
        raise ModelError(f"{path}: cannot read K and M from the .full file: {exc}") from None
    k, m = _full_symmetric(sp.csr_array(k)), _full_symmetric(sp.csr_array(m))
    dof_ref = np.asarray(dof_ref, dtype=np.int64)
    free = (_row_norms(k) != 0) | (_row_norms(m) != 0)  # the reader's constrained DOFs: all-zero rows
    if not free.any():
        raise ModelError(f"{path}: every row of K and M is zero")
    components = dof_ref[:, 1] + 1
    if (components[free] > 6).any():
        bad = dof_ref[free][components[free] > 6][0]
        raise ModelError(f"{path}: node {bad[0]} has DOF {bad[1]}; only translations and rotations are read")
    index = np.flatnonzero(free)
    labels = DofLabels(dof_ref[index, 0], components[index])
    gone = np.flatnonzero(~free)
    constrained = DofLabels(dof_ref[gone, 0], np.minimum(components[gone], 6))
    k, m = sp.csr_array(k[index][:, index]), sp.csr_array(m[index][:, index])
    return FEMatrices(k, m, labels, str(path), constrained)


def read_ansys_emat(path: str | Path, *, mass: bool = False) -> dict[int, LabelledMatrix]:
    """Read every element's stiffness (or mass) matrix of an ANSYS ``.emat`` file.

    Parameters
    ----------
    path : str or Path
    mass : bool
        Read the element mass matrices instead of the stiffness.

    Returns
    -------
    dict of int to LabelledMatrix
        Element number -> its matrix, labelled by the element's (node, component).

    Raises
    ------
    ModelError
        Naming the file and element when the reader is missing, the file cannot be
        read, or an element has no such matrix.
    """
    path = file_path(path, "the ANSYS file", ModelError)
    emat = _open(path, ".emat")
    entry = "mass" if mass else "stress"  # the reader calls the element stiffness 'stress'
    try:
        with path.open("rb") as handle:  # the DOF reference numbers of the file (UX=1 ... ROTZ=6)
            from ansys.mapdl.reader.common import read_table

            handle.seek(emat.header["ptrDOF"] * 4)
            dof_numbers = np.asarray(read_table(handle), dtype=np.int64)
        numdof = int(emat.n_dof)
        nodes = np.asarray(emat.neqv, dtype=np.int64)
        elements = np.asarray(emat.eeqv, dtype=np.int64)
    except Exception as exc:
        raise ModelError(f"{path}: cannot read the .emat tables: {exc}") from None
    out: dict[int, LabelledMatrix] = {}
    for index, element in enumerate(elements.tolist()):
        try:
            dof_idx, data = emat.read_element(index, stress=not mass, mass=mass, damping=False)
        except Exception as exc:
            raise ModelError(f"{path}: element {element}: cannot read its matrices: {exc}") from None
        if entry not in data:
            raise ModelError(f"{path}: element {element} has no {'mass' if mass else 'stiffness'} matrix")
        dof_idx = np.asarray(dof_idx, dtype=np.int64)
        components = dof_numbers[dof_idx % numdof]
        if (components > 6).any():
            raise ModelError(
                f"{path}: element {element} has DOFs {sorted(set(components[components > 6]))} "
                "other than translations and rotations"
            )
        n = dof_idx.size
        values = np.asarray(data[entry], dtype=np.float64)
        if values.size == n * n:
            matrix = values.reshape(n, n)
        elif values.size == n * (n + 1) // 2:  # symmetric: the lower triangle, row by row
            matrix = np.zeros((n, n))
            matrix[np.tril_indices(n)] = values
            matrix = matrix + np.tril(matrix, -1).T
        else:
            raise ModelError(f"{path}: element {element}: {values.size} matrix entries for {n} DOFs")
        labels = DofLabels(nodes[dof_idx // numdof], components)
        out[int(element)] = LabelledMatrix(sp.csr_array(matrix), labels, f"{path} element {element}")
    return out


def ansys_element_groups(path: str | Path, by: str = "material") -> dict[int, str]:
    """Element number -> group name from an ANSYS ``.cdb`` archive (``CDWRITE``).

    Parameters
    ----------
    path : str or Path
    by : str
        ``"material"``, ``"type"``, ``"section"``, ``"real"`` (names ``"material 1"``,
        ``"type 2"``, ...) or ``"component"`` (the element component's name; an
        element in no component gets none, in two is refused).

    Raises
    ------
    ModelError
        If mapdl-archive is missing, the file cannot be read, ``by`` is unknown or
        an element is in two components.
    """
    path = file_path(path, "the ANSYS file", ModelError)
    if by not in GROUP_KEYS:
        raise ModelError(f"{path}: by={by!r}; group elements by one of {list(GROUP_KEYS)}")
    if not is_file(path):
        raise ModelError(f"{path}: no such file")
    try:
        import mapdl_archive
    except ImportError:
        raise ModelError(f"{path}: reading .cdb archives needs mapdl-archive; {_INSTALL}") from None
    try:
        archive = mapdl_archive.Archive(str(path))
        numbers = np.asarray(archive.enum, dtype=np.int64)
        if by == "component":
            components = {name: np.asarray(ids).tolist() for name, ids in archive.element_components.items()}
        else:
            attribute = {
                "material": "material_type",
                "type": "et_id",
                "section": "section",
                "real": "elem_real_constant",
            }[by]
            keys = np.asarray(getattr(archive, attribute)).reshape(-1)
    except Exception as exc:
        raise ModelError(f"{path}: not a readable .cdb archive: {exc}") from None
    if by != "component":
        return {int(e): f"{by} {int(k)}" for e, k in zip(numbers.tolist(), keys.tolist(), strict=True)}
    groups: dict[int, str] = {}
    for name, ids in components.items():
        for element in ids:
            if element in groups and groups[element] != name:
                raise ModelError(f"{path}: element {element} is in components {groups[element]!r} and {name!r}")
            groups[int(element)] = str(name)
    return groups


def _full_symmetric(matrix: sp.csr_array) -> sp.csr_array:
    """The full symmetric matrix of one triangle (the .full file's upper one); a full one is kept."""
    upper, lower = sp.triu(matrix, 1), sp.tril(matrix, -1)
    if upper.nnz and lower.nnz:
        return matrix
    return sp.csr_array(matrix + upper.T + lower.T)


def _row_norms(matrix: sp.csr_array) -> np.ndarray:
    return np.asarray(abs(matrix).sum(axis=1)).reshape(-1)
