"""Compiled scanner for the MOTION block of a BVH file (numba).

Each row is a line of exactly ``width`` numbers, parsed from its own line.
Numbers are converted exactly as in
:mod:`kinematics.amc_scan`: a decimal whose digits form an integer of at most
2**53 and whose power of ten is within 1e±22 is one correctly rounded IEEE
operation (Clinger 1990); a row with any other number (at most 18 digits
are gathered before that is decided) is marked for numpy to convert. A line
that is not a regular row is marked bad, and the careful reader in
:mod:`kinematics.bvh` then finds the line and says what is wrong.
"""

from __future__ import annotations

import numba

from .amc_scan import POWERS_OF_TEN

GOOD, INEXACT, BAD = 0, 1, 2

_SPACE, _LF = 32, 10
_EXACT = 2**53  # integers up to this are exact doubles

__all__ = ["BAD", "GOOD", "INEXACT", "POWERS_OF_TEN", "scan_lines"]


@numba.njit(cache=True, inline="always")
def _blank(c) -> bool:
    """Space, tab, CR and the other control characters but LF."""
    return c <= _SPACE and c != _LF


@numba.njit(cache=True)
def _scan_line(data, pos, stop, row, field, target, outputs, powers) -> int:
    """Parse one row in ``data[pos:stop]``: ``GOOD``, ``INEXACT`` or ``BAD``."""
    n = stop
    inexact = False
    width = field.size
    for column in range(width):
        while pos < n and _blank(data[pos]):
            pos += 1
        negative = False
        if pos < n and (data[pos] == 45 or data[pos] == 43):
            negative = data[pos] == 45
            pos += 1
        mantissa, digits, exponent = 0, 0, 0
        while pos < n and 48 <= data[pos] <= 57:
            mantissa = mantissa * 10 + (data[pos] - 48)
            digits += 1
            pos += 1
        if pos < n and data[pos] == 46:
            pos += 1
            while pos < n and 48 <= data[pos] <= 57:
                mantissa = mantissa * 10 + (data[pos] - 48)
                digits += 1
                exponent -= 1
                pos += 1
        if digits == 0:
            return BAD
        if pos < n and (data[pos] == 101 or data[pos] == 69):
            pos += 1
            sign = 1
            if pos < n and (data[pos] == 45 or data[pos] == 43):
                sign = -1 if data[pos] == 45 else 1
                pos += 1
            power, power_digits = 0, 0
            while pos < n and 48 <= data[pos] <= 57:
                if power < 100000:
                    power = power * 10 + (data[pos] - 48)
                power_digits += 1
                pos += 1
            if power_digits == 0:
                return BAD
            exponent += sign * power
        if pos < n and not (_blank(data[pos]) or data[pos] == _LF):
            return BAD
        if mantissa == 0 and digits <= 18:
            value = 0.0
        elif digits <= 18 and mantissa <= _EXACT and -22 <= exponent <= 22:
            if exponent >= 0:
                value = mantissa * powers[exponent]
            else:
                value = mantissa / powers[-exponent]
        else:
            inexact = True
            value = 0.0
        outputs[field[column], row, target[column]] = -value if negative else value
    while pos < n and _blank(data[pos]):
        pos += 1
    if pos < n:
        return BAD
    return INEXACT if inexact else GOOD


@numba.njit(cache=True)
def scan_lines(data, starts, stops, field, target, outputs, status, powers) -> None:
    """Parse row ``r`` from ``data[starts[r]:stops[r]]`` for every row.

    One thread: on two shared cores, splitting the rows over threads measured slower.

    Parameters
    ----------
    data : ndarray of uint8, shape (N,)
        The text of the rows.
    starts, stops : ndarray of int, shape (F,)
        Byte range of each row's line.
    field, target : ndarray of int, shape (width,)
        For each column of a row: which output (0 or 1) and which column of it.
    outputs : ndarray, shape (2, F, K)
        Output arrays (angles and translations, each bone's x y z).
    status : ndarray of int, shape (F,)
        Output per row: ``GOOD``; ``INEXACT`` when a number must be converted
        by numpy (the row is then parsed again there); ``BAD`` when the line
        does not hold exactly ``width`` plain decimal numbers.
    powers : ndarray, shape (23,)
        Exact powers of ten 1 ... 1e22.
    """
    for r in range(starts.size):
        status[r] = _scan_line(data, starts[r], stops[r], r, field, target, outputs, powers)
