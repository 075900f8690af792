"""The arrays the compiled IK loop takes and keeps, bundled by subject.

:func:`kinematics.ik.compiled.kernel.solve_kernel` takes the targets
(:class:`TargetArrays`), the options (:class:`SolveSettings`) and what a
solve keeps between its calls (:class:`SolveState`), besides the skeleton's
and the chains' bundles (:class:`kinematics.core.fk_kernel.SkeletonArrays`,
:class:`kinematics.ik.chain.StackedChains`). It takes them as plain tuples,
which numba's dispatcher types faster (:func:`plain_levels`,
:func:`plain_state`), and names them again inside (:func:`named_levels`,
:func:`named_state`).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ...core.fk_kernel import PoseArrays, SkeletonArrays
from ..balance import BalanceArrays
from ..chain import StackedChains
from .linalg import Workspace
from .priority import PriorityWork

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
        (:func:`kinematics.ik.compiled.rules.clamp_and_resolve`).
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
        :data:`kinematics.ik.compiled.rules.SOLVERS` code.
    limit_mode : int
        :data:`LIMIT_CODES` code.
    step, epsilon : float
        As :func:`kinematics.solve_ik` takes them (epsilon in file length units).
    max_iterations, restarts : int
    damping : float
        Damped least squares lambda, file length units.
    keep_best : bool
        Return the closest pose when not converged (``on_failure="keep"``).
    exact : float
        With levels of priority, the error, file length units, to which the
        first level is polished once the solve is over
        (:func:`kinematics.ik.compiled.kernel.solve_kernel`).
    longest : float
        With levels of priority, the longest move, file length units, a
        later level's target asks for in one iteration
        (:func:`kinematics.ik.compiled.priority.clamp_displacements`).
    """

    solver: int
    limit_mode: int
    step: float
    epsilon: float
    max_iterations: int
    restarts: int
    damping: float
    keep_best: bool
    exact: float
    longest: float


class LevelArrays(NamedTuple):
    """The levels of strict priority of a solve, and what solving in them keeps and works in.

    A solve of one level (every target of one priority, no balance) has
    ``count`` 1 and leaves the rest unused: the kernel's loop of one level
    never touches this bundle, so that it costs that loop nothing.

    Attributes
    ----------
    levels : ndarray of int64, shape (T,)
        Each target's level, 0 first (:mod:`kinematics.ik.compiled.priority`).
    count : int
        L, the number of levels, the balance task's included.
    balance : kinematics.ik.balance.BalanceArrays
        The balance task (level ``NO_BALANCE`` for none).
    errors, best : ndarray, shape (L,)
        The worst error of each level now and in the best pose, file length units.
    row_level : ndarray of int64, shape (M,)
        The level of each row of the stacked Jacobian (position rows, then
        orientation rows, then the balance's two).
    work : kinematics.ik.compiled.priority.PriorityWork
    moment, mass, centre : ndarray, shapes (B, 3), (B,), (3,)
        The balance's subtree moments and masses and the centre of mass
        (:func:`kinematics.ik.balance.mass_moments`).
    """

    levels: np.ndarray
    count: int
    balance: BalanceArrays
    errors: np.ndarray
    best: np.ndarray
    row_level: np.ndarray
    work: PriorityWork
    moment: np.ndarray
    mass: np.ndarray
    centre: np.ndarray


def plain_state(state: SolveState) -> tuple:
    """``state`` as the kernels' entry points take it: a plain tuple, its pose one too.

    numba's dispatcher types plain tuples of arrays in a third of the time of
    named ones; :func:`named_state` names them again in compiled code.
    """
    return (*state[:6], tuple(state.pose), *state[7:])


@numba.njit(cache=True, inline="always")
def named_state(state):
    """The :class:`SolveState` of a :func:`plain_state` tuple."""
    return SolveState(
        state[0], state[1], state[2], state[3], state[4], state[5], PoseArrays(*state[6]),
        state[7], state[8], state[9],
    )  # fmt: skip


def plain_levels(levels: LevelArrays) -> tuple:
    """``levels`` as a plain tuple, its nested bundles too (as :func:`plain_state`)."""
    work = levels.work
    return (
        *levels[:2], tuple(levels.balance), *levels[3:6], (*work[:3], tuple(work.solve)),
        *levels[7:],
    )  # fmt: skip


@numba.njit(cache=True, inline="always")
def named_levels(levels):
    """The :class:`LevelArrays` of a :func:`plain_levels` tuple."""
    work = levels[6]
    return LevelArrays(
        levels[0], levels[1], BalanceArrays(*levels[2]), levels[3], levels[4], levels[5],
        PriorityWork(work[0], work[1], work[2], Workspace(*work[3])), levels[7], levels[8],
        levels[9],
    )  # fmt: skip


@numba.njit(cache=True, inline="always")
def named(skeleton, stacked, goal, levels, settings, state):
    """The bundles of the kernels' plain arguments, named: ``tuple(bundle)`` of a
    :class:`kinematics.core.fk_kernel.SkeletonArrays`, :class:`kinematics.ik.chain.StackedChains`,
    :class:`TargetArrays` and :class:`SolveSettings`, and :func:`plain_levels` and
    :func:`plain_state`."""
    return (
        SkeletonArrays(*skeleton), StackedChains(*stacked), TargetArrays(*goal),
        named_levels(levels), SolveSettings(*settings), named_state(state),
    )  # fmt: skip
