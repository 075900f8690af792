"""Reading text files for the parsers: decoding, line splitting, number checks."""

from __future__ import annotations

import math
from pathlib import Path

from .errors import FormatError


def read_text(path: str | Path) -> str:
    """Read a file as text, refusing empty and binary files.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    text : str
        The content as is (split it with ``str.splitlines`` for any line ending).

    Raises
    ------
    FormatError
        If the file cannot be read, is empty, or holds binary data.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise FormatError(path, None, f"cannot read file: {error.strerror or error}") from None
    if not data or data.isspace():
        raise FormatError(path, None, "file is empty")
    nul = data.find(b"\0")
    if nul >= 0:
        raise FormatError(
            path, data.count(b"\n", 0, nul) + 1, "binary data (NUL byte) in a text file"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        text = data.decode("latin-1")
        if _mostly_binary(text):
            raise FormatError(path, line, "binary data where text was expected") from None
    return text


def _mostly_binary(text: str) -> bool:
    controls = sum(1 for c in text[:4096] if ord(c) < 32 and c not in "\t\n\r\f\v")
    return controls > 0 or sum(1 for c in text[:4096] if ord(c) > 126) > len(text[:4096]) // 10


def parse_float(token: str, path: str | Path, line: int, what: str) -> float:
    """Parse one finite number, or raise a located :class:`FormatError`.

    Parameters
    ----------
    token : str
        The text to parse.
    path, line
        Where the token stands, for the message.
    what : str
        What the number means (for example ``"length of bone lfemur"``).
    """
    try:
        value = float(token)
    except ValueError:
        raise FormatError(path, line, f"expected a number for {what}, got {token!r}") from None
    if not math.isfinite(value):
        raise FormatError(path, line, f"{what} must be finite, got {token!r}")
    return value
