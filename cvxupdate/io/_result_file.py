"""The result file ``result.json``: its schema and the model rebuilt from it."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._linalg._checks import flag
from ..errors import ModelError
from ..model._parameterized import ParameterizedModel
from ._matrices import read_matrix, split_key
from ._paths import file_path
from ._problem_file import load_problem
from ._text import read_text

__all__ = ["SCHEMA", "rebuild_model"]

#: The schema name written into (and required from) every JSON result.
SCHEMA = "cvxupdate-result/1"


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def rebuild_model(path: str | Path, *, verify: bool = True) -> ParameterizedModel:
    """Rebuild the updated model from a JSON result written by ``cvxupdate run``.

    Parameters
    ----------
    path : str or Path
        The JSON file; the matrix files are found relative to its folder.
    verify : bool, default True
        Check every matrix file against the SHA-256 recorded in the result.

    Returns
    -------
    ParameterizedModel
        The model's matrices with the updated ``theta`` as nominal values.

    Raises
    ------
    ModelError
        If the file is not a cvxupdate result, a matrix file is missing, or
        (``verify``) a file changed since the run.
    """
    verify = flag(verify, "verify", ModelError)  # "no" would verify: a truthy string is not a flag
    path = file_path(path, "the result file's path", ModelError)
    text = read_text(path, f"{path}: the JSON result", ModelError)
    try:
        document = json.loads(text)
    except (ValueError, RecursionError) as exc:  # malformed text; nesting too deep for the parser
        raise ModelError(f"{path}: cannot read the JSON result: {exc}") from None
    if not isinstance(document, dict) or document.get("schema") != SCHEMA:
        raise ModelError(f"{path}: not a cvxupdate result (schema {SCHEMA!r} expected)")
    folder = path.parent
    model = _get(document, "model", Mapping, path, "")
    groups = _get(model, "groups", list, path, "model")
    if not groups:
        raise ModelError(f"{path}: model.groups: empty; a result has at least one group")

    def load(entry: Any, field: str):
        if not isinstance(entry, Mapping):
            raise ModelError(f"{path}: {field}: expected an object {{file, sha256}}, got {type(entry).__name__}")
        spec = _get(entry, "file", str, path, field)
        recorded = _get(entry, "sha256", str, path, field) if verify else None
        file, _ = split_key(folder / spec)
        if verify and file.is_file() and sha256(file) != recorded:
            raise ModelError(f"{path}: {field} ({file}) changed since the run (SHA-256 differs)")
        return read_matrix(folder / spec, f"{path}: {field}")

    names, theta = [], []
    for j, group in enumerate(groups):
        where = f"model.groups[{j}]"
        if not isinstance(group, Mapping):
            raise ModelError(f"{path}: {where}: expected an object, got {type(group).__name__}")
        names.append(_get(group, "name", str, path, where))
        value = _get(group, "theta", (int, float), path, where)
        if not math.isfinite(value):
            raise ModelError(f"{path}: {where}.theta: must be a finite number, got {value!r}")
        theta.append(float(value))
    if "export" in model:  # groups built from FE runs by the problem file (differencing, element sets)
        for j, entry in enumerate([model["export"], *groups]):
            where = "model.export" if j == 0 else f"model.groups[{j - 1}]"
            if not isinstance(entry, Mapping):
                raise ModelError(f"{path}: {where}: expected an object, got {type(entry).__name__}")
            file, _ = split_key(folder / _get(entry, "file", str, path, where))
            if verify and file.is_file() and sha256(file) != _get(entry, "sha256", str, path, where):
                raise ModelError(f"{path}: {where} ({file}) changed since the run (SHA-256 differs)")
        built = load_problem(folder / _get(document, "problem", str, path, "")).model
        return built.with_nominal(theta)
    fixed = _get(model, "fixed", (Mapping, type(None)), path, "model")
    try:
        return ParameterizedModel(
            mass=load(_get(model, "mass", Mapping, path, "model"), "model.mass"),
            groups=[load(g, f"model.groups[{j}] ({g['name']!r})") for j, g in enumerate(groups)],
            nominal=theta,
            fixed=None if fixed is None else load(fixed, "model.fixed"),
            names=names,
        )
    except ModelError as exc:
        message = str(exc)
        raise ModelError(message if message.startswith(str(path)) else f"{path}: {message}") from None


def _get(table: Mapping[str, Any], key: str, kind: Any, path: Path, where: str) -> Any:
    """``table[key]``, of type ``kind``; a ModelError naming the file and the key when absent or of another type."""
    name = f"{where}.{key}" if where else key
    if key not in table:
        raise ModelError(f"{path}: {name}: missing; not a complete cvxupdate result")
    value = table[key]
    if not isinstance(value, kind) or isinstance(value, bool):
        raise ModelError(f"{path}: {name}: unexpected value {value!r:.60}")
    return value
