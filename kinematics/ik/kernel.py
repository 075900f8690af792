"""The compiled iteration loop of :func:`kinematics.solve_ik`, restarts and limits included.

See :mod:`kinematics.ik.solve` for the method. Everything here works on flat
arrays in radians and file length units; the dofs solved are given by
``dof_bone``/``dof_axis`` (shape (D,)) and the targets by ``effectors``
(bone indices, shape (T,)), ``targets`` (shape (T, 3)) and their
orientations (:class:`TargetArrays`).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ..core.fk_kernel import pose_bones_inlined
from ..core.rotation_kernel import transform
from .balance import NO_BALANCE, balance_rows, mass_moments
from .bundles import BEST, DESCENT, ERROR, FINISHED, ITERATIONS, RESTARTED, RESUMED, STARTED
from .ccd import ccd_sweep
from .codes import CCD, DLS, FREE, LIMITS_CLAMP, LIMITS_RESOLVE, SLIDE
from .jacobian import dof_axes, orientation_rows, stack_jacobian
from .linalg import Workspace, workspace
from .priority import (
    PriorityWork,
    clamp_displacements,
    closer_levels,
    prioritized_resolve,
    prioritized_update,
    priority_work,
)
from .restarts import restart_angles, roberts_spacing, stalled
from .rules import clamp_and_resolve, jacobian_update
from .target import orientation_error

KEEP_MARGIN = 1e-3
"""A pose is closer than the best so far when it gains this fraction of ``epsilon``."""
POLISH_ITERATIONS = 20
"""Most Newton steps that make the first level of priority exact once a solve is over."""


class _Scratch(NamedTuple):
    """Work arrays of one :func:`solve_kernel` call (:func:`_scratch`), D dofs, T targets, M rows.

    ``axes``, ``pivots`` (D, 3) of the dofs; ``jacobian`` (M, D),
    ``displacement`` and ``residual`` (M,); ``change``, ``delta`` (D,) angle
    changes, radians; ``free`` (D,) bool; ``pointing`` (T, 3) the effector
    bones' directions; ``effector_rotations`` (T, 3, 3) for CCD; ``work`` a
    :class:`kinematics.ik.linalg.Workspace`; ``spacing`` (D,) of the restarts
    (:func:`roberts_spacing`); ``rotation`` (3, 3) for the orientation error;
    ``row_level`` (M,) the level of priority of each row and ``priority``
    the :class:`kinematics.ik.priority.PriorityWork` of levels; ``moment``
    (B, 3), ``mass`` (B,), ``centre`` (3,) of the balance task
    (:func:`kinematics.ik.balance.mass_moments`).
    """

    axes: np.ndarray
    pivots: np.ndarray
    jacobian: np.ndarray
    displacement: np.ndarray
    residual: np.ndarray
    change: np.ndarray
    delta: np.ndarray
    free: np.ndarray
    pointing: np.ndarray
    effector_rotations: np.ndarray
    work: Workspace
    spacing: np.ndarray
    rotation: np.ndarray
    row_level: np.ndarray
    priority: PriorityWork
    moment: np.ndarray
    mass: np.ndarray
    centre: np.ndarray


@numba.njit(cache=True)
def _scratch(dofs, goal):
    """The :class:`_Scratch` of a solve of ``dofs`` dofs and the targets ``goal``."""
    keeps, levels = goal.keeps, goal.levels
    targets = keeps.shape[0]
    oriented = _oriented(keeps)
    balanced = goal.balance.level != NO_BALANCE
    rows = 3 * (targets + oriented) + (2 if balanced else 0)
    row_level = np.zeros(rows, dtype=np.int64)
    row = 3 * targets
    for t in range(targets):
        row_level[3 * t : 3 * t + 3] = levels[t]
        if keeps[t] != FREE:
            row_level[row : row + 3] = levels[t]
            row += 3
    if balanced:
        row_level[row : row + 2] = goal.balance.level
    bones = goal.balance.masses.shape[0]
    return _Scratch(
        np.empty((dofs, 3)),
        np.empty((dofs, 3)),
        np.empty((rows, dofs)),
        np.empty(rows),
        np.empty(rows),
        np.empty(dofs),
        np.empty(dofs),
        np.empty(dofs, dtype=np.bool_),
        np.zeros((targets, 3)),
        np.zeros((targets, 3, 3)),
        workspace(rows, dofs),
        roberts_spacing(dofs),
        np.empty((3, 3)),
        row_level,
        priority_work(rows if goal.level_count > 1 else 0, dofs),
        np.empty((bones, 3)),
        np.empty(bones),
        np.empty(3),
    )


@numba.njit(cache=True)
def solve_kernel(
    angles, translation, stretch, skeleton, stacked, goal, lower, upper, settings, state, budget
):
    """The iteration loop of :func:`kinematics.solve_ik`, compiled, restarts included.

    A solve may run in parts: each call does at most ``budget`` iterations
    and keeps where it stopped in ``state`` (:func:`solve_state`), so that
    calls of any budgets give the very same iterations and result as one
    call (:class:`SolveState`). The error of a pose is the worst over the
    targets of the distance and the orientation angle times
    ``goal.angle_scale``. Without dofs (D = 0) nothing can move and no
    iteration is made.

    Parameters
    ----------
    angles : ndarray, shape (B, 3)
        Radians: the start posture before the first call (its dofs are then
        clamped to ``[lower, upper]``), the pose reached between calls, and
        the returned pose once finished: the last one, or with
        ``settings.keep_best`` the best one when not converged.
    translation : ndarray, shape (B, 3)
    stretch : ndarray, shape (B,)
        The posture's other dofs, file length units.
    skeleton : kinematics.core.fk_kernel.SkeletonArrays
    stacked : kinematics.ik.chain.StackedChains
        The chains' dofs (D), effectors (T) and bones to pose.
    goal : TargetArrays
    lower, upper : ndarray, shape (D,)
        Limits, radians (-inf/inf for none).
    settings : SolveSettings
    state : SolveState
    budget : int
        Most iterations of this call.

    Returns
    -------
    finished : bool
        Whether the solve is over (converged, or out of iterations); then
        ``state`` holds the result: ``counters[ITERATIONS]`` iterations
        (restarts included), ``counters[RESTARTED]`` restarts, the errors
        ``errors[: iterations + 1]`` (worst error before the first
        iteration and after each one), ``scores[BEST]`` the error of the
        closest pose (the final one when converged), ``points`` the
        effector points (T, 3) and ``pose.rotation`` the bone rotations of
        the returned pose.

    A pose counts as closer than the best so far only when it gains at least
    ``KEEP_MARGIN * epsilon``: so a solve started from its own kept result
    returns it unchanged instead of wandering through poses of practically
    equal error (no jitter in a viewer).
    """
    theta, best_theta, errors, counters, scores = (
        state.theta,
        state.best_theta,
        state.errors,
        state.counters,
        state.scores,
    )
    dofs = theta.shape[0]
    scratch = _scratch(dofs, goal)
    posture = (translation, stretch)
    levels = goal.level_count
    if counters[FINISHED]:
        return True
    if not counters[STARTED]:
        dof_bone, dof_axis = stacked.dof_bone, stacked.dof_axis
        for k in range(dofs):
            if dof_axis[k] >= SLIDE:
                theta[k] = translation[dof_bone[k], dof_axis[k] - SLIDE]
            else:
                theta[k] = min(max(angles[dof_bone[k], dof_axis[k]], lower[k]), upper[k])
        _set_dofs(angles, translation, stacked, theta)
        best_theta[:] = theta
        state.start_theta[:] = theta
        scores[ERROR] = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
        scores[BEST] = scores[ERROR]
        state.best_levels[:] = state.level_errors
        errors[0] = scores[ERROR]
        counters[STARTED] = 1
    epsilon, max_iterations, restarts = settings.epsilon, settings.max_iterations, settings.restarts
    error, best = scores[ERROR], scores[BEST]
    iterations, restarted = counters[ITERATIONS], counters[RESTARTED]
    resumed, descent = counters[RESUMED] != 0, counters[DESCENT]
    done = 0
    while error >= epsilon and iterations < max_iterations and dofs > 0 and done < budget:
        done += 1
        if (
            restarts > 0
            and not resumed
            and stalled(errors, iterations, descent, epsilon, max_iterations)
        ):
            if restarted < restarts:
                restarted += 1
                restart_angles(state.start_theta, lower, upper, scratch.spacing, restarted, theta)
                for k in range(stacked.slides):
                    theta[k] = state.start_theta[k]
            else:  # the last descent stalled too: go on from the closest pose of all
                resumed = True
                theta[:] = best_theta
            descent = iterations + 1
        else:
            _update(
                angles, skeleton, stacked, goal, lower, upper, settings, state, scratch,
                settings.step, levels,
            )  # fmt: skip
        _set_dofs(angles, translation, stacked, theta)
        iterations += 1
        error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
        errors[iterations] = error
        if levels == 1:
            closer = error < best - KEEP_MARGIN * epsilon
        else:
            closer = closer_levels(state.level_errors, state.best_levels, epsilon, KEEP_MARGIN)
        if closer:
            best = error
            best_theta[:] = theta
            state.best_levels[:] = state.level_errors
    counters[ITERATIONS], counters[RESTARTED] = iterations, restarted
    counters[RESUMED], counters[DESCENT] = 1 if resumed else 0, descent
    scores[ERROR], scores[BEST] = error, best
    if error >= epsilon and iterations < max_iterations and dofs > 0:
        return False
    counters[FINISHED] = 1
    if error < epsilon:
        scores[BEST] = error
    elif settings.keep_best:
        _set_dofs(angles, translation, stacked, best_theta)
        _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
    if levels > 1 and (error < epsilon or settings.keep_best) and dofs > 0:
        if error >= epsilon:
            theta[:] = best_theta
        scores[BEST] = _polish(
            angles, posture, skeleton, stacked, goal, lower, upper, settings, state, scratch
        )
        state.best_levels[:] = state.level_errors
    return True


@numba.njit(cache=True)
def _polish(angles, posture, skeleton, stacked, goal, lower, upper, settings, state, scratch):
    """Newton steps on the first level alone, down to ``settings.exact``.

    The steps take whole displacements (step 1) of the first level's rows
    and respect the limits; the other levels go along. At most
    :data:`POLISH_ITERATIONS`, and a step that does not bring the first
    level closer is undone and ends them. Returns the error of the pose
    reached (its level errors in ``state.level_errors``).
    """
    translation, theta = posture[0], state.theta
    kept = theta.copy()
    error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
    for _ in range(POLISH_ITERATIONS):
        first = state.level_errors[0]
        if not first > settings.exact:
            break
        kept[:] = theta
        _update(angles, skeleton, stacked, goal, lower, upper, settings, state, scratch, 1.0, 1)
        _set_dofs(angles, translation, stacked, theta)
        error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
        if not state.level_errors[0] < first:
            theta[:] = kept
            _set_dofs(angles, translation, stacked, theta)
            error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
            break
    return error


@numba.njit(cache=True, inline="always")
def _oriented(keeps) -> int:
    """How many targets of codes ``keeps`` (T,) have a rotation."""
    count = 0
    for t in range(keeps.shape[0]):
        if keeps[t] != FREE:
            count += 1
    return count


@numba.njit(cache=True, inline="always")
def _set_dofs(angles, translation, stacked, theta) -> None:
    """Write ``theta`` (D,) into the stacked dofs of ``angles`` (B, 3), radians, and of
    ``translation`` (B, 3), file length units, for the root's translation dofs."""
    dof_bone, dof_axis = stacked.dof_bone, stacked.dof_axis
    for k in range(stacked.slides):
        translation[dof_bone[k], dof_axis[k] - SLIDE] = theta[k]
    for k in range(stacked.slides, theta.shape[0]):
        angles[dof_bone[k], dof_axis[k]] = theta[k]


