"""The compiled iteration loop of :func:`kinematics.solve_ik`, restarts and limits included.

See :mod:`kinematics.ik` for the method. Everything here works on flat
arrays in radians and file length units; the dofs solved are given by
``dof_bone``/``dof_axis`` (shape (D,)) and the targets by ``effectors``
(bone indices, shape (T,)) and ``targets`` (shape (T, 3)).
"""

from __future__ import annotations

import numba
import numpy as np

from .fk_kernel import pose_bones
from .jacobian import dof_axes, stack_jacobian
from .solvers import CCD, ccd_sweep, jacobian_update

LIMITS_OFF = 0
LIMITS_CLAMP = 1
LIMITS_RESOLVE = 2
LIMIT_CODES = {"off": LIMITS_OFF, "clamp": LIMITS_CLAMP, "on": LIMITS_RESOLVE}
"""Kernel codes of the limit modes of :data:`kinematics.ik_options.LIMIT_MODES`."""
KEEP_MARGIN = 1e-3
"""A pose is closer than the best so far when it gains this fraction of ``epsilon``."""
STALL_WINDOW = 20
"""Iterations over which a descent's rate of convergence is measured."""


@numba.njit(cache=True)
def solve_kernel(
    angles,
    translation,
    stretch,
    axis,
    order,
    dof_mask,
    parent,
    direction,
    length,
    active,
    dof_bone,
    dof_axis,
    sweep_order,
    reach,
    effectors,
    targets,
    lower,
    upper,
    solver,
    limit_mode,
    step,
    epsilon,
    max_iterations,
    damping,
    restarts,
    keep_best,
):
    """The iteration loop of :func:`kinematics.solve_ik`, compiled, restarts included.

    ``angles`` (B, 3, radians) holds the start posture on entry (its dofs are
    first clamped to ``[lower, upper]``) and the returned pose on exit: the
    last one, or with ``keep_best`` the best one when not converged. Without
    dofs (D = 0) nothing can move and no iteration is made.

    Returns
    -------
    iterations : int
        Iterations performed, restarts included.
    restarted : int
        Restarts used.
    converged : bool
    errors : ndarray, shape (iterations + 1,)
        Worst distance before the first iteration and after each one.
    best : float
        Error of the closest pose (the final one when converged).
    points : ndarray, shape (T, 3)
        Effector points of the returned pose.

    A pose counts as closer than the best so far only when it gains at least
    ``KEEP_MARGIN * epsilon``: so a solve started from its own kept result
    returns it unchanged instead of wandering through poses of practically
    equal error (no jitter in a viewer).
    """
    count = angles.shape[0]
    dofs = dof_bone.shape[0]
    targets_count = effectors.shape[0]
    rows = 3 * targets_count
    start = np.zeros((count, 3))
    end = np.zeros((count, 3))
    rotation = np.zeros((count, 3, 3))
    axes = np.empty((dofs, 3))
    pivots = np.empty((dofs, 3))
    points = np.empty((targets_count, 3))
    jacobian = np.empty((rows, dofs))
    displacement = np.empty(rows)
    residual = np.empty(rows)
    change = np.empty(dofs)
    delta = np.empty(dofs)
    free = np.empty(dofs, dtype=np.bool_)
    theta = np.empty(dofs)
    best_theta = np.empty(dofs)
    start_theta = np.empty(dofs)
    errors = np.empty(max_iterations + 1)
    for k in range(dofs):
        theta[k] = min(max(angles[dof_bone[k], dof_axis[k]], lower[k]), upper[k])
        angles[dof_bone[k], dof_axis[k]] = theta[k]
        best_theta[k] = theta[k]
        start_theta[k] = theta[k]
    spacing = roberts_spacing(dofs)

    # Everything _pose_error needs besides the angles, bundled once.
    posing = (
        translation,
        stretch,
        axis,
        order,
        dof_mask,
        parent,
        direction,
        length,
        active,
        effectors,
        targets,
        start,
        end,
        rotation,
        points,
    )
    error = _pose_error(angles, *posing)
    errors[0] = error
    best = error
    iterations = 0
    restarted = 0
    resumed = False
    descent = 0  # the iteration the current descent started from
    while error >= epsilon and iterations < max_iterations and dofs > 0:
        if (
            restarts > 0
            and not resumed
            and _stalled(errors, iterations, descent, epsilon, max_iterations)
        ):
            if restarted < restarts:
                restarted += 1
                restart_angles(start_theta, lower, upper, spacing, restarted, theta)
            else:  # the last descent stalled too: go on from the closest pose of all
                resumed = True
                theta[:] = best_theta
            descent = iterations + 1
        else:
            dof_axes(
                angles,
                axis,
                order,
                dof_mask,
                parent,
                rotation,
                start,
                dof_bone,
                dof_axis,
                axes,
                pivots,
            )
            if solver == CCD:
                ccd_sweep(
                    axes, pivots, reach, sweep_order, points, targets, theta, lower, upper, step
                )
            else:
                stack_jacobian(axes, pivots, points, reach, jacobian)
                for t in range(targets_count):
                    for i in range(3):
                        displacement[3 * t + i] = step * (targets[t, i] - points[t, i])
                if limit_mode == LIMITS_RESOLVE:
                    _clamp_and_resolve(
                        solver,
                        jacobian,
                        displacement,
                        damping,
                        theta,
                        lower,
                        upper,
                        free,
                        residual,
                        change,
                        delta,
                    )
                else:
                    free[:] = True
                    jacobian_update(solver, jacobian, free, displacement, damping, change)
                    for k in range(dofs):
                        value = theta[k] + change[k]
                        if limit_mode == LIMITS_CLAMP:
                            value = min(max(value, lower[k]), upper[k])
                        delta[k] = value - theta[k]
                for k in range(dofs):
                    if np.isfinite(delta[k]):
                        theta[k] += delta[k]
        for k in range(dofs):
            angles[dof_bone[k], dof_axis[k]] = theta[k]
        iterations += 1
        error = _pose_error(angles, *posing)
        errors[iterations] = error
        if error < best - KEEP_MARGIN * epsilon:
            best = error
            best_theta[:] = theta
    converged = error < epsilon
    if converged:
        best = error
    elif keep_best:
        for k in range(dofs):
            angles[dof_bone[k], dof_axis[k]] = best_theta[k]
        _pose_error(angles, *posing)
    return iterations, restarted, converged, errors[: iterations + 1].copy(), best, points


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


