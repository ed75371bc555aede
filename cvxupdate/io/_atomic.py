"""Write output files atomically: the one writer every output of cvxupdate goes through.

A file is written to a temporary file in the same folder (so that the rename
cannot cross file systems), flushed to disk, and then renamed onto its name with
:func:`os.replace`, which POSIX and Windows make atomic. A reader, or a run that
is killed, a full disk or a file-size limit, therefore sees the previous file or
the complete new one, never a torn one; on any error the temporary file is
removed and the previous file is left as it was.

A target that exists and is not a regular file or a folder (a device such as
``/dev/null`` or ``/dev/stdout``, a named pipe) is written into directly: it
holds no previous file to keep, and renaming onto it would replace the device
itself with a file (as root, in ``/dev``).

The temporary file is named ``.<name>.<random>.partial<suffix>`` (hidden; the
suffix kept so that writers which pick the format from it, such as matplotlib,
still do). A process killed with SIGKILL cannot remove it: such a file is litter
of an interrupted write, never a result.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterator, Mapping
from pathlib import Path

__all__ = ["PARTIAL", "replacing", "write_atomic", "write_together"]

#: The marker in the name of a temporary file that is not yet renamed onto its target.
PARTIAL = ".partial"


@contextlib.contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; when the block ends without error it replaces ``path``.

    Write the file to the yielded path (by name: pyuff, matplotlib, numpy). On
    leaving the block it is flushed to disk and renamed onto ``path`` in one
    step; if the block raises (or the rename fails) it is deleted and ``path`` is
    unchanged. Nest several (e.g. with :class:`contextlib.ExitStack`) to write a
    set of files first and rename them all at the end, the first entered last.
    A target that is a device or a pipe is yielded itself, and written into.
    """
    path = Path(path)
    if _is_stream(path):
        yield path  # a device or a pipe: written into, never replaced
        return
    partial = _create(path)
    try:
        yield partial
        _flush(partial)
        os.replace(partial, path)
    except BaseException:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise
    _flush_folder(path.parent)


def _is_stream(path: Path) -> bool:
    """Whether ``path`` exists and is neither a regular file nor a folder (a device, a pipe, a socket)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _create(path: Path) -> Path:
    """A new empty file ``.<name>.<random>.partial<suffix>`` beside ``path``, with the permissions
    a new file gets (mode 0o666 less the umask; ``tempfile.mkstemp`` would make it 0o600)."""
    for _ in range(100):
        partial = path.with_name(f".{path.name}.{secrets.token_hex(6)}{PARTIAL}{path.suffix}")
        try:
            os.close(os.open(partial, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        except FileExistsError:  # pragma: no cover - 48 random bits
            continue
        return partial
    raise FileExistsError(f"cannot create a temporary file beside {path}")  # pragma: no cover


def write_atomic(path: str | Path, content: str | bytes) -> Path:
    """Write ``content`` (text as UTF-8, or bytes) to ``path`` atomically (see :func:`replacing`)."""
    path = Path(path)
    data = content.encode("utf-8") if isinstance(content, str) else content
    with replacing(path) as partial:
        partial.write_bytes(data)
    return path


def write_together(contents: Mapping[Path, bytes]) -> None:
    """Write a set of files so that each is replaced only when all are complete.

    Every file is written to its temporary file and flushed to disk first; then
    they are renamed onto their names one after the other, in the order of
    ``contents`` (put the file that describes the others last), and the folders
    flushed. If any write fails, no file is replaced and every temporary file is
    removed. Between two renames (microseconds) a crash leaves some files of the
    new set and some of the old one, each complete. Targets that are devices or
    pipes are written into last, once the files are in place.
    """
    partials: dict[Path, Path] = {}
    streams = {path: data for path, data in contents.items() if _is_stream(Path(path))}
    try:
        for path, data in contents.items():
            if path in streams:
                continue
            partials[path] = _create(path)
            with partials[path].open("wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
        for path, partial in partials.items():
            os.replace(partial, path)
    except BaseException:
        for partial in partials.values():
            with contextlib.suppress(OSError):
                partial.unlink()
        raise
    for path, data in streams.items():
        with Path(path).open("wb") as handle:
            handle.write(data)
    for folder in {Path(path).parent for path in partials}:
        _flush_folder(folder)


def _flush(path: Path) -> None:
    """Make the file's bytes durable before it is renamed (else a crash of the machine could leave it empty)."""
    with path.open("rb+") as handle:
        os.fsync(handle.fileno())


def _flush_folder(folder: Path) -> None:
    """Make the rename durable (POSIX; Windows cannot open a folder and needs no such step)."""
    if os.name != "posix":  # pragma: no cover - Windows
        return
    with contextlib.suppress(OSError):
        handle = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(handle)
        finally:
            os.close(handle)
