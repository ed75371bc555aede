"""Read measured modes from CSV or UFF/UNV (dataset 55) files.

CSV
    The first row is the unit and one value per mode: ``frequency_hz``,
    ``frequency_rad_s`` or ``eigenvalue_rad2_s2`` (``omega**2``). Each following
    row is one measured DOF: either ``m`` values, in the order of the test
    DOFs, or a DOF (a 0-based index or a label ``node:component``) and ``m`` values.
UFF / UNV
    Dataset 55 (data at nodes), real normal modes (analysis type 2), one
    dataset per mode, read through pyuff (``pip install cvxupdate[io]``).
    Node and direction (1-3 translations, 4-6 rotations) are mapped to model
    DOFs through the model's :class:`~cvxupdate.io.DofLabels`.

Either way the result is a :class:`ModeFile`: the :class:`~cvxupdate.ModalData`
at the model DOFs, and which measured DOFs have no model DOF (``unmatched``).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._linalg._checks import integer_scalar, integer_vector
from ..errors import DataError
from ..modal._modal_data import ModalData
from ._atomic import replacing, write_atomic
from ._labels import DofLabels, parse_label
from ._paths import file_path, is_file
from ._text import read_text

__all__ = ["UNITS", "ModeFile", "read_modes", "write_modes_csv", "write_modes_uff"]

#: CSV unit cells and the map from their values to eigenvalues in (rad/s)^2.
UNITS = {
    "frequency_hz": lambda f: (2.0 * np.pi * f) ** 2,
    "frequency_rad_s": lambda w: w**2,
    "eigenvalue_rad2_s2": lambda e: e,
}


@dataclass(frozen=True, eq=False)
class ModeFile:
    """Measured modes mapped to model DOFs.

    Attributes
    ----------
    data : ModalData
        Shapes at the model DOFs ``data.dofs`` (in the order of the test DOFs
        when they were given, else of the file) and eigenvalues.
    path : Path
        The file read.
    measured : tuple of str
        Every measured DOF in the file, as a label ``node:component`` or an index.
    unmatched : tuple of str
        Measured DOFs that no model DOF carries (not used). In UFF files, which
        write every direction of a node, directions that are zero in every mode
        are not listed.
    unused : tuple of str
        Measured DOFs of the model that are not used: not among the test DOFs,
        or (UFF files read without test DOFs) zero in every mode, as UFF writes
        directions that were not measured.
    """

    data: ModalData
    path: Path
    measured: tuple[str, ...]
    unmatched: tuple[str, ...] = ()
    unused: tuple[str, ...] = ()


def read_modes(
    path: str | Path,
    *,
    n_dof: int,
    labels: DofLabels | None = None,
    test_dofs: Sequence[Any] | None = None,
    field: str = "modes",
) -> ModeFile:
    """Read measured modes from ``.csv``, ``.uff`` or ``.unv`` and map them to model DOFs.

    Parameters
    ----------
    path : str or Path
    n_dof : int
        Number of model DOFs.
    labels : DofLabels, optional
        The model's DOF labels; needed for UFF files and for labels in CSV files
        or in ``test_dofs``.
    test_dofs : sequence, optional
        0-based DOF indices or labels. Selects and orders the measured DOFs;
        when omitted, every measured DOF that the model has is used.
    field : str
        How the caller names the file in error messages.

    Returns
    -------
    ModeFile

    Raises
    ------
    DataError
        Naming the file and the row, column or DOF: a missing file, a bad unit,
        a non-numeric cell, rows of unequal length, a test DOF that was not
        measured or a label the model does not have, UFF files without normal
        modes or with complex modes.
    """
    path = file_path(path, f"{field}: path", DataError)
    n_dof = integer_scalar(n_dof, f"{field}: n_dof", DataError, low=1)
    where = f"{field} ({path})"
    if not is_file(path):
        raise DataError(f"{where}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        keys, shapes, eigenvalues = _read_csv(path, where)
    elif suffix in (".uff", ".unv"):
        keys, shapes, eigenvalues = _read_uff(path, where)
    else:
        raise DataError(f"{where}: unknown mode file format {suffix!r}; use .csv, .uff or .unv")
    wanted = None if test_dofs is None else _test_dofs(test_dofs, n_dof, labels, f"{where}: test_dofs")
    return _match(path, where, keys, shapes, eigenvalues, wanted, n_dof, labels, drop_zero=suffix != ".csv")


# A measured row is keyed by a model DOF index (int), a label (node, component) or
# its position (None: the CSV had no DOF column and the rows follow test_dofs).
Key = int | tuple[int, int] | None


def _test_dofs(values: Sequence[Any], n_dof: int, labels: DofLabels | None, where: str) -> np.ndarray:
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or not values:
        raise DataError(f"{where} must be a non-empty list of 0-based DOF indices or labels 'node:component'")
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
        dofs = integer_vector(values, where, DataError, what="0-based DOF indices")
        outside = dofs[(dofs < 0) | (dofs >= n_dof)]
        if outside.size:
            raise DataError(f"{where}: DOFs {outside.tolist()} are out of range for {n_dof} model DOFs (0-based)")
    else:
        if labels is None:
            raise DataError(f"{where} names DOF labels, but the model has none; give [model] dofs (a labels file)")
        dofs = labels.index(values, where)
    unique, counts = np.unique(dofs, return_counts=True)
    if np.any(counts > 1):
        raise DataError(f"{where}: DOFs {unique[counts > 1].tolist()} are repeated")
    return dofs


def _name(key: Key, row: int) -> str:
    if key is None:
        return f"row {row}"
    return str(key) if isinstance(key, int) else f"{key[0]}:{key[1]}"


def _match(path, where, keys, shapes, eigenvalues, wanted, n_dof, labels, *, drop_zero: bool) -> ModeFile:
    measured = tuple(_name(key, i) for i, key in enumerate(keys))
    if keys and keys[0] is None:  # rows follow test_dofs, or every DOF
        if wanted is None:
            if len(keys) != n_dof:
                raise DataError(
                    f"{where}: {len(keys)} rows without DOF names, but the model has {n_dof} DOFs; "
                    "give test_dofs (one per row) or a DOF in the first column"
                )
            wanted = np.arange(n_dof)
        if len(keys) != wanted.size:
            raise DataError(f"{where}: {len(keys)} measured rows but {wanted.size} test_dofs; give one per row")
        data = ModalData(shapes, eigenvalues, wanted)
        return ModeFile(data, path, measured)
    dofs: list[int | None] = []
    unmatched: list[str] = []
    for key, name in zip(keys, measured, strict=True):
        if isinstance(key, tuple):
            dof = None if labels is None else labels.find(*key)
        else:
            dof = key if 0 <= key < n_dof else None
        if dof is None and (shapes[len(dofs)].any() or not drop_zero):
            unmatched.append(name)
        dofs.append(dof)
    if labels is None and any(isinstance(key, tuple) for key in keys):
        raise DataError(
            f"{where} names DOFs by node and direction, but the model has no DOF labels; "
            "give [model] dofs (a labels file, or an .npz array)"
        )
    position = {dof: i for i, dof in enumerate(dofs) if dof is not None}
    if len(position) != sum(dof is not None for dof in dofs):
        raise DataError(f"{where}: a model DOF is measured twice")
    if wanted is None:
        rows = [i for i, dof in enumerate(dofs) if dof is not None and (shapes[i].any() or not drop_zero)]
        if not rows:
            raise DataError(f"{where}: no measured DOF is a model DOF (measured: {list(measured[:10])})")
        chosen = np.array([dofs[i] for i in rows], dtype=np.int64)
    else:
        missing = [int(d) for d in wanted if int(d) not in position]
        if missing:
            names = [labels.name(d) if labels is not None else str(d) for d in missing]
            raise DataError(f"{where}: test DOFs {names} were not measured in the file")
        rows = [position[int(d)] for d in wanted]
        chosen = wanted
    used = set(rows)
    unused = tuple(measured[i] for i, dof in enumerate(dofs) if dof is not None and i not in used)
    data = ModalData(shapes[rows], eigenvalues, chosen)
    return ModeFile(data, path, measured, tuple(unmatched), unused)


def _read_csv(path: Path, where: str):
    text = read_text(path, where, DataError)
    try:
        rows = [[cell.strip() for cell in row] for row in csv.reader(io.StringIO(text, newline=""))]
    except csv.Error as exc:  # a NUL byte, a cell beyond csv's field size limit
        raise DataError(f"{where}: not a readable CSV file: {exc}") from None
    rows = [row for row in rows if any(row)]
    if len(rows) < 2:
        raise DataError(f"{where}: needs a first row (unit, one frequency per mode) and one row per measured DOF")
    head = rows[0]
    unit = head[0].lower()
    if unit not in UNITS:
        raise DataError(f"{where}: row 1, column 1: unknown unit {head[0]!r}; use one of {list(UNITS)}")
    m = len(head) - 1
    if m == 0:
        raise DataError(f"{where}: row 1 has no frequencies after {head[0]!r}")
    values = _numbers(head[1:], where, 1, 2)
    bad = np.flatnonzero(values <= 0)
    if bad.size:
        raise DataError(f"{where}: row 1, column {bad[0] + 2}: {head[0]} must be positive, got {head[bad[0] + 1]!r}")
    keys: list[Key] = []
    shapes = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) == m:
            key: Key = None
            cells = row
        elif len(row) == m + 1:
            key = _row_key(row[0], where, number)
            cells = row[1:]
        else:
            raise DataError(f"{where}: row {number} has {len(row)} cells; expected {m} (one per mode) or a DOF and {m}")
        if keys and (key is None) != (keys[0] is None):
            raise DataError(f"{where}: row {number}: either every row starts with its DOF or none does")
        keys.append(key)
        shapes.append(_numbers(cells, where, number, 1 if key is None else 2))
    return keys, np.array(shapes), UNITS[unit](values)


def _row_key(cell: str, where: str, number: int) -> Key:
    try:
        return int(cell)
    except ValueError:
        pass
    try:
        return parse_label(cell, f"{where}: row {number}, column 1")
    except DataError:
        raise DataError(
            f"{where}: row {number}, column 1: {cell!r} is neither a 0-based DOF index nor a label node:component"
        ) from None


def _numbers(cells: list[str], where: str, row: int, first_column: int) -> np.ndarray:
    out = np.empty(len(cells))
    for i, cell in enumerate(cells):
        try:
            out[i] = float(cell)
        except ValueError:
            raise DataError(f"{where}: row {row}, column {first_column + i}: {cell!r} is not a number") from None
        if not np.isfinite(out[i]):
            raise DataError(f"{where}: row {row}, column {first_column + i}: {cell!r} is not finite")
    return out


def _pyuff():
    try:
        import pyuff
    except ImportError:
        raise DataError("reading and writing UFF files needs pyuff; pip install 'cvxupdate[io]'") from None
    return pyuff


def _delimiters(path: Path, where: str) -> int:
    """The number of ``    -1`` lines, which open and close every UFF dataset (pyuff's own rule:
    the tag, then the line's end or blanks to column 80); pyuff pairs them and drops an unpaired last one."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DataError(f"{where}: cannot read: {exc.strerror or exc}") from None
    return sum(1 for line in raw.splitlines() if line.rstrip(b" ").endswith(b"    -1") and len(line) <= 80)


def _read_uff(path: Path, where: str):
    pyuff = _pyuff()
    delimiters = _delimiters(path, where)
    if delimiters % 2:
        raise DataError(
            f"{where}: the file ends inside a dataset ({delimiters} '    -1' delimiters; each dataset opens and "
            "closes with one): it is truncated, so its last mode would be lost"
        )
    try:
        uff = pyuff.UFF(str(path))
        # pyuff 2.8 names it read_datasets (read_sets warns, and goes in 3.0); pyuff < 2.8 has only read_sets.
        sets = uff.read_datasets() if hasattr(uff, "read_datasets") else uff.read_sets()
    except Exception as exc:  # pyuff raises many types on malformed files
        raise DataError(f"{where}: not a readable UFF file: {exc}") from None
    if isinstance(sets, dict):
        sets = [sets]
    modes = [s for s in sets if s.get("type") == 55]
    if not modes:
        types = sorted({int(s.get("type", -1)) for s in sets})
        raise DataError(
            f"{where}: no dataset 55 (mode shapes at nodes); the file holds datasets {types}. "
            "Dataset 58 holds measured functions (FRFs): identify the modes first and export them as dataset 55"
        )
    complex_modes = [s.get("mode_n") for s in modes if s.get("analysis_type") != 2]
    if complex_modes:
        raise DataError(
            f"{where}: dataset 55 mode(s) {complex_modes} are not real normal modes (analysis type 2); "
            "complex modes are not supported: convert them to real modes first"
        )
    nodes = np.asarray(modes[0]["node_nums"], dtype=np.int64)
    per_node = int(modes[0].get("n_data_per_node", 3))
    columns = []
    frequencies = []
    for k, mode in enumerate(modes):
        if not np.array_equal(np.asarray(mode["node_nums"], dtype=np.int64), nodes):
            raise DataError(f"{where}: mode {k + 1} is measured at other nodes than mode 1")
        values = [_real(mode.get(f"r{c}", np.zeros(nodes.size)), where, k) for c in range(1, per_node + 1)]
        columns.append(np.stack(values, axis=1).reshape(-1))  # node-major: node 1 x, y, z, node 2 ...
        frequencies.append(float(mode["freq"]))
    keys: list[Key] = [(int(n), c) for n in nodes for c in range(1, per_node + 1)]
    frequencies_hz = np.array(frequencies)
    bad = np.flatnonzero(~(frequencies_hz > 0))
    if bad.size:
        raise DataError(f"{where}: mode {bad[0] + 1} has frequency {frequencies_hz[bad[0]]} Hz; must be positive")
    return keys, np.stack(columns, axis=1), UNITS["frequency_hz"](frequencies_hz)


def _real(values: Any, where: str, k: int) -> np.ndarray:
    """A dataset's values as float64; complex values (data type 5) only when every imaginary part is 0."""
    array = np.asarray(values)
    if np.iscomplexobj(array):
        if np.any(array.imag != 0):
            raise DataError(
                f"{where}: mode {k + 1} is declared a real normal mode (analysis type 2) but holds complex "
                "values (data type 5) with non-zero imaginary parts; convert them to real modes first"
            )
        array = array.real
    return np.asarray(array, dtype=np.float64)


def write_modes_csv(path: str | Path, data: ModalData, labels: DofLabels | None = None) -> Path:
    """Write modes as the CSV :func:`read_modes` reads: frequencies in Hz, one row per DOF.

    The first column holds each row's DOF: its label when ``labels`` are given,
    else its 0-based index.
    """
    path = Path(path)
    dofs = data.model_dofs(data.n_rows) if data.dofs is None else data.dofs
    text = io.StringIO(newline="")
    writer = csv.writer(text)
    writer.writerow(["frequency_hz", *(repr(float(f)) for f in data.frequencies_hz)])
    for dof, row in zip(dofs, data.shapes, strict=True):
        name = labels.name(int(dof)) if labels is not None else str(int(dof))
        writer.writerow([name, *(repr(float(v)) for v in row)])
    return write_atomic(path, text.getvalue())


def write_modes_uff(path: str | Path, data: ModalData, labels: DofLabels, *, title: str = "cvxupdate") -> Path:
    """Write modes as UFF dataset 55 (one dataset per mode, frequencies in Hz) through pyuff.

    Every node of the measured DOFs gets three translations (or six values when
    a rotation is measured); components that were not measured are written as 0.
    UFF dataset 55 is ASCII with six significant digits.

    Raises
    ------
    DataError
        If the data have no DOFs or a DOF has no label.
    """
    pyuff = _pyuff()
    path = Path(path)
    dofs = np.arange(data.n_rows) if data.dofs is None else data.dofs
    if dofs.max() >= len(labels):
        raise DataError(f"dofs {dofs[dofs >= len(labels)].tolist()} have no label ({len(labels)} labels)")
    nodes = np.unique(labels.nodes[dofs])
    per_node = 6 if labels.components[dofs].max() > 3 else 3
    row_of = {int(n): i for i, n in enumerate(nodes)}
    with replacing(path) as partial:  # a new, empty file: pyuff adds the datasets to it
        writer = pyuff.UFF(str(partial))
        for k in range(data.n_modes):
            values = np.zeros((nodes.size, per_node))
            for dof, value in zip(dofs, data.shapes[:, k], strict=True):
                values[row_of[int(labels.nodes[dof])], labels.components[dof] - 1] = value
            responses = {f"r{c + 1}": values[:, c] for c in range(per_node)}
            dataset = pyuff.prepare_55(
                model_type=1,
                id1=title,
                id2="NONE",
                id3="NONE",
                id4="NONE",
                id5="NONE",
                analysis_type=2,
                data_ch=2,
                spec_data_type=8,
                data_type=2,
                n_data_per_node=per_node,
                node_nums=nodes,
                load_case=1,
                mode_n=k + 1,
                modal_m=0.0,
                freq=float(data.frequencies_hz[k]),
                modal_damp_vis=0.0,
                modal_damp_his=0.0,
                **responses,
            )
            if hasattr(writer, "write_datasets"):  # pyuff >= 2.8 (write_sets warns there, and goes in 3.0)
                writer.write_datasets(dataset, mode="add")
            else:
                writer.write_sets(dataset, mode="add")
    return path
