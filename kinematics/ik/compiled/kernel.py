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

from ...core.fk_kernel import pose_bones_inlined
from ...core.rotation_kernel import transform
from ..balance import NO_BALANCE, balance_rows, mass_moments
from ..codes import CCD, FREE, LIMITS_CLAMP, LIMITS_RESOLVE, SLIDE
from ..jacobian import dof_axes, orientation_rows, stack_jacobian
from ..target import orientation_error
from .bundles import BEST, DESCENT, ERROR, FINISHED, ITERATIONS, RESTARTED, RESUMED, STARTED
from .bundles import named as named_bundles
from .ccd import ccd_sweep
from .linalg import Workspace, workspace
from .priority import closer_levels, levelled_step
from .restarts import restart_angles, roberts_spacing, stalled
from .rules import clamp_and_resolve, jacobian_update

KEEP_MARGIN = 1e-3
"""A pose is closer than the best so far when it gains this fraction of ``epsilon``."""
POLISH_ITERATIONS = 20
"""Most Newton steps that make the first level of priority exact once a solve is over."""


class _Scratch(NamedTuple):
    """Work arrays of one :func:`solve_kernel` call (:func:`_scratch`), D dofs, T targets, M rows.

    ``frames`` (B, 3, 3) the dofs' bones' frames (:func:`dof_axes`); ``axes``, ``pivots``
    (D, 3) of the dofs; ``jacobian`` (M, D),
    ``displacement`` and ``residual`` (M,); ``change``, ``delta`` (D,) angle
    changes, radians; ``free`` (D,) bool; ``pointing`` (T, 3) the effector
    bones' directions; ``effector_rotations`` (T, 3, 3) for CCD; ``work`` a
    :class:`kinematics.ik.compiled.linalg.Workspace`; ``spacing`` (D,) of the restarts
    (:func:`roberts_spacing`); ``rotation`` (3, 3) for the orientation error.
    The rows M are the targets' (3 each, 3 more per oriented one) and, with
    a balance, its two.
    """

    frames: np.ndarray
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


@numba.njit(cache=True)
def _scratch(bones, dofs, keeps, balance):
    """The :class:`_Scratch` of a solve of ``bones`` bones, ``dofs`` dofs, targets of ``keeps``
    codes, with a ``balance`` (bool) or not."""
    targets, rows = keeps.shape[0], 2 if balance else 0
    for keep in keeps:
        rows += 3 if keep == FREE else 6
    return _Scratch(
        np.empty((bones, 3, 3)),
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
    )


@numba.njit(cache=True)
def solve_kernel(
    angles,
    translation,
    stretch,
    skeleton,
    stacked,
    goal,
    levels,
    lower,
    upper,
    settings,
    state,
    budget,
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
    levels : kinematics.ik.compiled.bundles.LevelArrays
        The levels of priority; with one (``levels.count`` 1) the loop is
        the weighted solve of all targets and never reads the bundle.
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

    The bundles come as plain tuples, which numba's dispatcher types faster,
    and are named again here (:func:`kinematics.ik.compiled.bundles.named`).
    """
    skeleton, stacked, goal, levels, settings, state = named_bundles(
        skeleton, stacked, goal, levels, settings, state
    )
    return _solve(
        angles, translation, stretch, skeleton, stacked, goal, levels, lower, upper, settings,
        state, budget, False,
    )  # fmt: skip


@numba.njit(cache=True)
def solve_levels_kernel(
    angles,
    translation,
    stretch,
    skeleton,
    stacked,
    goal,
    levels,
    lower,
    upper,
    settings,
    state,
    budget,
):
    """:func:`solve_kernel` in levels of strict priority: several (``levels.count`` > 1) or a
    balance.

    The same loop, compiled apart with its levelled steps (:func:`_levelled_update`),
    level errors and polish, so that the one-level loop carries none of them.
    """
    skeleton, stacked, goal, levels, settings, state = named_bundles(
        skeleton, stacked, goal, levels, settings, state
    )
    return _solve(
        angles, translation, stretch, skeleton, stacked, goal, levels, lower, upper, settings,
        state, budget, True,
    )  # fmt: skip


@numba.njit(cache=True, inline="always")
def _solve(
    angles,
    translation,
    stretch,
    skeleton,
    stacked,
    goal,
    levels,
    lower,
    upper,
    settings,
    state,
    budget,
    levelled,
):
    """The loop of :func:`solve_kernel` (``levelled`` False) and :func:`solve_levels_kernel`.

    ``levelled`` is a constant at each of the two call sites, so that the
    compiler drops the other kind's branches from each loop.
    """
    theta, best_theta, errors = state.theta, state.best_theta, state.errors
    counters, scores = state.counters, state.scores
    dofs = theta.shape[0]
    scratch = _scratch(angles.shape[0], dofs, goal.keeps, levels.balance.level != NO_BALANCE)
    posture = (translation, stretch)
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
        if levelled:
            scores[ERROR] = max(scores[ERROR], level_errors(skeleton, goal, levels, state))
            levels.best[:] = levels.errors
        scores[BEST] = scores[ERROR]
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
        elif levelled:
            _levelled_update(
                angles, skeleton, stacked, goal, levels, lower, upper, settings, state, scratch,
                settings.step, levels.count,
            )  # fmt: skip
        else:
            _update(angles, skeleton, stacked, goal, lower, upper, settings, state, scratch)
        _set_dofs(angles, translation, stacked, theta)
        iterations += 1
        error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
        if levelled:
            error = max(error, level_errors(skeleton, goal, levels, state))
            closer = closer_levels(levels.errors, levels.best, epsilon, KEEP_MARGIN)
        else:
            closer = error < best - KEEP_MARGIN * epsilon
        errors[iterations] = error
        if closer:
            best = error
            best_theta[:] = theta
            if levelled:
                levels.best[:] = levels.errors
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
    if levelled and (error < epsilon or settings.keep_best) and dofs > 0:
        if error >= epsilon:
            theta[:] = best_theta
        scores[BEST] = _polish(
            angles, posture, skeleton, stacked, goal, levels, lower, upper, settings, state, scratch
        )
        levels.best[:] = levels.errors
    return True


@numba.njit(cache=True)
def _polish(
    angles, posture, skeleton, stacked, goal, levels, lower, upper, settings, state, scratch
):
    """Newton steps on the first level alone, down to ``settings.exact``.

    The steps take whole displacements (step 1) of the first level's rows
    and respect the limits; the other levels go along. At most
    :data:`POLISH_ITERATIONS`, and a step that does not bring the first
    level closer is undone and ends them. Returns the error of the pose
    reached (its level errors in ``levels.errors``).
    """
    translation, theta = posture[0], state.theta
    kept = theta.copy()
    error = _levelled_error(angles, posture, skeleton, stacked, goal, levels, state, scratch)
    for _ in range(POLISH_ITERATIONS):
        first = levels.errors[0]
        if not first > settings.exact:
            break
        kept[:] = theta
        _levelled_update(
            angles, skeleton, stacked, goal, levels, lower, upper, settings, state, scratch, 1.0, 1
        )
        _set_dofs(angles, translation, stacked, theta)
        error = _levelled_error(angles, posture, skeleton, stacked, goal, levels, state, scratch)
        if not levels.errors[0] < first:
            theta[:] = kept
            _set_dofs(angles, translation, stacked, theta)
            error = _levelled_error(
                angles, posture, skeleton, stacked, goal, levels, state, scratch
            )
            break
    return error


@numba.njit(cache=True)
def _levelled_error(angles, posture, skeleton, stacked, goal, levels, state, scratch):
    """:func:`_pose_error` and :func:`level_errors` of a pose: the worst over both."""
    error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
    return max(error, level_errors(skeleton, goal, levels, state))


@numba.njit(cache=True)
def level_errors(skeleton, goal, levels, state) -> float:
    """The worst error of each level of priority, into ``levels.errors`` (L,).

    From the effector points and orientation errors :func:`_pose_error` has
    just measured (``state.points``, ``state.turns``, whose norms are the
    angles); the balance task's is the centre of mass's horizontal distance
    from its point (:func:`kinematics.ik.balance.mass_moments`, which also
    leaves the masses and moments its rows need in ``levels``). Returns the
    balance's error (0 without one).
    """
    errors, points, turns = levels.errors, state.points, state.turns
    targets, keeps, of_target = goal.points, goal.keeps, levels.levels
    errors[:] = 0.0
    for t in range(keeps.shape[0]):
        level = of_target[t]
        total = 0.0
        for i in range(3):
            total += (targets[t, i] - points[t, i]) ** 2
        errors[level] = max(errors[level], np.sqrt(total))
        if keeps[t] != FREE:
            angle = np.sqrt(turns[t, 0] ** 2 + turns[t, 1] ** 2 + turns[t, 2] ** 2)
            errors[level] = max(errors[level], angle * goal.angle_scale)
    balance = levels.balance
    if balance.level == NO_BALANCE:
        return 0.0
    distance = mass_moments(
        state.pose, skeleton.parent, balance, levels.moment, levels.mass, levels.centre
    )
    errors[balance.level] = max(errors[balance.level], distance)
    return distance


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
def _update(angles, skeleton, stacked, goal, lower, upper, settings, state, scratch) -> None:
    """One iteration's change of ``state.theta``: a CCD sweep or a Jacobian rule's step."""
    step = settings.step
    theta, pose = state.theta, state.pose
    dof_axes(
        angles, skeleton, pose, stacked.dof_bone, stacked.dof_axis, scratch.frames, scratch.axes,
        scratch.pivots,
    )  # fmt: skip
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
    if settings.limit_mode == LIMITS_RESOLVE:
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
    _apply(theta, delta)


@numba.njit(cache=True, inline="always")
def _apply(theta, delta) -> None:
    """``theta += delta`` (D,), radians, where the change is finite."""
    for k in range(theta.shape[0]):
        if np.isfinite(delta[k]):
            theta[k] += delta[k]


@numba.njit(cache=True)
def _levelled_update(
    angles, skeleton, stacked, goal, levels, lower, upper, settings, state, scratch, step, count
) -> None:
    """One iteration's change of ``state.theta`` in levels of strict priority.

    The rows of the first ``count`` levels are solved
    (:func:`kinematics.ik.compiled.priority.levelled_step`):
    the first asks for its whole error (it holds what it has: pins drift only
    by the curvature of the later levels' steps), the later ones ``step``
    times theirs.
    """
    dof_axes(
        angles, skeleton, state.pose, stacked.dof_bone, stacked.dof_axis, scratch.frames,
        scratch.axes, scratch.pivots,
    )  # fmt: skip
    _stack_rows(stacked, goal, step, state, scratch)
    balance = levels.balance
    if balance.level != NO_BALANCE:
        row = 3 * (goal.keeps.shape[0] + _oriented(goal.keeps))
        balance_rows(
            scratch.axes, scratch.pivots, stacked.dof_bone, stacked.slides, balance,
            levels.moment, levels.mass, levels.centre, step, row, scratch.jacobian,
            scratch.displacement,
        )  # fmt: skip
    levelled_step(state.theta, lower, upper, goal.keeps, levels, settings, scratch, step, count)
    _apply(state.theta, scratch.delta)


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


@numba.njit(cache=True, inline="always")
def _pose_error(angles, posture, skeleton, stacked, goal, state, scratch):
    """Pose the active bones and measure how far the pose is from the targets.

    ``posture`` is ``(translation, stretch)``; the effector points and the
    orientation errors go to ``state.points`` and ``state.turns``. Returns
    the worst of the distances and the orientation angles times
    ``goal.angle_scale``.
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
    worst = 0.0
    for t in range(effectors.shape[0]):
        total = 0.0
        for i in range(3):
            points[t, i] = end[effectors[t], i]
            total += (targets[t, i] - points[t, i]) ** 2
        worst = max(worst, np.sqrt(total))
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
    return worst
