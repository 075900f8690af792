"""Inverse kinematics: bend chains of bones so that their effectors reach targets.

Per iteration, for the effector points p_t of all (chain, target) pairs at
once (Buss 2004, "Introduction to inverse kinematics with Jacobian transpose,
pseudoinverse and damped least squares methods")::

    V      = target - p              (stacked, shape (3 T,))   stop when max_t |V_t| < epsilon
    J      = exact stacked Jacobian  (kinematics.jacobian)
    dtheta = rule(J, step · V)       (kinematics.solvers: pinv, dls, transpose, sdls)
    theta += dtheta                   radians; then the joint limits

or, for ``ccd``, one sweep of cyclic coordinate descent (Wang and Chen 1991).

Restarts. Every one of these rules is a local descent, and a chain whose
dofs meet their limits can settle in a constrained local minimum: a pose
where the dofs on limits would have to leave their range to get closer and
the free ones cannot. A descent has stalled when, shrinking at the rate of
its last ``STALL_WINDOW`` iterations, the error would not get below
``epsilon`` within the iterations left (a crawl that will arrive in time
goes on). Then, while ``restarts`` remain, the next iteration moves every dof
halfway from its start angle to a point of its range (the range's centre
first, then the points of Roberts' low-discrepancy sequence; the range is cut
to the start angle ± pi) and the descent goes on from there. The points are
fixed, so a solve is deterministic; ``restarts=0`` is the seed's single
descent. When the last restart's descent stalls as well, the solve goes on
from the closest pose found, to the end. Each restart, and that return,
takes one iteration; iterations and the budget ``max_iterations`` count over
all descents.

Joint limits, ``limits=``:

- ``True``: clamp and resolve. A dof whose update would cross its limit is set
  on the limit and removed from the Jacobian, the part of the displacement it
  achieved is subtracted, and the step is solved again with the remaining
  dofs, until no free dof crosses (Baerlocher and Boulic 2004 call this the
  clamping loop).
- ``"clamp"``: the seed's plain clamp of every angle after the update.
- ``False``: limits ignored.

With limits on, dofs that start outside their limits are first clamped, and
no returned angle lies outside its limit. CCD clamps each dof as it turns it,
so ``True`` and ``"clamp"`` are the same there.

A dof of a chain also moves the effectors of the other chains that lie below
it, and the stacked Jacobian has those entries, so chains may share bones.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from .chain import Chain, chain_dofs, sweep_order
from .fk_kernel import pose_bones
from .jacobian import dof_axes, stack_jacobian
from .motion import Posture
from .skeleton import Skeleton
from .solvers import CCD, SOLVERS, ccd_sweep, jacobian_update

LIMITS_OFF = 0
LIMITS_CLAMP = 1
LIMITS_RESOLVE = 2
FAILURE_POLICIES = ("revert", "keep")
KEEP_MARGIN = 1e-3
"""A pose is closer than the best so far when it gains this fraction of ``epsilon``."""
STALL_WINDOW = 20
"""Iterations over which a descent's rate of convergence is measured."""


@dataclass(eq=False)
class IKResult:
    """The outcome of :func:`solve_ik`.

    Attributes
    ----------
    posture : Posture
        The solved posture (a new object, the input's unit). On failure with
        ``on_failure="revert"`` an unchanged copy of the input; with
        ``"keep"`` the posture of least error found.
    converged : bool
        Whether every effector came within ``epsilon`` of its target.
    iterations : int
        Iterations performed (0 when the effectors already were on target),
        restarts included.
    restarts : int
        How many times a stalled descent started again (see the module docstring).
    error : float
        Worst distance over the targets of the closest pose the solver
        reached (the returned one unless reverted; the final one when
        converged), file length units.
    errors : ndarray, shape (iterations + 1,)
        Worst distance before the first iteration and after each one.
    seconds : float
        Wall-clock time of the call.
    effectors : ndarray, shape (T, 3)
        Effector end points in ``posture``, one row per target.
    """

    posture: Posture
    converged: bool
    iterations: int
    restarts: int
    error: float
    errors: np.ndarray
    seconds: float
    effectors: np.ndarray


