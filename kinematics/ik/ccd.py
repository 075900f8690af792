"""Cyclic coordinate descent: one dof at a time, turned to best face the targets.

From the effectors towards the base, each dof takes the angle that best
turns the effectors towards their targets about that dof's axis (Wang and
Chen 1991, "A combined optimization method for solving the inverse
kinematics problem of mechanical manipulators"), positions and orientations
weighted as the Jacobian rows are (:func:`ccd_sweep`).

The kernels are compiled with numba (cached on disk) and never divide by zero.
"""

from __future__ import annotations

import numba
import numpy as np

from ..core.rotation_kernel import exp_map, multiply, swing, transform
from .codes import FREE, KEEP_DIRECTION, KEEP_TWIST

_NO_ORIGIN = (-0.0, -0.0, -0.0)
"""The origin of :func:`_rotate` that turns a direction: -0.0 is the exact additive identity."""


@numba.njit(cache=True)
def _offset(points, t, pivots, k):
    """``points[t] - pivots[k]`` as three floats."""
    return (
        points[t, 0] - pivots[k, 0],
        points[t, 1] - pivots[k, 1],
        points[t, 2] - pivots[k, 2],
    )


@numba.njit(cache=True)
def _turn_sums(ax, ay, az, u, w, factor):
    """``factor`` times the sine and cosine terms of turning vector ``u`` towards ``w`` about a."""
    ux, uy, uz = u
    wx, wy, wz = w
    sine = ax * (uy * wz - uz * wy) + ay * (uz * wx - ux * wz) + az * (ux * wy - uy * wx)
    cosine = (
        ux * wx + uy * wy + uz * wz - (ax * ux + ay * uy + az * uz) * (ax * wx + ay * wy + az * wz)
    )
    return factor * sine, factor * cosine


@numba.njit(cache=True)
def _rotate(ax, ay, az, c, s, x, y, z, origin):
    """``origin`` plus (x, y, z) turned by the angle of cosine c and sine s about unit axis a.

    ``origin`` (three floats) is added first, term by term; :data:`_NO_ORIGIN`
    turns a direction (-0.0 leaves every float as it is, +0.0 would not).
    """
    along = (ax * x + ay * y + az * z) * (1.0 - c)
    return (
        origin[0] + x * c + (ay * z - az * y) * s + ax * along,
        origin[1] + y * c + (az * x - ax * z) * s + ay * along,
        origin[2] + z * c + (ax * y - ay * x) * s + az * along,
    )


@numba.njit(cache=True)
def _orientation_sums(
    ax, ay, az, keep, effector_rotation, target_rotation, direction, factor, turn, turned, sums
):
    """``sums`` (sine, cosine) plus one oriented target's terms for a dof of unit axis a.

    ``effector_rotation`` and ``target_rotation`` (3, 3) are the effector's and the target's
    rotations, ``direction`` (3,) the bone's rest direction, ``factor`` the
    squared row weight; ``turn`` (3,) and ``turned`` (3, 3) are work space.
    See :func:`ccd_sweep`.
    """
    sine, cosine = sums
    shortest = np.eye(3)
    if keep == KEEP_DIRECTION or keep == KEEP_TWIST:
        now = transform(effector_rotation, direction)
        wanted = transform(target_rotation, direction)
        if keep == KEEP_DIRECTION:
            more_sine, more_cosine = _turn_sums(ax, ay, az, now, wanted, factor)
            return sine + more_sine, cosine + more_cosine
        swing(wanted, now, turn)
        shortest = exp_map(turn)
    multiply(shortest, target_rotation, turned)
    for j in range(3):
        u = (effector_rotation[0, j], effector_rotation[1, j], effector_rotation[2, j])
        w = (turned[0, j], turned[1, j], turned[2, j])
        more_sine, more_cosine = _turn_sums(ax, ay, az, u, w, 0.5 * factor)
        sine += more_sine
        cosine += more_cosine
    return sine, cosine


