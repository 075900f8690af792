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