def solve_ik(
    skeleton: Skeleton,
    posture: Posture,
    targets,
    solver: str = "pinv",
    step: float = 0.1,
    epsilon: float = 1e-3,
    max_iterations: int = 1000,
    limits: bool | str = True,
    on_failure: str = "revert",
    damping: float = 0.25,
    restarts: int = 4,
) -> IKResult:
    """Move the chains' dofs so that each effector reaches its target.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
        Starting posture; never modified.
    targets : sequence of (Chain, array_like of shape (3,))
        Chains with the world point (file length units) each effector's end
        should reach. All pairs are solved together.
    solver : {"pinv", "dls", "transpose", "ccd", "sdls"}
        Pseudo-inverse by SVD (the seed's method), damped least squares,
        Jacobian transpose, cyclic coordinate descent, or selectively damped
        least squares (see :mod:`kinematics.solvers`).
    step : float
        Fraction of the solver's update applied per iteration, > 0: the
        Jacobian rules solve for ``step`` times the error; CCD turns each dof
        by ``step`` times its best angle.
    epsilon : float
        Convergence distance, file length units, > 0.
    max_iterations : int
        At least 1.
    limits : {True, "clamp", False}
        Clamp-and-resolve, plain clamp after the update, or no limits.
    on_failure : {"revert", "keep"}
        When not converged: return the input posture, or the closest pose found.
    damping : float
        Damped least squares lambda, file length units, > 0 (``dls`` only).
        It trades accuracy near singularities for stability (Buss 2004,
        section 5) and depends on the skeleton's scale; 0.25 suits bones of a
        few units, as in the CMU skeletons.
    restarts : int
        At most this many new starts when a descent stalls short of the
        targets, >= 0 (see the module docstring); 0 is the seed's method.

    Returns
    -------
    result : IKResult

    Raises
    ------
    ValueError
        For a non-finite target or posture, a chain of another skeleton, or a
        parameter out of range.
    """
    started = time.perf_counter()
    solver_code = check_choice("solver", solver, SOLVERS)
    limit_mode = check_limits(limits)
    check_choice("on_failure", on_failure, FAILURE_POLICIES)
    check_positive("step", step)
    check_positive("epsilon", epsilon)
    check_positive("damping", damping)
    max_iterations = check_count("max_iterations", max_iterations, 1)
    restarts = check_count("restarts", restarts, 0)
    chains, points = check_targets(skeleton, targets)
    check_posture(skeleton, posture)

    dof_bone, dof_axis, limits_of_dofs, effectors, reach, active, order = stack_chains(
        skeleton, chains
    )
    if limit_mode == LIMITS_OFF:
        limits_of_dofs = np.full(limits_of_dofs.shape, np.inf) * [-1.0, 1.0]
    scale = math.pi / 180.0 if posture.degrees else 1.0
    angles = np.asarray(posture.angles, dtype=np.float64) * scale
    start_theta = angles[dof_bone, dof_axis]

    iterations, restarted, converged, errors, best, reached = solve_kernel(
        angles,
        np.ascontiguousarray(posture.translation, dtype=np.float64),
        np.ascontiguousarray(posture.stretch, dtype=np.float64),
        skeleton.axis,
        skeleton.rotation_order,
        skeleton.dof_mask,
        skeleton.parent,
        skeleton.direction,
        skeleton.length,
        active,
        dof_bone,
        dof_axis,
        order,
        reach,
        effectors,
        points,
        limits_of_dofs[:, 0].copy(),
        limits_of_dofs[:, 1].copy(),
        solver_code,
        limit_mode,
        float(step),
        float(epsilon),
        max_iterations,
        float(damping),
        restarts,
        on_failure == "keep",
    )
    result = posture.copy()
    if converged or on_failure == "keep":
        theta = angles[dof_bone, dof_axis]
        moved = theta != start_theta
        result.angles[dof_bone[moved], dof_axis[moved]] = theta[moved] / scale
    else:
        reached = effector_points(skeleton, posture, active, effectors, scale)
    return IKResult(
        posture=result,
        converged=bool(converged),
        iterations=int(iterations),
        restarts=int(restarted),
        error=float(best),
        errors=errors,
        seconds=time.perf_counter() - started,
        effectors=reached,
    )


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
    """The iteration loop of :func:`solve_ik`, compiled, restarts included.

    ``angles`` (B, 3, radians) holds the start on entry (its dofs are first
    clamped to ``[lower, upper]``) and the returned pose
    on exit: the last one, or with ``keep_best`` the best one when not
    converged. Returns ``(iterations, converged, errors, best, points)`` with
    ``errors`` of shape (iterations + 1,), ``best`` the error of the closest
    pose (the final one when converged) and the effector points (T, 3) of
    the returned pose. A pose counts as closer than the best so far only
    when it gains at least ``KEEP_MARGIN * epsilon``: so a solve started from
    its own kept result returns it unchanged instead of wandering through
    poses of practically equal error (no jitter in a viewer).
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
    while error >= epsilon and iterations < max_iterations:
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


def stack_chains(skeleton: Skeleton, chains: list[Chain]):
    """The dofs and index arrays of several chains solved together.

    Returns
    -------
    dof_bone, dof_axis : ndarray of int, shape (D,)
        The union of the chains' dofs in :func:`kinematics.chain.chain_dofs` order.
    limits : ndarray, shape (D, 2)
        Radians.
    effectors : ndarray of int, shape (T,)
    reach : ndarray of bool, shape (T, D)
        Whether each dof's bone is effector t or above it.
    active : ndarray of int, shape (K,)
        Bones to pose: the effectors and their ancestors, ascending.
    sweep_order : ndarray of int, shape (D,)
        CCD's visiting order.
    """
    if len(chains) == 1:
        chain = chains[0]
        reach = np.ones((1, chain.num_dofs), dtype=np.bool_)
        effectors = np.array([chain.effector_index], dtype=np.intp)
        return (
            chain.dof_bone,
            chain.dof_axis,
            chain.dof_limits,
            effectors,
            reach,
            chain.support,
            chain.sweep_order,
        )
    effectors = np.array([chain.effector_index for chain in chains], dtype=np.intp)
    movable = np.zeros(skeleton.num_bones, dtype=np.bool_)
    for chain in chains:
        movable[chain.bones] = True
    dof_bone, dof_axis = chain_dofs(skeleton, np.flatnonzero(movable))
    above = skeleton.ancestry[effectors] > 0.0
    reach = np.ascontiguousarray(above[:, dof_bone])
    limits = np.ascontiguousarray(skeleton.limits[dof_bone, dof_axis])
    return (
        dof_bone,
        dof_axis,
        limits,
        effectors,
        reach,
        np.flatnonzero(above.any(axis=0)),
        sweep_order(dof_bone),
    )


def effector_points(
    skeleton: Skeleton, posture: Posture, active, effectors, scale: float
) -> np.ndarray:
    """End points, shape (T, 3), of bones ``effectors`` in ``posture`` (serial FK of ``active``)."""
    count = skeleton.num_bones
    start, end, rotation = np.zeros((count, 3)), np.zeros((count, 3)), np.zeros((count, 3, 3))
    pose_bones(
        np.asarray(posture.angles, dtype=np.float64),
        scale,
        np.ascontiguousarray(posture.translation, dtype=np.float64),
        np.ascontiguousarray(posture.stretch, dtype=np.float64),
        skeleton.axis,
        skeleton.rotation_order,
        skeleton.dof_mask,
        skeleton.parent,
        skeleton.direction,
        skeleton.length,
        active,
        start,
        end,
        rotation,
    )
    return end[effectors]


def check_choice(name: str, value, choices):
    """``choices[value]`` (or ``value`` for a tuple); ``ValueError`` listing them otherwise."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
    return choices[value] if isinstance(choices, dict) else value