@numba.njit(cache=True, inline="always")
def ccd_sweep(
    axes,
    pivots,
    reach,
    sweep_order,
    points,
    goal,
    effector_rotations,
    theta,
    lower,
    upper,
    step,
) -> None:
    """One sweep of cyclic coordinate descent over all dofs, in place.

    Each dof k turns by a fraction of the angle ``phi`` about its axis a_k
    through its pivot r_k that minimises the weighted sum of squares

        sum_t w_t^2 |p_t - target_t|^2 + sum_t (w_t c_t)^2 D_t

    over the targets it moves, ``c_t`` the target's ``rotation_weight`` and
    ``D_t`` its orientation error: for ``keep="rotation"`` half the squared
    chordal distance ``|R - R_target|_F^2 / 2`` of the rotations, for
    ``"direction"`` ``|u - u_target|^2`` of the bone's directions (both
    ``angle^2`` for small angles, so the weights mean what they mean for the
    Jacobian rules); for ``"twist"`` the chordal term of ``"rotation"``
    against ``S · R_target``, the target turned onto the bone's direction
    of the moment by the shortest turn S (so CCD also holds that direction;
    the Jacobian rules leave it free). Each term is a sum of vectors ``u``
    turned about a_k towards ``w`` (a point about the pivot, or a column of
    a rotation), so the minimum is exact:
    ``phi = atan2(sum f a.(u x w), sum f u_perp . w_perp)``. The fraction
    is ``step`` for the position terms and 1 for the orientation terms,
    blended by their pulls on the dof (the lengths ``P`` and ``O`` of the
    (sine, cosine) sums of each kind): ``step + (1 - step) O / (P + O)``.
    So position-only targets turn by ``step · phi``, and a dof that mostly
    turns an oriented effector (its own bones, short lever arms) takes
    nearly its whole best angle: at a small step a fixed fraction of a
    compromise between position and orientation crawls (CCD reached 9 of
    40 oriented targets in 1000 iterations at step 0.1 that way, all 40
    with the blend). The new angle is clamped to ``[lower, upper]`` and the
    moved points and rotations are turned by the angle actually applied
    (Rodrigues' formula).

    Parameters
    ----------
    axes, pivots : ndarray, shape (D, 3)
        Dof axes and pivots at the start of the sweep; they stay exact during
        it when ``sweep_order`` goes from the leaves towards the root and,
        within a bone, from the first-applied rotation to the last.
    reach : ndarray of bool, shape (T, D)
    sweep_order : ndarray of int, shape (D,)
    points : ndarray, shape (T, 3)
        Effector points, updated.
    goal : kinematics.ik.kernel.TargetArrays
        The targets: their points, weights w_t, keep codes, rotations, row
        weights ``w_t c_t`` (length units per radian) and the effector bones'
        rest directions.
    effector_rotations : ndarray, shape (T, 3, 3)
        The effector bones' global rotations, updated (rows of ``FREE``
        targets are ignored).
    theta : ndarray, shape (D,)
        Dof angles in radians, updated.
    lower, upper : ndarray, shape (D,)
        Limits in radians (-inf/inf for none).
    step : float
        Fraction of the best angle taken for the position terms (above).
    """
    targets, weights, keeps = goal.points, goal.weights, goal.keeps
    target_rotations, row_weights, directions = (
        goal.target_rotations,
        goal.row_weights,
        goal.directions,
    )
    count = points.shape[0]
    turn = np.empty(3)
    turned = np.empty((3, 3))
    for k in sweep_order:
        ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
        sine = 0.0
        cosine = 0.0
        turn_sine = 0.0
        turn_cosine = 0.0
        for t in range(count):
            if not reach[t, k]:
                continue
            more_sine, more_cosine = _turn_sums(
                ax,
                ay,
                az,
                _offset(points, t, pivots, k),
                _offset(targets, t, pivots, k),
                weights[t] * weights[t],
            )
            sine += more_sine
            cosine += more_cosine
            if keeps[t] != FREE:
                turn_sine, turn_cosine = _orientation_sums(
                    ax,
                    ay,
                    az,
                    keeps[t],
                    effector_rotations[t],
                    target_rotations[t],
                    directions[t],
                    row_weights[t] * row_weights[t],
                    turn,
                    turned,
                    (turn_sine, turn_cosine),
                )
        # the orientation terms' share of the pull on this dof is taken whole
        position_pull = np.sqrt(sine * sine + cosine * cosine)
        turn_pull = np.sqrt(turn_sine * turn_sine + turn_cosine * turn_cosine)
        sine += turn_sine
        cosine += turn_cosine
        if sine == 0.0 and cosine == 0.0:
            continue
        fraction = step
        if turn_pull > 0.0:
            fraction += (1.0 - step) * turn_pull / (position_pull + turn_pull)
        new = min(max(theta[k] + fraction * np.arctan2(sine, cosine), lower[k]), upper[k])
        angle = new - theta[k]
        theta[k] = new
        c, s = np.cos(angle), np.sin(angle)
        pivot = (pivots[k, 0], pivots[k, 1], pivots[k, 2])
        for t in range(count):
            if not reach[t, k]:
                continue
            ux, uy, uz = _offset(points, t, pivots, k)
            points[t, 0], points[t, 1], points[t, 2] = _rotate(ax, ay, az, c, s, ux, uy, uz, pivot)
            if keeps[t] != FREE:
                rotation = effector_rotations[t]
                for j in range(3):
                    x, y, z = rotation[0, j], rotation[1, j], rotation[2, j]
                    x, y, z = _rotate(ax, ay, az, c, s, x, y, z, _NO_ORIGIN)
                    rotation[0, j], rotation[1, j], rotation[2, j] = x, y, z