@numba.njit(cache=True, inline="always")
def _update(
    angles, skeleton, stacked, goal, lower, upper, settings, state, scratch, step, levels
) -> None:
    """One iteration's change of ``state.theta``: a CCD sweep or a Jacobian rule's step.

    ``step`` is the fraction of the error asked for; with ``levels`` > 1
    the rows of the first ``levels`` levels are solved in strict priority
    (:mod:`kinematics.ik.priority`, pseudo-inverse or damped), the others
    left out, and the first level asks for its whole error (it holds what
    it has: pins drift only by the curvature of the later levels' steps).
    """
    theta, pose = state.theta, state.pose
    dof_axes(
        angles, skeleton, pose, stacked.dof_bone, stacked.dof_axis, scratch.axes, scratch.pivots
    )
    if settings.solver == CCD:
        effector_rotations, effectors, keeps = (
            scratch.effector_rotations,
            stacked.effectors,
            goal.keeps,
        )
        rotation = pose.rotation
        for t in range(effectors.shape[0]):
            if keeps[t] != FREE:
                effector_rotations[t] = rotation[effectors[t]]
        ccd_sweep(
            scratch.axes,
            scratch.pivots,
            stacked.reach,
            stacked.sweep_order,
            state.points,
            goal,
            effector_rotations,
            theta,
            lower,
            upper,
            step,
        )
        return
    _stack_rows(stacked, goal, step, state, scratch)
    delta = scratch.delta
    if goal.level_count > 1:
        damping = settings.damping if settings.solver == DLS else 0.0
        if step != 1.0:  # the first level is held: whole Newton steps, the later ones move by step
            for i in range(scratch.row_level.shape[0]):
                if scratch.row_level[i] == 0:
                    scratch.displacement[i] /= step
        grouped = 3 * (goal.keeps.shape[0] + _oriented(goal.keeps))
        clamp_displacements(scratch.displacement, scratch.row_level, grouped, settings.longest)
        if settings.limit_mode == LIMITS_RESOLVE:
            prioritized_resolve(
                scratch.jacobian, scratch.displacement, scratch.row_level, levels, damping,
                theta, lower, upper, scratch.free, scratch.residual, scratch.change, delta,
                scratch.priority,
            )  # fmt: skip
        else:
            scratch.free[:] = True
            prioritized_update(
                scratch.jacobian, scratch.displacement, scratch.row_level, levels,
                scratch.free, damping, scratch.priority, scratch.change,
            )  # fmt: skip
            for k in range(theta.shape[0]):
                value = theta[k] + scratch.change[k]
                if settings.limit_mode == LIMITS_CLAMP:
                    value = min(max(value, lower[k]), upper[k])
                delta[k] = value - theta[k]
    elif settings.limit_mode == LIMITS_RESOLVE:
        clamp_and_resolve(
            settings.solver,
            scratch.jacobian,
            scratch.displacement,
            settings.damping,
            theta,
            lower,
            upper,
            scratch.free,
            scratch.residual,
            scratch.change,
            delta,
            scratch.work,
            state.held,
        )
    else:
        work, change, limit_mode = scratch.work, scratch.change, settings.limit_mode
        scratch.free[:] = True
        jacobian_update(
            settings.solver,
            scratch.jacobian,
            scratch.free,
            scratch.displacement,
            settings.damping,
            work.matrices,
            work.vectors,
            work.per_dof,
            work.columns,
            change,
        )
        for k in range(theta.shape[0]):
            value = theta[k] + change[k]
            if limit_mode == LIMITS_CLAMP:
                value = min(max(value, lower[k]), upper[k])
            delta[k] = value - theta[k]
    for k in range(theta.shape[0]):
        if np.isfinite(delta[k]):
            theta[k] += delta[k]


