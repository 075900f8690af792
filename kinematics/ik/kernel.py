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

from ..core.fk_kernel import PoseArrays, pose_bones_inlined
from ..core.rotation_kernel import transform
from .ccd import ccd_sweep
from .codes import CCD, FREE, LIMITS_CLAMP, LIMITS_RESOLVE
from .jacobian import dof_axes, orientation_rows, stack_jacobian
from .linalg import Workspace, workspace
from .rules import clamp_and_resolve, jacobian_update
from .target import orientation_error

KEEP_MARGIN = 1e-3
"""A pose is closer than the best so far when it gains this fraction of ``epsilon``."""
STALL_WINDOW = 20
"""Iterations over which a descent's rate of convergence is measured."""


STARTED = 0
ITERATIONS = 1
RESTARTED = 2
RESUMED = 3
DESCENT = 4
FINISHED = 5
"""Places in a solve's ``counters`` (int64, shape (6,)): begun, iterations done, restarts
used, gone back to the best pose after the last restart, the iteration the current
descent started from, finished."""
ERROR = 0
BEST = 1
"""Places in a solve's ``scores`` (float64, shape (2,)): the current and the best error."""


class TargetArrays(NamedTuple):
    """The targets of a solve as the kernel takes them (T targets).

    Attributes
    ----------
    points : ndarray, shape (T, 3)
        Target points, file length units.
    weights : ndarray, shape (T,)
        Factor of each target's position rows.
    keeps : ndarray of int64, shape (T,)
        :data:`kinematics.ik.target.KEEP_CODES` code of each target, ``FREE``
        without rotation.
    target_rotations : ndarray, shape (T, 3, 3)
        Target rotations (the identity where ``FREE``).
    row_weights : ndarray, shape (T,)
        Factor of each target's orientation rows, length units per radian.
    directions : ndarray, shape (T, 3)
        Rest directions of the effector bones.
    angle_scale : float
        Length units per radian of orientation error in the error that
        decides convergence: ``epsilon`` over the angle tolerance, so that
        an orientation error counts as below ``epsilon`` exactly when it is
        below the tolerance.
    """

    points: np.ndarray
    weights: np.ndarray
    keeps: np.ndarray
    target_rotations: np.ndarray
    row_weights: np.ndarray
    directions: np.ndarray
    angle_scale: float


class SolveState(NamedTuple):
    """The arrays a solve keeps between calls of :func:`solve_kernel` (:func:`solve_state`).

    Attributes
    ----------
    theta, best_theta, start_theta : ndarray, shape (D,)
        The dof angles now, of the best pose and at the start, radians.
    errors : ndarray, shape (max_iterations + 1,)
        The error history.
    counters : ndarray of int64, shape (6,)
        See :data:`ITERATIONS`.
    scores : ndarray, shape (2,)
        See :data:`ERROR`.
    pose : kinematics.core.fk_kernel.PoseArrays
        The posed bones of the current pose, arrays of shape (B, ...).
    points : ndarray, shape (T, 3)
        Its effector points.
    turns : ndarray, shape (T, 3)
        Its orientation errors (:func:`kinematics.ik.target.orientation_error`),
        rotation vectors, radians; rows of targets without rotation unused.
    held : ndarray of bool, shape (D,)
        The dofs clamp-and-resolve took out in the last iteration
        (:func:`kinematics.ik.rules.clamp_and_resolve`).
    """

    theta: np.ndarray
    best_theta: np.ndarray
    start_theta: np.ndarray
    errors: np.ndarray
    counters: np.ndarray
    scores: np.ndarray
    pose: PoseArrays
    points: np.ndarray
    turns: np.ndarray
    held: np.ndarray


def solve_state(bones: int, dofs: int, targets: int, max_iterations: int) -> SolveState:
    """A new, zeroed :class:`SolveState` for B bones, D dofs, T targets."""
    return SolveState(
        np.zeros(dofs),
        np.zeros(dofs),
        np.zeros(dofs),
        np.zeros(max_iterations + 1),
        np.zeros(6, dtype=np.int64),
        np.zeros(2),
        PoseArrays(np.zeros((bones, 3)), np.zeros((bones, 3)), np.zeros((bones, 3, 3))),
        np.zeros((targets, 3)),
        np.zeros((targets, 3)),
        np.zeros(dofs, dtype=np.bool_),
    )