@numba.njit(cache=True)
def _pose_error(
    angles,
    translation,
    stretch,
    axis,
    order,
    dof_mask,
    parent,
    direction,
    length,
    active,
    effectors,
    targets,
    start,
    end,
    rotation,
    points,
):
    """Pose the active bones, copy the effector points, return the worst distance."""
    pose_bones(
        angles,
        1.0,
        translation,
        stretch,
        axis,
        order,
        dof_mask,
        parent,
        direction,
        length,
        active,
        start,
        end,
        rotation,
    )
    worst = 0.0
    for t in range(effectors.shape[0]):
        total = 0.0
        for i in range(3):
            points[t, i] = end[effectors[t], i]
            total += (targets[t, i] - points[t, i]) ** 2
        worst = max(worst, np.sqrt(total))
    return worst


@numba.njit(cache=True)
def _clamp_and_resolve(
    solver, jacobian, displacement, damping, theta, lower, upper, free, residual, change, delta
):
    """Angle changes ``delta`` that respect the limits, by the clamping loop.

    Solve for the free dofs; every free dof whose new angle would cross a
    limit is put on it and taken out; what the taken-out dofs achieve is
    subtracted from the displacement and the rest is solved again, until no
    free dof crosses (at most D + 1 solves).
    """
    rows, dofs = jacobian.shape
    free[:] = True
    delta[:] = 0.0
    for _ in range(dofs + 1):
        for i in range(rows):
            value = displacement[i]
            for k in range(dofs):
                if not free[k]:
                    value -= jacobian[i, k] * delta[k]
            residual[i] = value
        jacobian_update(solver, jacobian, free, residual, damping, change)
        crossed = False
        for k in range(dofs):
            if not free[k]:
                continue
            value = theta[k] + change[k]
            if value < lower[k]:
                delta[k] = lower[k] - theta[k]
            elif value > upper[k]:
                delta[k] = upper[k] - theta[k]
            else:
                delta[k] = change[k]
                continue
            free[k] = False
            crossed = True
        if not crossed:
            return
