"""The ``[model]`` table of a problem file that names an FE export instead of matrix files.

::

    [model]
    export = "export/nominal.sti"   # the nominal run: stiffness, mass and DOF labels
    format = "calculix"             # optional: by suffix (a .mtx without the Matrix Market banner is Abaqus)
    [[model.group]]                 # by differencing: the run with this set's property times `scale`
    name = "chords"
    export = "export/chords.sti"
    scale = 2.0
    nominal = 4.2e8                 # the set's nominal property (theta0); 1.0 when omitted

or, with one matrix per element set at its nominal property (Abaqus ``*MATRIX
GENERATE, ELSET=``), ``matrix = "job_STIF_chords.mtx"`` in each group; the
export's stiffness is then the total, and what the sets leave is ``K_fixed``.
An export without a mass (an Abaqus ``_STIF`` file) takes ``[model] mass`` (a
labelled file: ``job_MASS1.mtx``, a DMIG, ...). With ``[model] elements =
"file.emat"``, ``archive = "model.cdb"`` and ``group_by = "material"`` (ANSYS),
each group names one group of the archive (``"material 2"``) and its nominal
value; the elements of the other groups make ``K_fixed``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..errors import ModelError, ProblemFileError
from ..model._parameterized import ParameterizedModel
from ._ansys import GROUP_KEYS, ansys_element_groups, read_ansys_emat
from ._fe_export import FEMatrices, LabelledMatrix
from ._fe_groups import groups_from_differences, groups_from_elements, groups_from_sets
from ._fe_read import read_export
from ._labels import DofLabels

__all__ = ["EXPORT_GROUP_KEYS", "EXPORT_MODEL_KEYS", "group_name", "problem_export"]

#: The keys of ``[model]`` and of each ``[[model.group]]`` when ``[model] export`` is given.
EXPORT_MODEL_KEYS = {"export", "format", "mass", "group", "dofs", "elements", "archive", "group_by"}
EXPORT_GROUP_KEYS = {"name", "export", "scale", "matrix", "nominal", "format"}


def problem_export(
    table: Mapping[str, Any], base: Path, path: Path, string: Callable[..., Any]
) -> tuple[ParameterizedModel, dict[str, Any], DofLabels]:
    """The model, its files and its DOF labels from ``[model] export`` and the groups.

    ``string(table, key, path, where, required=...)`` is the problem file's check of a
    file-name value (passed in: the problem file imports this module, not the reverse).

    Raises
    ------
    ProblemFileError
        On an unknown key, a missing or mistyped value, groups that mix ``export``
        and ``matrix``, naming the file and the key.
    ModelError
        On an export that cannot be read or does not fit (labels that differ, a
        group matrix that is not positive semidefinite), naming the file and the group.
    """
    unknown = sorted(set(table) - EXPORT_MODEL_KEYS)
    if unknown:
        raise ProblemFileError(
            f"{path}: [model] with export: unknown key(s) {unknown}; allowed: {sorted(EXPORT_MODEL_KEYS)}"
        )
    fmt = string(table, "format", path, "[model]", required=False)
    spec = string(table, "export", path, "[model]")
    nominal = _read(base, spec, fmt, path, "[model] export")
    if isinstance(nominal, LabelledMatrix):
        nominal = FEMatrices(nominal.matrix, None, nominal.labels, nominal.source)
    mass_spec = string(table, "mass", path, "[model]", required=False)
    if mass_spec is not None:
        mass = _read(base, mass_spec, fmt, path, "[model] mass")
        mass_matrix = mass.matrix("mass") if isinstance(mass, FEMatrices) else mass
        mass_aligned = mass_matrix.align(nominal.labels)
        nominal = FEMatrices(nominal.stiffness, mass_aligned, nominal.labels, nominal.source, nominal.constrained)
    if nominal.mass is None:
        raise ProblemFileError(f"{path}: [model] export ({spec}) holds no mass matrix; give [model] mass")
    groups = table.get("group")
    if not isinstance(groups, list) or not groups or not all(isinstance(g, Mapping) for g in groups):
        raise ProblemFileError(f"{path}: [model]: write one [[model.group]] table per element set")
    if "elements" in table:
        return _by_elements(table, groups, nominal, base, path, string)
    names: list[str] = []
    exports: dict[str, Any] = {}
    scales: dict[str, float] = {}
    theta0: dict[str, float] = {}
    specs: list[Path] = []
    kinds = set()
    for number, group in enumerate(groups, start=1):
        where = f"[[model.group]] {number}"
        unknown = sorted(set(group) - EXPORT_GROUP_KEYS)
        if unknown:
            raise ProblemFileError(f"{path}: {where}: unknown key(s) {unknown}; allowed: {sorted(EXPORT_GROUP_KEYS)}")
        name, where = group_name(group, names, path, where)
        kind = "export" if "export" in group else "matrix"
        kinds.add(kind)
        file = string(group, kind, path, where)
        theta0[name] = _number(group.get("nominal", 1.0), path, f"{where} nominal")
        if kind == "export":
            scales[name] = _number(group.get("scale"), path, f"{where} scale")
        elif "scale" in group:
            raise ProblemFileError(f"{path}: {where}: 'scale' goes with 'export' (a run with the set scaled)")
        group_format = string(group, "format", path, where, required=False) or fmt
        exports[name] = _read(base, file, group_format, path, f"{where} {kind}")
        names.append(name)
        specs.append(base / file)
    if len(kinds) > 1:
        raise ProblemFileError(
            f"{path}: [model]: give every group an 'export' (differencing) or every group a 'matrix' "
            "(one matrix per element set), not both"
        )
    try:
        if kinds == {"export"}:
            built = groups_from_differences(nominal, exports, scales, theta0=theta0)
        else:
            sets = {n: e if isinstance(e, LabelledMatrix) else e.matrix("stiffness") for n, e in exports.items()}
            built = groups_from_sets(
                nominal.matrix("mass"), sets, theta0, total=nominal.matrix("stiffness"), labels=nominal.labels
            )
    except ModelError as exc:
        raise ModelError(f"{path}: [model]: {exc}") from None
    if built.no_effect:
        raise ModelError(
            f"{path}: [model]: group(s) {list(built.no_effect)} do not change the stiffness "
            "(their export equals the nominal one): remove them or check the scaled property"
        )
    # "export" tells rebuild_model to rebuild the groups through this problem file (the group files are runs,
    # not K_j); the fixed stiffness is the export's remainder, not a file.
    files = {"mass": base / (mass_spec or spec), "fixed": None, "groups": tuple(specs), "export": base / spec}
    return built.model, files, built.labels


def _by_elements(
    table: Mapping[str, Any],
    groups: list[Mapping[str, Any]],
    nominal: FEMatrices,
    base: Path,
    path: Path,
    string: Callable[..., Any],
) -> tuple[ParameterizedModel, dict[str, Any], DofLabels]:
    """``[model] elements`` (an ANSYS ``.emat``) and ``archive`` (its ``.cdb``), grouped by ``group_by``.

    Each ``[[model.group]]`` names one group of the archive (``"material 2"``, a
    component's name, ...) and its nominal value; the elements of the groups not
    named make the fixed stiffness.
    """
    elements_spec = string(table, "elements", path, "[model]")
    archive_spec = string(table, "archive", path, "[model]")
    by = string(table, "group_by", path, "[model]", required=False) or "material"
    if by not in GROUP_KEYS:
        raise ProblemFileError(f"{path}: [model] group_by: {by!r}; group elements by one of {list(GROUP_KEYS)}")
    theta0: dict[str, float] = {}
    for number, group in enumerate(groups, start=1):
        where = f"[[model.group]] {number}"
        unknown = sorted(set(group) - {"name", "nominal"})
        if unknown:
            raise ProblemFileError(
                f"{path}: {where}: unknown key(s) {unknown}; with [model] elements a group has a name and a nominal"
            )
        name = group.get("name")
        if not isinstance(name, str) or not name or name in theta0:
            raise ProblemFileError(f"{path}: {where}: 'name' must be a new non-empty string, got {name!r}")
        theta0[name] = _number(group.get("nominal", 1.0), path, f"{where} ({name!r}) nominal")
    try:
        elements = read_ansys_emat(base / elements_spec)
        all_groups = ansys_element_groups(base / archive_spec, by)
    except ModelError as exc:
        raise ModelError(f"{path}: [model]: {exc}") from None
    unknown_names = sorted(set(theta0) - set(all_groups.values()))
    if unknown_names:
        raise ProblemFileError(
            f"{path}: [model] group(s) {unknown_names} are not {by} groups of {archive_spec}; "
            f"it has {sorted(set(all_groups.values()))[:20]}"
        )
    group_of = {element: name for element, name in all_groups.items() if name in theta0}
    try:
        built = groups_from_elements(
            nominal.matrix("mass"), elements, group_of, theta0, labels=nominal.labels, constrained=nominal.constrained
        )
    except ModelError as exc:
        raise ModelError(f"{path}: [model]: {exc}") from None
    if built.no_effect:
        raise ModelError(f"{path}: [model]: group(s) {list(built.no_effect)} have zero stiffness")
    spec = string(table, "export", path, "[model]")
    files = {
        "mass": base / (string(table, "mass", path, "[model]", required=False) or spec),
        "fixed": None,
        "groups": tuple(base / elements_spec for _ in built.model.names),
        "export": base / spec,
    }
    return built.model, files, built.labels


def _read(base: Path, spec: str, fmt: str | None, path: Path, where: str) -> LabelledMatrix | FEMatrices:
    file, _, key = spec.partition("#")
    try:
        return read_export(base / file, fmt, key=key or None)
    except ModelError as exc:
        raise ModelError(f"{path}: {where} ({spec}): {exc}") from None


def _number(value: Any, path: Path, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProblemFileError(f"{path}: {where}: must be a finite number, got {value!r}")
    return float(value)


def group_name(group: Mapping[str, Any], names: list[str], path: Path, where: str) -> tuple[str, str]:
    """A ``[[model.group]]``'s name (a non-empty string, not used by an earlier group) and ``where`` naming it."""
    name = group.get("name")
    if not isinstance(name, str) or not name:
        raise ProblemFileError(f"{path}: {where}: 'name' must be a non-empty string, got {name!r}")
    where = f"{where} ({name!r})"
    if name in names:
        raise ProblemFileError(f"{path}: {where}: the group name {name!r} is used twice")
    return name, where
