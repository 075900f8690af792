"""New starts of a stalled descent: when a descent has stalled, and where it starts again.

See :mod:`kinematics.ik.solve` for when the IK loop restarts.
"""

from __future__ import annotations

import numba
import numpy as np

STALL_WINDOW = 20
"""Iterations over which a descent's rate of convergence is measured."""


@numba.njit(cache=True)
def stalled(errors, iterations, descent, epsilon, max_iterations):
    """Whether the descent begun at iteration ``descent`` will not reach ``epsilon`` in time.

    Its error shrank by ``ratio`` over the last ``STALL_WINDOW`` iterations;
    at that rate the ``max_iterations - iterations`` left would bring it to
    ``error * ratio^(left / STALL_WINDOW)``.
    """
    if iterations - descent < STALL_WINDOW:
        return False
    error = errors[iterations]
    ratio = error / errors[iterations - STALL_WINDOW]
    if not ratio < 1.0:
        return True
    left = max_iterations - iterations
    return np.log(error) + left / STALL_WINDOW * np.log(ratio) >= np.log(epsilon)


@numba.njit(cache=True)
def roberts_spacing(count):
    """Steps, shape (count,), of Roberts' low-discrepancy sequence in ``count`` dimensions.

    ``alpha_k = phi^-(k+1)`` with ``phi`` the positive root of
    ``x^(count+1) = x + 1`` (M. Roberts 2018, "The unreasonable effectiveness
    of quasirandom sequences"); point n is ``frac(0.5 + n alpha)``.
    """
    phi = 2.0
    for _ in range(60 if count > 0 else 0):
        phi -= (phi ** (count + 1) - phi - 1.0) / ((count + 1) * phi**count - 1.0)
    spacing = np.empty(count)
    for k in range(count):
        spacing[k] = phi ** -(k + 1.0)
    return spacing


@numba.njit(cache=True)
def restart_angles(start, lower, upper, spacing, attempt, theta):
    """The angles, radians, a descent restarts from: ``theta`` (D,), in place.

    Each dof goes halfway from its ``start`` angle to a point of its range
    cut to ``start ± pi``: the centre for ``attempt`` 1, then point
    ``attempt - 1`` of Roberts' sequence (:func:`roberts_spacing`). The
    result lies within ``[lower, upper]``.
    """
    for k in range(start.shape[0]):
        low = max(lower[k], start[k] - np.pi)
        high = min(upper[k], start[k] + np.pi)
        fraction = 0.5 if attempt == 1 else (0.5 + (attempt - 1) * spacing[k]) % 1.0
        theta[k] = 0.5 * (start[k] + low + fraction * (high - low))