@numba.njit(cache=True, inline="always")
def _stack_rows(stacked, goal, step, state, scratch) -> None:
    """The weighted Jacobian and the displacement ``step`` times the error, in ``scratch``.

    Rows ``3t:3t+3`` are target t's position rows, times its weight; then
    three orientation rows per oriented target
    (:func:`kinematics.ik.jacobian.orientation_rows`).
    """
    jacobian, displacement, pointing = scratch.jacobian, scratch.displacement, scratch.pointing
    points, turns, rotation, effectors = (
        state.points,
        state.turns,
        state.pose.rotation,
        stacked.effectors,
    )
    targets, weights, keeps = goal.points, goal.weights, goal.keeps
    row_weights, directions = goal.row_weights, goal.directions
    stack_jacobian(scratch.axes, scratch.pivots, points, stacked.reach, stacked.slides, jacobian)
    count = points.shape[0]
    for t in range(count):
        for i in range(3):
            displacement[3 * t + i] = step * (targets[t, i] - points[t, i])
        if weights[t] != 1.0:
            for i in range(3 * t, 3 * t + 3):
                displacement[i] *= weights[t]
                for k in range(jacobian.shape[1]):
                    jacobian[i, k] *= weights[t]
    if jacobian.shape[0] == 3 * count:
        return
    row = 3 * count
    for t in range(count):
        if keeps[t] == FREE:
            continue
        x, y, z = transform(rotation[effectors[t]], directions[t])
        pointing[t, 0], pointing[t, 1], pointing[t, 2] = x, y, z
        for i in range(3):
            displacement[row + i] = step * row_weights[t] * turns[t, i]
        row += 3
    if row > 3 * count:
        orientation_rows(
            scratch.axes, stacked.reach, stacked.slides, keeps, pointing, row_weights, jacobian
        )
    if goal.balance.level != NO_BALANCE:
        balance_rows(
            scratch.axes, scratch.pivots, stacked.dof_bone, stacked.slides, goal.balance,
            scratch.moment, scratch.mass, scratch.centre, step, row, jacobian, displacement,
        )  # fmt: skip


