"""Strict task priority: each level of targets solved in the null space of the levels before it.

The rows of the stacked Jacobian J (M, D) belong to levels 0, 1, ... (the
targets' priorities, in order; a balance task's two rows to its own). With
``V`` an orthonormal basis (rows) of the dofs' directions the earlier levels
use, level i's rows ``J_i`` and displacement ``d_i`` give (Siciliano and
Slotine 1991, "A general framework for managing multiple tasks in highly
redundant robotic systems")::

    A_i      = J_i (I - V^T V)                projected onto what is left
    r_i      = d_i - J_i dtheta               what the levels before left undone
    dtheta  += A_i^+ r_i                       (damped: A_i^T (A_i A_i^T + lambda^2 I)^-1 r_i)
    V       += the right singular vectors of A_i

so ``J_j dtheta`` of an earlier level j is not changed by a later level: a
later level can never move an earlier level's effectors (to first order;
each iteration starts again from the pose reached). The singular vectors
come from the small Gram matrix ``A_i A_i^T`` (:func:`kinematics.ik.compiled.linalg.diagonalise`):
``v = A_i^T q / sigma``. Directions of singular value below
:data:`FIRST_RCOND` (the first level) or :data:`LEVEL_RCOND` (later ones)
times the level's own scale (its rows' norm, before projection) are
dropped: near an algorithmic singularity (a later task asking for what the
earlier ones just took) the step stays bounded.

Joint limits are hard at every level (Baerlocher and Boulic 2004, "An
inverse kinematics architecture enforcing an arbitrary number of strict
priority levels"): :func:`prioritized_resolve` puts a dof that would cross
its limit on it, removes its column from every level, subtracts what it
achieved from every level's displacement and solves all levels again.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ..codes import DLS, FREE, LIMITS_CLAMP, LIMITS_RESOLVE
from .linalg import BASIS, GRAM, RIGHT, VALUES, Workspace, diagonalise
from .rules import hold_crossing

FIRST_RCOND = 1e-6
"""Singular values of the first level's rows below this times their scale count as zero."""
LEVEL_RCOND = 1e-3
"""Singular values of a later level's projected rows below this times its scale count as zero:
near an algorithmic singularity its directions are dropped instead of taking huge steps that
would carry the earlier levels off along the curvature."""


class PriorityWork(NamedTuple):
    """Arrays of :func:`prioritized_update` for M rows and D dofs (:func:`priority_work`).

    ``projected`` (M, D) a level's rows projected; ``basis`` (M, D) the
    orthonormal dof directions used so far, in rows; ``rows`` (M,) the row
    indices of the level at hand; ``solve`` a :class:`Workspace` of (M, D).
    """

    projected: np.ndarray
    basis: np.ndarray
    rows: np.ndarray
    solve: Workspace


def priority_work(rows: int, dofs: int) -> PriorityWork:
    """A :class:`PriorityWork` for a Jacobian of shape (rows, dofs), zeroed (made in numpy)."""
    return PriorityWork(
        np.zeros((rows, dofs)),
        np.zeros((rows, dofs)),
        np.zeros(rows, dtype=np.int64),
        Workspace(
            np.zeros((3, rows, rows)),
            np.zeros((6, rows)),
            np.zeros((3 + rows, dofs)),
            np.zeros(dofs, dtype=np.int64),
        ),
    )


@numba.njit(cache=True)
def prioritized_update(
    jacobian, displacement, row_level, level_count, free, damping, work, out
) -> None:
    """Angle changes that solve the levels of rows in strict priority.

    Parameters
    ----------
    jacobian : ndarray, shape (M, D)
    displacement : ndarray, shape (M,)
        Desired displacement of each row, length units.
    row_level : ndarray of int, shape (M,)
        Level of each row, 0 to ``level_count - 1``.
    level_count : int
    free : ndarray of bool, shape (D,)
        The dofs that may move.
    damping : float
        lambda, length units, of the levels after the first; 0 for the
        pseudo-inverse. The first level is solved undamped, so that it holds.
    work : PriorityWork
    out : ndarray, shape (D,)
        Output angle changes, radians (0 for dofs not free).
    """
    rows_total, dofs = jacobian.shape
    projected, basis, rows = work.projected, work.basis, work.rows
    matrices, vectors = work.solve.matrices, work.solve.vectors
    for k in range(dofs):
        out[k] = 0.0
    rank = 0
    for level in range(level_count):
        count = 0
        for i in range(rows_total):
            if row_level[i] == level:
                rows[count] = i
                count += 1
        if count == 0:
            continue
        scale = 0.0
        for r in range(count):
            i = rows[r]
            left = displacement[i]
            for k in range(dofs):
                value = jacobian[i, k] if free[k] else 0.0
                projected[r, k] = value
                scale += value * value
                left -= jacobian[i, k] * out[k]
            vectors[RIGHT, r] = left
            for b in range(rank):
                along = 0.0
                for k in range(dofs):
                    along += projected[r, k] * basis[b, k]
                for k in range(dofs):
                    projected[r, k] -= along * basis[b, k]
        for a in range(count):
            for b in range(a, count):
                total = 0.0
                for k in range(dofs):
                    total += projected[a, k] * projected[b, k]
                matrices[GRAM, a, b] = total
                matrices[GRAM, b, a] = total
        diagonalise(matrices, vectors, count)
        rcond = FIRST_RCOND if level == 0 else LEVEL_RCOND
        cut = rcond * rcond * scale
        for j in range(count):
            squared = vectors[VALUES, j]
            if not squared > cut:
                continue
            sigma = np.sqrt(squared)
            along = 0.0
            for a in range(count):
                along += matrices[BASIS, a, j] * vectors[RIGHT, a]
            if damping == 0.0 or level == 0:
                factor = along / sigma
            else:
                factor = along * sigma / (squared + damping * damping)
            for k in range(dofs):
                value = 0.0
                for a in range(count):
                    value += projected[a, k] * matrices[BASIS, a, j]
                value /= sigma
                out[k] += factor * value
                basis[rank, k] = value
            rank += 1


