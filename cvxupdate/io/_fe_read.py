"""One entry point for the FE exports: :func:`read_export`, by suffix or by ``format=``.

Also the dispatch of :func:`cvxupdate.io.read_matrix` to them: a ``.mtx`` file is
Matrix Market when it starts with the ``%%MatrixMarket`` banner and an Abaqus
matrix otherwise; ``format=`` says which when the suffix does not.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._linalg._checks import describe, is_choice
from ..errors import ModelError
from ._abaqus import read_abaqus_matrix
from ._ansys import read_ansys_full
from ._calculix import read_calculix
from ._fe_export import FEMatrices, LabelledMatrix
from ._nastran import read_dmig
from ._paths import file_path, is_file

__all__ = ["EXPORT_FORMATS", "MATRIX_FORMATS", "fe_format", "read_export", "read_export_matrix"]

#: The FE export formats and the suffixes that imply them (``.mtx``: when it lacks the Matrix Market banner).
EXPORT_FORMATS = {
    "abaqus": (".mtx",),
    "calculix": (".sti", ".mas", ".dof"),
    "nastran-dmig": (".pch",),
    "ansys-full": (".full",),
}

#: The unlabelled matrix formats of :func:`cvxupdate.io.read_matrix`.
MATRIX_FORMATS = ("matrix-market", "npz", "op4")

_BANNER = b"%%matrixmarket"


def fe_format(path: Path, format: str | None, where: str) -> str | None:
    """The FE export format of ``path`` (given, by suffix, or by sniffing a ``.mtx``), or None for the others."""
    if format is not None:
        if not is_choice(format, (*MATRIX_FORMATS, *EXPORT_FORMATS)):
            known = [*MATRIX_FORMATS, *EXPORT_FORMATS]
            raise ModelError(f"{where}: unknown format {describe(format)}; use one of {known}")
        return None if format in MATRIX_FORMATS else format
    suffix = path.suffix.lower()
    if suffix == ".mtx":
        try:
            with path.open("rb") as handle:
                head = handle.read(len(_BANNER))
        except OSError:
            return None  # reported as a missing file by the caller
        return None if head.lower() == _BANNER else "abaqus"
    found = [name for name, suffixes in EXPORT_FORMATS.items() if suffix in suffixes]
    return found[0] if found else None


def read_export(path: str | Path, format: str | None = None, *, key: str | None = None) -> LabelledMatrix | FEMatrices:
    """Read an FE export with its DOF labels: Abaqus, CalculiX, Nastran DMIG or ANSYS ``.full``.

    Parameters
    ----------
    path : str or Path
        The file. A CalculiX job is any of its ``.sti``, ``.mas``, ``.dof`` files
        (or the job name with ``format="calculix"``).
    format : str, optional
        One of :data:`EXPORT_FORMATS`; by suffix when omitted (``.mtx`` without
        the Matrix Market banner is Abaqus).
    key : str, optional
        The DMIG name in a punch file of several.

    Returns
    -------
    LabelledMatrix
        Abaqus and DMIG: one matrix per file.
    FEMatrices
        CalculiX (stiffness, and mass when ``job.mas`` exists) and ANSYS ``.full`` (both).

    Raises
    ------
    ModelError
        Naming the file when the format is unknown or the file cannot be read.
    """
    path = file_path(path, "the FE export", ModelError)
    if key is not None and (not isinstance(key, str) or not key):
        raise ModelError(f"{path}: key must be a non-empty string (a DMIG name) or None, got {describe(key)}")
    name = fe_format(path, format, str(path))
    if name is None:
        raise ModelError(
            f"{path}: not an FE export (a Matrix Market, .npz or OP4 file has no DOF labels: use read_matrix); "
            f"give format= one of {list(EXPORT_FORMATS)}"
        )
    if name == "nastran-dmig":
        return read_dmig(path, key)
    if key is not None:
        raise ModelError(f"{path}: a {name} export has no named matrices; remove '#{key}'")
    if name == "abaqus":
        return read_abaqus_matrix(path)
    if name == "ansys-full":
        return read_ansys_full(path)
    if not path.name:
        raise ModelError(f"{str(path)!r} names no CalculiX job: give run/job or its .sti, .mas or .dof file")
    job = path.with_suffix("") if path.suffix.lower() in EXPORT_FORMATS["calculix"] else path
    return read_calculix(job, mass=is_file(job.with_suffix(".mas")))


def read_export_matrix(path: Path, format: str, key: str | None, where: str, *, sniffed: bool = False) -> Any:
    """The one matrix :func:`cvxupdate.io.read_matrix` wants from an FE export.

    A CalculiX ``.mas`` file, or ``#mass`` after a CalculiX job or an ANSYS
    ``.full`` file, is the mass; otherwise the stiffness. For DMIG, ``key`` is the name.
    ``sniffed``: the format was guessed (a ``.mtx`` without the Matrix Market banner),
    so an error says that the file is neither.
    """
    try:
        if format == "nastran-dmig":
            return read_dmig(path, key).matrix
        which = "mass" if key == "mass" or (format == "calculix" and path.suffix.lower() == ".mas") else "stiffness"
        if key not in (None, "mass", "stiffness"):
            raise ModelError(f"a {format} export holds the stiffness and the mass: write '#stiffness' or '#mass'")
        export = read_export(path, format)
    except ModelError as exc:
        message = str(exc)
        if sniffed:
            raise ModelError(
                f"{where}: not a readable Matrix Market file (no %%MatrixMarket banner) nor an Abaqus matrix "
                f"file ({message.removeprefix(str(path) + ': ')}); give format= if it is one of them"
            ) from None
        raise ModelError(message if message.startswith(where) else f"{where}: {message}") from None
    if isinstance(export, LabelledMatrix):
        return export.matrix
    return export.matrix(which).matrix