@numba.njit(cache=True, inline="always")
def _pose_error(angles, posture, skeleton, stacked, goal, state, scratch):
    """Pose the active bones and measure how far the pose is from the targets.

    ``posture`` is ``(translation, stretch)``; the effector points and the
    orientation errors go to ``state.points`` and ``state.turns``, the
    worst error of each level of priority to ``state.level_errors`` (the
    balance task's: the centre of mass's horizontal distance from its
    point). Returns the worst of the distances and the orientation angles
    times ``goal.angle_scale``.
    """
    translation, stretch = posture
    pose, points, turns, effectors = state.pose, state.points, state.turns, stacked.effectors
    end, rotation, scratch_rotation = pose.end, pose.rotation, scratch.rotation
    targets, keeps, target_rotations, directions = (
        goal.points,
        goal.keeps,
        goal.target_rotations,
        goal.directions,
    )
    angle_scale = goal.angle_scale
    pose_bones_inlined(angles, 1.0, translation, stretch, skeleton, stacked.active, pose)
    levels, level_errors = goal.levels, state.level_errors
    level_errors[:] = 0.0
    worst = 0.0
    for t in range(effectors.shape[0]):
        total = 0.0
        for i in range(3):
            points[t, i] = end[effectors[t], i]
            total += (targets[t, i] - points[t, i]) ** 2
        distance = np.sqrt(total)
        worst = max(worst, distance)
        level_errors[levels[t]] = max(level_errors[levels[t]], distance)
        if keeps[t] != FREE:
            bone = effectors[t]
            angle = orientation_error(
                keeps[t],
                target_rotations[t],
                rotation[bone],
                directions[t],
                scratch_rotation,
                turns[t],
            )
            worst = max(worst, angle * angle_scale)
            level_errors[levels[t]] = max(level_errors[levels[t]], angle * angle_scale)
    balance = goal.balance
    if balance.level != NO_BALANCE:
        distance = mass_moments(
            pose, skeleton.parent, balance, scratch.moment, scratch.mass, scratch.centre
        )
        worst = max(worst, distance)
        level_errors[balance.level] = max(level_errors[balance.level], distance)
    return worst
