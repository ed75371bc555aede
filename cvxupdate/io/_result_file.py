"""The result file ``result.json``: its schema and the model rebuilt from it."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path

from .._linalg._checks import flag
from ..errors import ModelError
from ..model._parameterized import ParameterizedModel
from ._matrices import read_matrix, split_key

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
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ModelError(f"{path}: cannot read the JSON result: {exc}") from None
    if not isinstance(document, dict) or document.get("schema") != SCHEMA:
        raise ModelError(f"{path}: not a cvxupdate result (schema {SCHEMA!r} expected)")
    folder = path.parent
    model = document["model"]

    def load(entry: Mapping[str, str], field: str):
        file, _ = split_key(folder / entry["file"])
        if verify and file.is_file() and sha256(file) != entry["sha256"]:
            raise ModelError(f"{path}: {field} ({file}) changed since the run (SHA-256 differs)")
        return read_matrix(folder / entry["file"], f"{path}: {field}")

    groups = model["groups"]
    return ParameterizedModel(
        mass=load(model["mass"], "model.mass"),
        groups=[load(g, f"model.groups[{j}] ({g['name']!r})") for j, g in enumerate(groups)],
        nominal=[float(g["theta"]) for g in groups],
        fixed=None if model["fixed"] is None else load(model["fixed"], "model.fixed"),
        names=[g["name"] for g in groups],
    )
