"""The one error type every reader raises for bad input."""

from __future__ import annotations

from pathlib import Path


class FormatError(ValueError):
    """Bad ASF or AMC input, located as ``FILE:LINE: message``.

    Parameters
    ----------
    path : str or Path
        The file that was being read.
    line : int or None
        One-based line number of the offending line, ``None`` when the
        problem concerns the whole file (for example an empty file).
    message : str
        What was wrong, in words a user can act on.
    """

    def __init__(self, path: str | Path, line: int | None, message: str):
        self.path = str(path)
        self.line = line
        self.message = message
        where = self.path if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {message}")