@numba.njit(cache=True)
def prioritized_resolve(
    jacobian,
    displacement,
    row_level,
    level_count,
    damping,
    theta,
    lower,
    upper,
    free,
    residual,
    change,
    delta,
    work,
) -> None:
    """Angle changes ``delta`` (D,) that respect the limits at every level, by the clamping loop.

    Solve all levels for the free dofs (:func:`prioritized_update`); every
    free dof whose new angle would cross a limit is put on it and taken out
    of every level; what the taken-out dofs achieve is subtracted from the
    displacement (``residual``, (M,)) and the levels are solved again, until
    no free dof crosses (at most D + 1 passes).
    """
    rows, dofs = jacobian.shape
    for k in range(dofs):
        free[k] = True
        delta[k] = 0.0
    for _ in range(dofs + 1):
        for i in range(rows):
            value = displacement[i]
            for k in range(dofs):
                if not free[k]:
                    value -= jacobian[i, k] * delta[k]
            residual[i] = value
        prioritized_update(jacobian, residual, row_level, level_count, free, damping, work, change)
        if not hold_crossing(theta, change, lower, upper, free, delta):
            break


@numba.njit(cache=True)
def closer_levels(now, best, epsilon, margin) -> bool:
    """Whether a pose of level errors ``now`` (L,) is closer than the best's, ``best`` (L,).

    Level by level in priority order: two errors below ``epsilon`` are
    equally good, and otherwise one is better when it gains at least
    ``margin * epsilon``; the first level that tells decides.
    """
    for level in range(now.shape[0]):
        a, b = now[level], best[level]
        if a < epsilon and b < epsilon:
            continue
        if a < b - margin * epsilon:
            return True
        if a > b + margin * epsilon:
            return False
    return False


@numba.njit(cache=True)
def clamp_displacements(displacement, row_level, grouped, longest) -> None:
    """Shorten each later level's asked-for move to at most ``longest`` (file length units).

    The rows come in groups: threes up to row ``grouped`` (a target's
    position or orientation rows), then a pair (the balance's). A group of
    a level after the first whose displacement is longer than ``longest``
    is scaled down to that length: a far target pulls in steps the earlier
    levels can follow, instead of one leap whose curvature tears them off
    (the clamped displacement of Buss and Kim 2005, "Selectively damped
    least squares for inverse kinematics").
    """
    rows = displacement.shape[0]
    start = 0
    while start < rows:
        size = 3 if start < grouped else rows - start
        if row_level[start] > 0:
            length = 0.0
            for i in range(start, start + size):
                length += displacement[i] * displacement[i]
            length = np.sqrt(length)
            if length > longest:
                for i in range(start, start + size):
                    displacement[i] *= longest / length
        start += size


@numba.njit(cache=True)
def levelled_step(theta, lower, upper, keeps, levels, settings, scratch, step, count) -> None:
    """The change ``scratch.delta`` (D,) of an iteration in levels of strict priority.

    ``scratch`` holds the stacked Jacobian and displacement (the kernel's
    work arrays), ``keeps`` (T,) the targets' codes, ``levels`` the
    :class:`kinematics.ik.compiled.bundles.LevelArrays`.

    The first level asks for its whole error, the later ones for ``step``
    times theirs, each target's move cut to ``settings.longest``; the rows
    of the first ``count`` levels are solved (:mod:`kinematics.ik.compiled.priority`)
    with the limits as ``settings.limit_mode`` says.
    """
    delta = scratch.delta
    damping = settings.damping if settings.solver == DLS else 0.0
    if step != 1.0:  # the first level is held: whole Newton steps, the later ones move by step
        for i in range(levels.row_level.shape[0]):
            if levels.row_level[i] == 0:
                scratch.displacement[i] /= step
    grouped = 3 * keeps.shape[0]
    for t in range(keeps.shape[0]):
        if keeps[t] != FREE:
            grouped += 3
    clamp_displacements(scratch.displacement, levels.row_level, grouped, settings.longest)
    if settings.limit_mode == LIMITS_RESOLVE:
        prioritized_resolve(
            scratch.jacobian, scratch.displacement, levels.row_level, count, damping,
            theta, lower, upper, scratch.free, scratch.residual, scratch.change, delta,
            levels.work,
        )  # fmt: skip
    else:
        scratch.free[:] = True
        prioritized_update(
            scratch.jacobian, scratch.displacement, levels.row_level, count,
            scratch.free, damping, levels.work, scratch.change,
        )  # fmt: skip
        for k in range(theta.shape[0]):
            value = theta[k] + scratch.change[k]
            if settings.limit_mode == LIMITS_CLAMP:
                value = min(max(value, lower[k]), upper[k])
            delta[k] = value - theta[k]
