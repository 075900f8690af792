"""Compiled scanner for the MOTION block of a BVH file (numba).

One pass over the bytes of the rows: blank lines are skipped, every other
line must hold exactly ``width`` numbers. Numbers are converted exactly as
in :mod:`kinematics.formats.amc_scan`: a decimal whose digits form an integer of at
most 2**53 and whose power of ten is within 1e±22 is one correctly rounded
IEEE operation (Clinger 1990); a row with any other number (at most 18
digits are gathered before that is decided) is marked for Python to convert.
Anything else (a letter, a non-ASCII byte, a row of the wrong length, more
rows than there is room for) stops the scan, and the careful reader in
:mod:`kinematics.formats.bvh` then finds the line and says what is wrong.

Blanks are the ASCII characters ``str.split`` separates at, but LF (space,
tab, CR, VT, FF and 0x1c-0x1f), so both readers see the same tokens.
"""

from __future__ import annotations

import numba
import numpy as np

from .amc_scan import POWERS_OF_TEN

INEXACT = 1
"""Status of a row holding a number the scanner does not convert itself."""

BAD = -1
"""Result of :func:`scan_rows` when a line is not a row, or there are too many rows."""

BLANK = np.zeros(256, dtype=np.bool_)
BLANK[[9, 11, 12, 13, 28, 29, 30, 31, 32]] = True
"""Bytes that separate numbers within a line."""

_LF = 10
_EXACT = 2**53  # integers up to this are exact doubles

__all__ = ["BAD", "BLANK", "INEXACT", "POWERS_OF_TEN", "scan_rows"]


@numba.njit(cache=True)
def scan_rows(data, pos, end, row, field, target, outputs, status, line_start, blank, powers):
    """Parse the rows in ``data[pos:end]``, the first one as row ``row``.

    One thread: on two shared cores, splitting the rows over threads measured slower.

    Parameters
    ----------
    data : ndarray of uint8, shape (N,)
        The bytes of the file; ``data[end - 1]`` must be LF (the scan relies
        on it to stop inside a line without bounds checks).
    pos, end : int
        Byte range to scan: whole lines.
    row : int
        Index of the first row found.
    field, target : ndarray of int, shape (width,)
        For each column of a row: which output (0 or 1) and which column of it.
    outputs : ndarray, shape (2, F, K)
        Output arrays (angles and translations, each bone's x y z).
    status : ndarray of int8, shape (F,)
        Set to ``INEXACT`` for each row whose numbers Python must convert
        (from ``line_start[row]`` to the next LF); left alone for others.
    line_start : ndarray of int, shape (F,)
        Output: byte offset of each row's line.
    blank : ndarray of bool, shape (256,)
        :data:`BLANK`.
    powers : ndarray, shape (23,)
        Exact powers of ten 1 ... 1e22.

    Returns
    -------
    rows : int
        The index after the last row found; ``BAD`` when a non-blank line is
        not ``width`` plain decimal numbers or there are more than F rows.
    """
    width = field.size
    frames = outputs.shape[1]
    while pos < end:
        while blank[data[pos]]:
            pos += 1
        if data[pos] == _LF:
            pos += 1
            continue
        if row >= frames:
            return BAD
        line_start[row] = pos
        for column in range(width):
            while blank[data[pos]]:
                pos += 1
            c = data[pos]
            negative = c == 45
            if negative or c == 43:
                pos += 1
            mantissa, exponent, first = 0, 0, pos
            d = np.int64(data[pos]) - 48
            while 0 <= d <= 9:
                mantissa = mantissa * 10 + d
                pos += 1
                d = np.int64(data[pos]) - 48
            digits = pos - first
            if d == -2:  # "."
                pos += 1
                point = pos
                d = np.int64(data[pos]) - 48
                while 0 <= d <= 9:
                    mantissa = mantissa * 10 + d
                    pos += 1
                    d = np.int64(data[pos]) - 48
                exponent = point - pos
                digits -= exponent
            if digits == 0:
                return BAD
            c = data[pos]
            if c == 101 or c == 69:  # "e", "E"
                pos += 1
                sign = 1
                if data[pos] == 45 or data[pos] == 43:
                    sign = -1 if data[pos] == 45 else 1
                    pos += 1
                power, power_digits = 0, 0
                d = np.int64(data[pos]) - 48
                while 0 <= d <= 9:
                    if power < 100000:
                        power = power * 10 + d
                    power_digits += 1
                    pos += 1
                    d = np.int64(data[pos]) - 48
                if power_digits == 0:
                    return BAD
                exponent += sign * power
                c = data[pos]
            if not (blank[c] or c == _LF):
                return BAD
            if mantissa == 0 and digits <= 18:
                value = 0.0
            elif digits <= 18 and mantissa <= _EXACT and -22 <= exponent <= 22:
                if exponent >= 0:
                    value = mantissa * powers[exponent]
                else:
                    value = mantissa / powers[-exponent]
            else:
                status[row] = INEXACT
                value = 0.0
            outputs[field[column], row, target[column]] = -value if negative else value
        while blank[data[pos]]:
            pos += 1
        if data[pos] != _LF:
            return BAD
        pos += 1
        row += 1
    return row