class SolveSettings(NamedTuple):
    """The options of a solve as the kernel takes them.

    Attributes
    ----------
    solver : int
        :data:`kinematics.ik.rules.SOLVERS` code.
    limit_mode : int
        :data:`LIMIT_CODES` code.
    step, epsilon : float
        As :func:`kinematics.solve_ik` takes them (epsilon in file length units).
    max_iterations, restarts : int
    damping : float
        Damped least squares lambda, file length units.
    keep_best : bool
        Return the closest pose when not converged (``on_failure="keep"``).
    """

    solver: int
    limit_mode: int
    step: float
    epsilon: float
    max_iterations: int
    restarts: int
    damping: float
    keep_best: bool


class _Scratch(NamedTuple):
    """Work arrays of one :func:`solve_kernel` call (:func:`_scratch`), D dofs, T targets, M rows.

    ``axes``, ``pivots`` (D, 3) of the dofs; ``jacobian`` (M, D),
    ``displacement`` and ``residual`` (M,); ``change``, ``delta`` (D,) angle
    changes, radians; ``free`` (D,) bool; ``pointing`` (T, 3) the effector
    bones' directions; ``effector_rotations`` (T, 3, 3) for CCD; ``work`` a
    :class:`kinematics.ik.linalg.Workspace`; ``spacing`` (D,) of the restarts
    (:func:`roberts_spacing`); ``rotation`` (3, 3) for the orientation error.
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


@numba.njit(cache=True)
def _scratch(dofs, keeps):
    """The :class:`_Scratch` of a solve of ``dofs`` dofs and targets of ``keeps`` codes (T,)."""
    targets = keeps.shape[0]
    oriented = 0
    for t in range(targets):
        if keeps[t] != FREE:
            oriented += 1
    rows = 3 * (targets + oriented)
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
    scratch = _scratch(dofs, goal.keeps)
    posture = (translation, stretch)
    if counters[FINISHED]:
        return True
    if not counters[STARTED]:
        dof_bone, dof_axis = stacked.dof_bone, stacked.dof_axis
        for k in range(dofs):
            theta[k] = min(max(angles[dof_bone[k], dof_axis[k]], lower[k]), upper[k])
        _set_dofs(angles, stacked, theta)
        best_theta[:] = theta
        state.start_theta[:] = theta
        scores[ERROR] = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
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
            and _stalled(errors, iterations, descent, epsilon, max_iterations)
        ):
            if restarted < restarts:
                restarted += 1
                restart_angles(state.start_theta, lower, upper, scratch.spacing, restarted, theta)
            else:  # the last descent stalled too: go on from the closest pose of all
                resumed = True
                theta[:] = best_theta
            descent = iterations + 1
        else:
            _update(angles, skeleton, stacked, goal, lower, upper, settings, state, scratch)
        _set_dofs(angles, stacked, theta)
        iterations += 1
        error = _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
        errors[iterations] = error
        if error < best - KEEP_MARGIN * epsilon:
            best = error
            best_theta[:] = theta
    counters[ITERATIONS], counters[RESTARTED] = iterations, restarted
    counters[RESUMED], counters[DESCENT] = 1 if resumed else 0, descent
    scores[ERROR], scores[BEST] = error, best
    if error >= epsilon and iterations < max_iterations and dofs > 0:
        return False
    counters[FINISHED] = 1
    if error < epsilon:
        scores[BEST] = error
    elif settings.keep_best:
        _set_dofs(angles, stacked, best_theta)
        _pose_error(angles, posture, skeleton, stacked, goal, state, scratch)
    return True


@numba.njit(cache=True, inline="always")
def _set_dofs(angles, stacked, theta) -> None:
    """Write ``theta`` (D,) into the stacked dofs of ``angles`` (B, 3), radians."""
    dof_bone, dof_axis = stacked.dof_bone, stacked.dof_axis
    for k in range(theta.shape[0]):
        angles[dof_bone[k], dof_axis[k]] = theta[k]


@numba.njit(cache=True, inline="always")
def _update(angles, skeleton, stacked, goal, lower, upper, settings, state, scratch) -> None:
    """One iteration's change of ``state.theta``: a CCD sweep or a Jacobian rule's step."""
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
            settings.step,
        )
        return
    _stack_rows(stacked, goal, settings.step, state, scratch)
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
    stack_jacobian(scratch.axes, scratch.pivots, points, stacked.reach, jacobian)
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
    orientation_rows(scratch.axes, stacked.reach, keeps, pointing, row_weights, jacobian)


@numba.njit(cache=True)
def _stalled(errors, iterations, descent, epsilon, max_iterations):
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
