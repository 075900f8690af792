"""The one error type every reader raises for bad input, and how it quotes tokens."""

from __future__ import annotations

from pathlib import Path

SHOWN_CHARACTERS = 40


def shown(text: str, limit: int = SHOWN_CHARACTERS) -> str:
    """``repr(text)`` for a message, cut to about ``limit`` characters with ``...`` after.

    Every reader quotes the offending token through this, so a message stays
    short however long the token in the file is.
    """
    text = str(text)
    if len(text) <= limit and len(repr(text)) <= limit + 2:
        return repr(text)
    # Escapes (\x1b, \U000101fe) make the quoted form up to 10 times as long: cut by it.
    cutoff = min(len(text), limit)
    while cutoff > 0 and len(repr(text[:cutoff])) > limit + 2:
        cutoff -= 1
    return f"{text[:cutoff]!r}..."


def cut(text: str, limit: int = SHOWN_CHARACTERS) -> str:
    """``text`` unquoted, cut to ``limit`` characters with ``...`` after."""
    return text if len(text) <= limit else f"{text[:limit]}..."


class FormatError(ValueError):
    """Bad ASF or AMC input, located as ``FILE:LINE: message``.

    Parameters
    ----------
    path : str or Path
        The file that was being read.
    line : int or None
        One-based line number of the offending line (lines end at LF), ``None``
        when the problem concerns the whole file (for example an empty file).
    message : str
        What was wrong, in words a user can act on.
    """

    def __init__(self, path: str | Path, line: int | None, message: str):
        self.path = str(path)
        self.line = line
        self.message = message
        where = self.path if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {message}")


MESSAGE_CHARACTERS = 200
"""The longest message :func:`failure_text` gives."""


def failure_text(error: BaseException, paths) -> str:
    """One line saying why opening ``paths`` failed, for a program that goes on running.

    A :class:`FormatError` or an ``OSError`` says it in its own words
    (``FILE:LINE: message``, or the system's words with the path). Anything
    else met while reading (``MemoryError``, ``RecursionError``: a defect, not
    the user's file) is named by its type after the files, so the line still
    says which files and what happened. At most :data:`MESSAGE_CHARACTERS`.

    Parameters
    ----------
    error : BaseException
        What reading raised.
    paths : sequence of str or Path
        The files being opened.
    """
    if isinstance(error, (FormatError, OSError)):
        return cut(str(error), MESSAGE_CHARACTERS)
    names = ", ".join(Path(path).name for path in paths)
    said = f": {error}" if str(error) else ""
    return cut(f"{names}: could not be read ({type(error).__name__}{said})", MESSAGE_CHARACTERS)
