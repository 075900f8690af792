"""Writing a file so that readers see either the old content or the whole new one."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO


@contextmanager
def atomic_write(path: str | Path, binary: bool = False) -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success rename it over ``path``.

    The temporary file is flushed to disk before the rename, so an interrupted
    write never leaves a half-written target; on any error it is removed and
    the old target, if any, is untouched.

    Parameters
    ----------
    path : str or Path
        The file to (re)place.
    binary : bool
        Open in binary mode instead of UTF-8 text with LF line endings.
    """
    path = Path(path)
    check_writable(path)
    mode = _target_mode(path)
    try:
        handle, temporary = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=".tmp", dir=path.parent
        )
    except OSError as error:
        raise _cannot_write(path, error) from None
    try:
        os.chmod(temporary, mode)
        options = {"mode": "wb"} if binary else {"mode": "w", "encoding": "utf-8", "newline": "\n"}
        with os.fdopen(handle, **options) as stream:
            yield stream
            try:
                stream.flush()
                os.fsync(stream.fileno())
            except OSError as error:
                raise _cannot_write(path, error) from None
        try:
            os.replace(temporary, path)
        except OSError as error:
            raise _cannot_write(path, error) from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`)."""
    with atomic_write(path) as stream:
        stream.write(text)


def check_writable(path: str | Path) -> None:
    """Check that a file can be written at ``path``, before any work that would produce it.

    Raises
    ------
    OSError
        ``cannot write PATH: REASON`` naming the user's path: it is a directory,
        its folder does not exist or is not writable.
    """
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a directory")
    if not folder.is_dir():
        reason = "is not a folder" if folder.exists() else "does not exist"
        raise FileNotFoundError(f"cannot write {path}: the folder {folder} {reason}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(f"cannot write {path}: no permission to write in the folder {folder}")


def _cannot_write(path: Path, error: OSError) -> OSError:
    """``error`` said of the user's ``path`` (not the temporary file), as the same kind of error."""
    reason = error.strerror or str(error)
    return type(error)(f"cannot write {path}: {reason[:1].lower()}{reason[1:]}")


def _target_mode(path: Path) -> int:
    """Permission bits for the new file: the old file's, else what ``open`` would give."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask
