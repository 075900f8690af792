"""Reading text files for the parsers: decoding, lines, tokens, number checks.

The rules every ASF and AMC file follows here:

- The file is UTF-8 (a leading byte order mark is ignored); any other byte,
  such as Latin-1 ``0xe9``, is an error naming the byte and its line.
- Lines end at LF (``\\n``); a CR before it (CRLF files) is ignored. No other
  character (form feed, vertical tab, U+2028, ...) starts a new line, so the
  line numbers in messages are those of ``grep -n`` and editors.
- Tokens are separated by whitespace (``str.split``); ``#`` starts a comment.
- Every number is finite and at most :data:`MAX_MAGNITUDE` in magnitude, so
  forward kinematics of what was read stays finite (limits may also be
  ``inf``).
"""

from __future__ import annotations

import math
from pathlib import Path

from .errors import FormatError, shown

MAX_MAGNITUDE = 1e100
"""Largest magnitude of any number in a file. A position is a sum of at most
one offset and one length per bone, each at most this, so it stays finite for
any skeleton that fits in memory (overflow would need about 1e208 bones)."""


def read_text(path: str | Path) -> str:
    """Read a file as UTF-8 text, refusing empty and binary files.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    text : str
        The content as is; split it with :func:`lines`.

    Raises
    ------
    FormatError
        If the file cannot be read, is empty, holds a NUL byte, or holds a byte
        that is not UTF-8 (the message names the byte and its line).
    """
    return decode_text(path, read_bytes(path))


def read_bytes(path: str | Path) -> bytes:
    """Read a file's bytes, refusing empty files (check the text with :func:`decode_text`).

    Raises
    ------
    FormatError
        If the file cannot be read, or is empty or only whitespace.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise FormatError(path, None, f"cannot read file: {error.strerror or error}") from None
    if not data or data.isspace():
        raise FormatError(path, None, "file is empty")
    return data


def decode_text(path: str | Path, data: bytes) -> str:
    """The UTF-8 text of ``data``, the start of the file ``path`` (or all of it).

    A leading byte order mark is dropped. Decoding a prefix that ends at a
    line end gives a prefix of the whole file's text.

    Raises
    ------
    FormatError
        If ``data`` holds a NUL byte or a byte that is not UTF-8 (the message
        names the byte and its line).
    """
    nul = data.find(b"\0")
    if nul >= 0:
        raise FormatError(
            path, data.count(b"\n", 0, nul) + 1, "binary data (NUL byte) in a text file"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        byte = data[error.start]
        raise FormatError(path, line, f"byte 0x{byte:02x} is not UTF-8 text") from None


def lines(text: str) -> list[str]:
    """The lines of ``text``, split at LF only: item ``i`` is line ``i + 1``."""
    return text.split("\n")


def line_tokens(line: str) -> list[str]:
    """The whitespace-separated tokens of ``line`` before any ``#`` comment."""
    return line.split("#", 1)[0].split()


def parse_float(
    token: str, path: str | Path, line: int, what: str, infinite: bool = False
) -> float:
    """Parse one number of magnitude at most :data:`MAX_MAGNITUDE`.

    Parameters
    ----------
    token : str
        The text to parse: an ASCII decimal such as ``-1.5e3`` (no ``_``).
    path, line
        Where the token stands, for the message.
    what : str
        What the number means (for example ``"bone length"``).
    infinite : bool
        Whether ``inf`` and ``-inf`` are allowed too (joint limits).

    Raises
    ------
    FormatError
        Located at ``path:line`` if the token is not such a number.
    """
    try:
        if not token.isascii() or "_" in token:
            raise ValueError(token)
        value = float(token)
    except ValueError:
        raise FormatError(path, line, f"expected a number for {what}, got {shown(token)}") from None
    if math.isnan(value) or (math.isinf(value) and not infinite):
        raise FormatError(path, line, f"{what} must be finite, got {shown(token)}")
    if MAX_MAGNITUDE < abs(value) < math.inf:
        raise FormatError(
            path, line, f"{what} {shown(token)} exceeds {MAX_MAGNITUDE:g} in magnitude"
        )
    return value


def name_problem(name: str) -> str | None:
    """Why ``name`` cannot be a bone name in ASF and AMC files, or ``None`` if it can.

    A name is one token that an AMC line can start with: no whitespace, no
    ``#`` (a comment) and no leading ``:`` (a header keyword).
    """
    if not name:
        return "is empty"
    if name.startswith(":"):
        return "starts with ':', which marks an AMC header keyword"
    if "#" in name:
        return "holds '#', which starts a comment"
    if name.split() != [name]:
        return "holds whitespace"
    return None