def check_limits(limits) -> int:
    """The limit mode code for ``limits`` in ``{True, "clamp", False}``."""
    if isinstance(limits, (bool, np.bool_)):
        return LIMITS_RESOLVE if limits else LIMITS_OFF
    if limits == "clamp":
        return LIMITS_CLAMP
    raise ValueError(f"limits must be True, 'clamp' or False; got {limits!r}")


def check_positive(name: str, value) -> None:
    """``ValueError`` unless ``value`` is a finite real number > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number > 0; got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0; got {value!r}")


def check_count(name: str, value, least: int) -> int:
    """``value`` as an int; ``ValueError`` unless it is an integer >= ``least``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    return int(value)


def check_targets(skeleton: Skeleton, targets) -> tuple[list[Chain], np.ndarray]:
    """The chains and target points, shape (T, 3), of ``[(chain, xyz), ...]``."""
    try:
        pairs = list(targets)
    except TypeError:
        raise ValueError("targets must be a sequence of (chain, xyz) pairs") from None
    if not pairs:
        raise ValueError("targets must hold at least one (chain, xyz) pair")
    chains = []
    points = np.empty((len(pairs), 3))
    for i, pair in enumerate(pairs):
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2 and isinstance(pair[0], Chain)):
            raise ValueError(f"target {i} must be a (chain, xyz) pair; got {pair!r}")
        chain, point = pair
        if chain.bone_names is not skeleton.bone_names and chain.bone_names != skeleton.bone_names:
            raise ValueError(f"chain {chain} belongs to another skeleton")
        try:
            point = np.asarray(point, dtype=np.float64)
        except (TypeError, ValueError):
            point = np.empty(0)
        if point.shape != (3,) or not np.isfinite(point).all():
            raise ValueError(
                f"target {i} for chain {chain} must be 3 finite numbers; got {pair[1]!r}"
            )
        chains.append(chain)
        points[i] = point
    return chains, points


def check_posture(skeleton: Skeleton, posture: Posture) -> None:
    """``ValueError`` unless ``posture`` has the skeleton's shape and finite values."""
    count = skeleton.num_bones
    if not isinstance(posture, Posture):
        raise ValueError(f"posture must be a Posture; got {type(posture).__name__}")
    if posture.angles.shape != (count, 3) or posture.translation.shape != (count, 3):
        raise ValueError(f"posture arrays must have shape ({count}, 3) for this skeleton")
    if not (np.isfinite(posture.angles).all() and np.isfinite(posture.translation).all()):
        raise ValueError("posture holds non-finite values")
