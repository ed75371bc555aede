"""The problem file: one TOML file that names the matrices, the modes, the groups and the method.

::

    [model]
    mass = "M.mtx"            # paths relative to the TOML file
    fixed = "K0.mtx"          # optional
    dofs = "dofs.csv"         # optional DOF labels (node, component), for UFF files and named test DOFs
    [[model.group]]
    name = "k1"
    matrix = "K1.mtx"         # also .npz, .npz#KEY, .op4#NAME
    nominal = 1500.0
    [data]
    modes = "modes.csv"       # or a .uff / .unv file (dataset 55)
    test_dofs = [1, 4, 5]     # 0-based indices, or labels "node:component"
    use_modes = [0, 1]        # optional: 0-based modes of the file to use
    [update]
    method = "cvxpy"          # any keyword of cvxupdate.update
    reduction = "guyan"       # "none" for modes at every DOF; a table {name = "...", option = ...} passes options
    bounds = [0.0, "inf"]     # each side a number, "inf"/"-inf", a list (one per group) or a table by group name
    [output]
    dir = "results"           # optional; `cvxupdate run --out` overrides
    plots = true

Every key of ``[update]`` is passed to :func:`cvxupdate.update` as a keyword, so
new options of ``update`` work here without change; unknown keys are refused.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path, PurePath, PureWindowsPath
from types import MappingProxyType
from typing import Any, Literal, overload

import numpy as np

from .._defaults import TOML_INT_MAX, TOML_INT_MIN
from .._linalg._checks import square_sparse
from ..errors import BoundsError, CvxUpdateError, DataError, ModelError, ProblemFileError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ..reduction._lookup import REDUCTIONS
from ..result import UpdateResult, canonical_method
from ..solvers.bounds import resolve_bounds
from ..updating._dynamic_condensation import DYNAMIC_REDUCTION, check_dynamic_options
from ..updating._ml import check_refine
from ..updating._options import read_update_options
from ..updating._update import UPDATE_DEFAULTS, UPDATE_KEYWORDS, UPDATE_METHODS, update
from ._labels import DofLabels, read_labels
from ._matrices import read_array, read_matrix, split_key
from ._modes import ModeFile, read_modes
from ._paths import file_path
from ._problem_export import EXPORT_MODEL_KEYS, group_name, problem_export
from ._text import read_text

__all__ = ["Problem", "load_problem", "named", "output_dir", "update_options"]

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


_TABLES = ("model", "data", "update", "output")

#: The keys of each table; [update] is checked against cvxupdate.update's keywords instead.
_TABLE_KEYS: dict[str, set[str]] = {
    "model": {"mass", "fixed", "dofs", "group", "format", "export"},
    "data": {"modes", "test_dofs", "use_modes"},
    "output": {"dir", "plots"},
}


_GROUP_KEYS = {"name", "matrix", "nominal", "format"}


@dataclass(frozen=True, eq=False)
class Problem:
    """A problem file, read and checked.

    Attributes
    ----------
    path : Path
        The TOML file.
    model : ParameterizedModel
    data : ModalData
    options : mapping
        The keywords for :func:`cvxupdate.update` from ``[update]``.
    labels : DofLabels or None
        The model's DOF labels, when ``[model] dofs`` gives them.
    modes : ModeFile
        The mode file as read, with the measured DOFs that were not used.
    files : mapping
        ``"mass"``, ``"fixed"``, ``"dofs"`` (Path or None) and ``"groups"`` (tuple of Path specs):
        the files the model was read from.
    output : mapping
        The ``[output]`` table.
    """

    path: Path
    model: ParameterizedModel
    data: ModalData
    options: Mapping[str, Any]
    labels: DofLabels | None
    modes: ModeFile
    files: Mapping[str, Any]
    output: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def update(self) -> UpdateResult:
        """Run :func:`cvxupdate.update` with the file's model, data and options.

        Raises
        ------
        CvxUpdateError
            What :func:`cvxupdate.update` raises (the checks that need the data and the
            stacked system: a reduction's options, the number of weights, ...), of the
            same class, its message after the problem file's name.
        """
        try:
            return update(self.model, self.data, **self.options)
        except CvxUpdateError as exc:
            raise named(exc, self.path) from None


def named(error: CvxUpdateError, path: Path) -> CvxUpdateError:
    """``error`` (same class) with the problem file's name before its message, unless it has it already."""
    message = str(error)
    return error if message.startswith(str(path)) else type(error)(f"{path}: {message}")


def update_options() -> tuple[str, ...]:
    """The keywords of :func:`cvxupdate.update` that ``[update]`` may hold (``UPDATE_KEYWORDS``)."""
    return UPDATE_KEYWORDS


def load_problem(path: str | Path) -> Problem:
    """Read a problem file and everything it names; check it all before any work.

    Parameters
    ----------
    path : str or Path
        The TOML file. Paths inside it are relative to its folder.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemFileError
        On TOML syntax, a missing or unknown key, or a value of the wrong type,
        naming the file and the key.
    ModelError
        On a matrix file that is missing, unreadable or of the wrong size, naming
        the file and the key.
    DataError
        On a mode file with a bad unit, a bad cell, or test DOFs that it does not
        hold or the model does not have.
    """
    path = file_path(path, "the problem file's path", ProblemFileError)
    text = read_text(path, str(path), ProblemFileError)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{path}: not valid TOML: {exc}") from None
    _integers_in_range(document, path, "")
    base = path.parent
    _known(document, set(_TABLES), path, "the top level")
    model_table = _table(document, "model", path, required=True)
    data_table = _table(document, "data", path, required=True)
    update_table = _table(document, "update", path)
    output_table = _table(document, "output", path)
    _known(
        model_table, _TABLE_KEYS["model"] | (EXPORT_MODEL_KEYS if "export" in model_table else set()), path, "[model]"
    )
    _known(data_table, _TABLE_KEYS["data"], path, "[data]")
    _known(output_table, _TABLE_KEYS["output"], path, "[output]")
    _known(update_table, set(update_options()), path, "[update] (the keywords of cvxupdate.update)")

    if "export" in model_table:  # an FE export with its DOF labels; the groups from its element sets
        model, files, export_labels = problem_export(model_table, base, path, _string)
        labels = export_labels if "dofs" not in model_table else _labels(model_table, base, path, model.n_dof)
    else:
        model, files = _model(model_table, base, path)
        labels = _labels(model_table, base, path, model.n_dof)
    files["dofs"] = None if "dofs" not in model_table else base / model_table["dofs"]
    modes = _modes(data_table, base, path, model.n_dof, labels)
    options = _options(update_table, model, path)
    _output(output_table, path)
    return Problem(
        path=path,
        model=model,
        data=modes.data,
        options=MappingProxyType(options),
        labels=labels,
        modes=modes,
        files=MappingProxyType(files),
        output=MappingProxyType(dict(output_table)),
    )


def _integers_in_range(value: Any, path: Path, where: str) -> None:
    """Refuse integers outside 64 bits, which TOML does not allow and Python's parser still returns."""
    if isinstance(value, Mapping):
        for key, item in value.items():
            name = f"[{key}]" if not where else f"{where} {key}" if where.endswith("]") else f"{where}.{key}"
            _integers_in_range(item, path, name)
    elif isinstance(value, list):
        for k, item in enumerate(value):
            _integers_in_range(item, path, f"{where}[{k}]")
    elif isinstance(value, int) and not isinstance(value, bool) and not TOML_INT_MIN <= value <= TOML_INT_MAX:
        digits = len(str(abs(value)))
        raise ProblemFileError(
            f"{path}: {where}: an integer of {digits} digits is outside the 64-bit range of TOML integers "
            f"[{TOML_INT_MIN}, {TOML_INT_MAX}]"
        )


def _known(table: Mapping[str, Any], allowed: set[str], path: Path, where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ProblemFileError(f"{path}: {where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def _table(document: Mapping[str, Any], name: str, path: Path, *, required: bool = False) -> Mapping[str, Any]:
    if name not in document:
        if required:
            raise ProblemFileError(f"{path}: missing table [{name}]")
        return {}
    value = document[name]
    if not isinstance(value, Mapping):
        raise ProblemFileError(f"{path}: [{name}] must be a table, got {type(value).__name__}")
    return value


@overload
def _string(table: Mapping[str, Any], key: str, path: Path, where: str, *, required: Literal[True] = ...) -> str: ...


@overload
def _string(table: Mapping[str, Any], key: str, path: Path, where: str, *, required: bool) -> str | None: ...


def _string(table: Mapping[str, Any], key: str, path: Path, where: str, *, required: bool = True) -> str | None:
    if key not in table:
        if required:
            raise ProblemFileError(f"{path}: {where}: missing key {key!r}")
        return None
    value = table[key]
    if not isinstance(value, str) or not value:
        raise ProblemFileError(f"{path}: {where} {key}: must be a file name (a string), got {value!r}")
    return value


def _model(table: Mapping[str, Any], base: Path, path: Path) -> tuple[ParameterizedModel, dict[str, Any]]:
    mass_file = _string(table, "mass", path, "[model]")
    fixed_file = _string(table, "fixed", path, "[model]", required=False)
    groups = table.get("group")
    if groups is None:
        raise ProblemFileError(f"{path}: [model]: missing [[model.group]] (one table per group: name, matrix, nominal)")
    if not isinstance(groups, list) or not groups or not all(isinstance(g, Mapping) for g in groups):
        raise ProblemFileError(f"{path}: [model] group: write one [[model.group]] table per group")
    fmt = _string(table, "format", path, "[model]", required=False)
    mass = _matrix(base, mass_file, f"{path}: [model] mass", None, fmt)
    n = mass.shape[0]
    fixed = None if fixed_file is None else _matrix(base, fixed_file, f"{path}: [model] fixed", n, fmt)
    names: list[str] = []
    matrices, nominal, specs = [], [], []
    for number, group in enumerate(groups, start=1):
        where = f"[[model.group]] {number}"
        _known(group, _GROUP_KEYS, path, where)
        name, where = group_name(group, names, path, where)
        matrix_file = _string(group, "matrix", path, where)
        value = group.get("nominal")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ProblemFileError(f"{path}: {where} nominal: must be a finite number, got {value!r}")
        group_format = _string(group, "format", path, where, required=False) or fmt
        matrices.append(_matrix(base, matrix_file, f"{path}: {where} matrix", n, group_format))
        names.append(name)
        nominal.append(float(value))
        specs.append(base / matrix_file)
    try:
        model = ParameterizedModel(mass, matrices, nominal, fixed=fixed, names=names)
    except ModelError as exc:
        raise ModelError(f"{path}: [model]: {exc}") from None
    files = {
        "mass": base / mass_file,
        "fixed": None if fixed_file is None else base / fixed_file,
        "groups": tuple(specs),
    }
    return model, files


def _matrix(base: Path, spec: str, field: str, n: int | None, fmt: str | None = None) -> Any:
    """Read a matrix file and check it (square, ``n x n``, real, finite, symmetric), naming the key and file."""
    return square_sparse(read_matrix(base / spec, field, format=fmt), f"{field} ({spec})", ModelError, size=n)


def _labels(table: Mapping[str, Any], base: Path, path: Path, n_dof: int) -> DofLabels | None:
    spec = _string(table, "dofs", path, "[model]", required=False)
    if spec is None:
        return None
    where = f"{path}: [model] dofs ({spec})"
    file, key = split_key(base / spec)
    if file.suffix.lower() == ".npz":
        array = np.asarray(read_array(file, key, where))
        if array.ndim != 2 or array.shape != (n_dof, 2) or array.dtype.kind not in "iu":
            raise ModelError(f"{where}: expected an integer (n_dof, 2) = ({n_dof}, 2) array of node, component")
        try:
            return DofLabels(array[:, 0], array[:, 1])
        except ModelError as exc:
            raise ModelError(f"{where}: {exc}") from None
    if key is not None:
        raise ModelError(f"{where}: '#{key}' selects an array of an .npz file; a CSV labels file has no keys")
    try:
        return read_labels(file, n_dof)
    except ModelError as exc:
        raise ModelError(f"{path}: [model] dofs: {exc}") from None


def _modes(table: Mapping[str, Any], base: Path, path: Path, n_dof: int, labels: DofLabels | None) -> ModeFile:
    modes_file = _string(table, "modes", path, "[data]")
    test_dofs = table.get("test_dofs")
    if test_dofs is not None and (not isinstance(test_dofs, list) or not test_dofs):
        raise ProblemFileError(f"{path}: [data] test_dofs: must be a non-empty list, got {test_dofs!r}")
    if test_dofs is not None and any(isinstance(d, (bool, float)) for d in test_dofs):
        raise ProblemFileError(f"{path}: [data] test_dofs: give 0-based integers or labels 'node:component'")
    try:
        mode_file = read_modes(
            base / modes_file, n_dof=n_dof, labels=labels, test_dofs=test_dofs, field=f"{path}: [data] modes"
        )
    except DataError as exc:
        message = str(exc)
        raise DataError(message if message.startswith(str(path)) else f"{path}: [data]: {message}") from None
    use = table.get("use_modes")
    if use is None:
        return mode_file
    if not isinstance(use, list) or not use or not all(isinstance(k, int) and not isinstance(k, bool) for k in use):
        raise ProblemFileError(f"{path}: [data] use_modes: must be a non-empty list of 0-based mode numbers")
    try:
        data = mode_file.data.select(use)
    except DataError as exc:
        raise DataError(f"{path}: [data] use_modes: {exc}") from None
    return ModeFile(data, mode_file.path, mode_file.measured, mode_file.unmatched, mode_file.unused)


def _options(table: Mapping[str, Any], model: ParameterizedModel, path: Path) -> dict[str, Any]:
    options = dict(table)
    if "method" in options and not isinstance(options["method"], str):
        raise ProblemFileError(f"{path}: [update] method: must be a string, got {options['method']!r}")
    if "method" in options:
        options["method"] = canonical_method(options["method"])
    if "method" in options and options["method"] not in UPDATE_METHODS:
        raise ProblemFileError(
            f"{path}: [update] method: unknown {options['method']!r}; choose one of {list(UPDATE_METHODS)}"
        )
    if "reduction" in options:
        options["reduction"] = _reduction(options["reduction"], path)
        spec = options["reduction"]
        name = spec[0] if isinstance(spec, tuple) else spec
        if name is not None and name not in REDUCTIONS and spec != DYNAMIC_REDUCTION:
            raise ProblemFileError(
                f"{path}: [update] reduction: unknown {name!r}; "
                f"choose one of {[*REDUCTIONS, 'none', DYNAMIC_REDUCTION]}"
            )
    if "bounds" in options:
        options["bounds"] = _bounds(options["bounds"], model, path)
        try:
            resolve_bounds(options["bounds"], model.nominal, model.names)
        except BoundsError as exc:
            raise ProblemFileError(f"{path}: [update] bounds: {exc}") from None
    try:  # every other option, by the one check cvxupdate.update makes, before any work
        if options.get("reduction") == DYNAMIC_REDUCTION:  # the exact path: its own option rule, then the rest
            check_dynamic_options({**UPDATE_DEFAULTS, **options}, UPDATE_DEFAULTS)
            stacked = {**UPDATE_DEFAULTS, **options, "reduction": "guyan", "bounds": None}  # bounds checked above
            read_update_options(stacked, UPDATE_DEFAULTS, model)
        else:
            read_update_options({**UPDATE_DEFAULTS, **options}, UPDATE_DEFAULTS, model)
        check_refine(options.get("refine"), options.get("noise"))  # refine = "ml", noise = {shapes = 0.01, ...}
    except CvxUpdateError as exc:
        raise ProblemFileError(f"{path}: [update] {exc}") from None
    return options


def _reduction(value: Any, path: Path) -> Any:
    """``"guyan"`` -> "guyan", ``"none"`` -> None, ``{name = "irs", ...}`` -> ("irs", {...options})."""
    if isinstance(value, str):
        return None if value.lower() == "none" else value
    if isinstance(value, Mapping) and isinstance(value.get("name"), str):
        options = {k: v for k, v in value.items() if k != "name"}
        return (value["name"], options) if options else value["name"]
    raise ProblemFileError(
        f'{path}: [update] reduction: give a name ("guyan", "none", ...) or a table with its name and '
        f'options, e.g. {{name = "irs", ...}}; got {value!r}'
    )


def _bounds(value: Any, model: ParameterizedModel, path: Path) -> tuple[Any, Any]:
    where = f"{path}: [update] bounds"
    if not isinstance(value, list) or len(value) != 2:
        raise ProblemFileError(f"{where}: must be [lower, upper], got {value!r}")
    return tuple(_side(side, model, f"{where}[{k}]", ("-inf", "inf")[k]) for k, side in enumerate(value))


def _side(value: Any, model: ParameterizedModel, where: str, free: str) -> Any:
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(model.names))
        if unknown:
            raise ProblemFileError(f"{where}: unknown group(s) {unknown}; groups are {list(model.names)}")
        return [_number(value.get(name, free), f"{where} {name}") for name in model.names]
    if isinstance(value, list):
        if len(value) != model.n_groups:
            raise ProblemFileError(f"{where}: {len(value)} values for {model.n_groups} groups")
        return [_number(v, f"{where}[{j}]") for j, v in enumerate(value)]
    return _number(value, where)


def _number(value: Any, where: str) -> float:
    if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "-inf"):
        return float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise ProblemFileError(f"{where}: must be a number, 'inf' or '-inf', got {value!r}")
    return float(value)


def output_dir(path: Path, name: str, where: str = "[output] dir") -> Path:
    """The output folder ``name`` of the problem file ``path``: a folder inside the file's folder.

    A problem file decides only where, under its own folder, results go: an absolute
    path, a drive, or a path that leads out (``..``, or a symlink pointing elsewhere)
    is refused, and so is the problem's folder itself (whose files the results
    would share names with). ``cvxupdate run --out`` writes anywhere.

    Raises
    ------
    ProblemFileError
        Naming the file and ``where``.
    """
    if PurePath(name).anchor or PureWindowsPath(name).anchor:
        raise ProblemFileError(
            f"{path}: {where}: {name!r} is an absolute path; give a folder inside the problem's folder "
            "(`cvxupdate run --out` writes anywhere)"
        )
    base = path.parent.resolve()
    target = (path.parent / name).resolve()
    if target == base or not target.is_relative_to(base):
        raise ProblemFileError(
            f"{path}: {where}: {name!r} is {'the problem' if target == base else 'outside the problem'}'s folder "
            f"{base} (it resolves to {target}); give a subfolder (`cvxupdate run --out` writes anywhere)"
        )
    return path.parent / name


def _output(table: Mapping[str, Any], path: Path) -> None:
    if "dir" in table and (not isinstance(table["dir"], str) or not table["dir"]):
        raise ProblemFileError(f"{path}: [output] dir: must be a folder name (a string), got {table['dir']!r}")
    if "dir" in table:
        output_dir(path, table["dir"])
    if "plots" in table and not isinstance(table["plots"], bool):
        raise ProblemFileError(f"{path}: [output] plots: must be true or false, got {table['plots']!r}")
