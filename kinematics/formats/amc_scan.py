"""Compiled scanner for the regular AMC layout (numba).

numpy's fastest text reader (``loadtxt``) spends about 60 ns a number here, so
reading a 2.2 MB CMU file took ~5x less than a plain Python loop at best;
this single pass over the bytes parses the common case several times faster.

Numbers are converted exactly: a decimal with at most 15 significant digits
and a power of ten within 1e±22 is ``m * 10**e`` or ``m / 10**-e`` with both
operands exact doubles, so the one IEEE operation rounds correctly (Clinger,
"How to read floating point numbers accurately", PLDI 1990). Any other token
is handed back to be converted by Python's ``float``.
"""

from __future__ import annotations

import numba
import numpy as np

POWERS_OF_TEN = 10.0 ** np.arange(23)
IRREGULAR = -1

_SPACE, _TAB, _LF, _CR = 32, 9, 10, 13


@numba.njit(cache=True, inline="always")
def _blank(c) -> bool:
    return c == _SPACE or c == _TAB


@numba.njit(cache=True)
def scan_frames(data, names, name_start, counts, offsets, values, frame_numbers, fallback, powers):
    """Parse frames that all list the same bones in the same order.

    Parameters
    ----------
    data : ndarray of uint8, shape (N,)
        The AMC text from the first frame-number line to the end.
    names : ndarray of uint8
        The expected bone names of one frame, concatenated.
    name_start : ndarray of int, shape (S + 1,)
        Where each of the S names starts in ``names`` (and the end).
    counts, offsets : ndarray of int, shape (S,)
        Number of values of each bone line and their first column in a row.
    values : ndarray, shape (F_max, width)
        Output rows, one per frame.
    frame_numbers : ndarray of int, shape (F_max,)
        Output frame numbers.
    fallback : ndarray of int, shape (F_max * width, 3)
        Output: start and end byte of each number this kernel could not
        convert exactly, and its flat index into ``values``.
    powers : ndarray, shape (23,)
        Exact powers of ten 1 ... 1e22.

    Returns
    -------
    frames : int
        Number of frames read, or ``IRREGULAR`` (-1) at the first line that
        does not follow the layout or holds something other than a number;
        the careful line-by-line reader then takes over.
    count : int
        Number of ``fallback`` entries used.
    """
    n = data.size
    slots = counts.size
    width = values.shape[1]
    pos, frame, slot, pending = 0, -1, slots, 0
    while pos < n:
        while pos < n and _blank(data[pos]):
            pos += 1
        if pos >= n:
            break
        c = data[pos]
        if c == _LF or c == _CR:
            pos += 1
            continue
        if 48 <= c <= 57:
            if slot != slots:
                return IRREGULAR, 0
            number = 0
            while pos < n and 48 <= data[pos] <= 57 and number < 10**15:
                number = number * 10 + (data[pos] - 48)
                pos += 1
            while pos < n and (_blank(data[pos]) or data[pos] == _CR):
                pos += 1
            if pos < n and data[pos] != _LF:
                return IRREGULAR, 0
            frame += 1
            if frame >= frame_numbers.size:
                return IRREGULAR, 0
            frame_numbers[frame] = number
            slot = 0
            continue
        if slot >= slots:
            return IRREGULAR, 0
        first, length = name_start[slot], name_start[slot + 1] - name_start[slot]
        if pos + length >= n:
            return IRREGULAR, 0
        for k in range(length):
            if data[pos + k] != names[first + k]:
                return IRREGULAR, 0
        pos += length
        if not _blank(data[pos]):
            return IRREGULAR, 0
        for k in range(counts[slot]):
            while pos < n and _blank(data[pos]):
                pos += 1
            start = pos
            negative = False
            if pos < n and (data[pos] == 45 or data[pos] == 43):
                negative = data[pos] == 45
                pos += 1
            mantissa, significant, digits, exponent = 0, 0, 0, 0
            point = False
            while pos < n:
                c = data[pos]
                if 48 <= c <= 57:
                    digits += 1
                    if significant > 0 or c != 48:
                        significant += 1
                        if significant <= 15:
                            mantissa = mantissa * 10 + (c - 48)
                            if point:
                                exponent -= 1
                        elif not point:
                            exponent += 1
                    elif point:
                        exponent -= 1
                elif c == 46 and not point:
                    point = True
                else:
                    break
                pos += 1
            if digits == 0:
                return IRREGULAR, 0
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
                    return IRREGULAR, 0
                exponent += sign * power
            if pos < n and not (_blank(data[pos]) or data[pos] == _LF or data[pos] == _CR):
                return IRREGULAR, 0
            column = offsets[slot] + k
            if mantissa == 0 and significant == 0:
                value = 0.0
            elif significant <= 15 and -22 <= exponent <= 22:
                if exponent >= 0:
                    value = mantissa * powers[exponent]
                else:
                    value = mantissa / powers[-exponent]
            else:
                fallback[pending, 0] = start
                fallback[pending, 1] = pos
                fallback[pending, 2] = frame * width + column
                pending += 1
                value = 0.0
            values[frame, column] = -value if negative else value
        while pos < n and (_blank(data[pos]) or data[pos] == _CR):
            pos += 1
        if pos < n and data[pos] != _LF:
            return IRREGULAR, 0
        slot += 1
    if slot != slots:
        return IRREGULAR, 0
    return frame + 1, pending
