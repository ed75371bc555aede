"""The one check of a file argument: every reader's entry point turns its path through :func:`file_path`.

A reader given something that is not a path (a number, an array, None, a list)
raises its own package error naming the argument, instead of the ``TypeError``
of :class:`pathlib.Path`; a string with a NUL byte (which no file system
accepts) is refused the same way instead of a ``ValueError`` from ``open``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .._linalg._checks import describe
from ..errors import CvxUpdateError

__all__ = ["exists", "file_path", "is_file"]


def file_path(value: Any, name: str, error: type[CvxUpdateError]) -> Path:
    """``value`` as a :class:`~pathlib.Path` if it is a str or ``os.PathLike``; else ``error`` naming ``name``."""
    if isinstance(value, Path):
        path = value
    elif isinstance(value, (str, os.PathLike)):
        try:
            path = Path(value)
        except TypeError:  # a PathLike whose __fspath__ gives bytes or something else
            raise error(f"{name} must be a file path (str or pathlib.Path), got {describe(value)}") from None
    else:
        raise error(f"{name} must be a file path (str or pathlib.Path), got {describe(value)}")
    if "\x00" in str(path):
        raise error(f"{name} {describe(str(path))}: a file path cannot hold a NUL character")
    return path


def is_file(path: Path) -> bool:
    """``path.is_file()``, False instead of an OSError (a name too long for the file system, a denied folder)."""
    try:
        return path.is_file()
    except OSError:
        return False


def exists(path: Path) -> bool:
    """``path.exists()``, False instead of an OSError (see :func:`is_file`)."""
    try:
        return path.exists()
    except OSError:
        return False
