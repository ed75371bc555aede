"""Read a text file for a reader: the one place where bytes become text (UTF-8, strictly).

Every reader of a text format (the problem file, CSV labels and modes, JSON
results) reads through :func:`read_text`, so a file that is not valid UTF-8 or
cannot be read raises the reader's own error class, naming the file and where
the first bad byte is, instead of a ``UnicodeDecodeError``.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import CvxUpdateError

__all__ = ["read_text"]


def read_text(path: Path, where: str, error: type[CvxUpdateError]) -> str:
    """The text of ``path``, decoded as UTF-8; ``error`` naming ``where`` when it cannot be read or decoded.

    A byte-order mark is kept (the CSV readers refuse it in the first cell, naming
    that cell). Line ends are left as they are (``csv`` and TOML handle CRLF).
    """
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(f"{where}: cannot read: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise error(
            f"{where}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line}, column {column} "
            "(save the file as UTF-8)"
        ) from None
