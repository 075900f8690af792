"""Solves of the same chains and kinds of targets, set up once: :class:`PreparedSolve`.

:class:`kinematics.IKSolve` (so :func:`kinematics.solve_ik`) solves through
one; :func:`kinematics.solve_frames` and a viewer's drag keep one, so that
per solve only the compiled loop (:mod:`kinematics.ik.compiled.kernel`) runs.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.fk_kernel import PoseArrays, SkeletonArrays, pose_bones
from ..core.skeleton import Skeleton
from ..core.validation import DofArrays
from .balance import NO_BALANCE, Balance, BalanceArrays, balance_arrays
from .chain import Chain, stack_chains
from .codes import FREE, KEEP_CODES, LIMIT_CODES, LIMITS_OFF, SLIDE, SOLVERS
from .compiled.bundles import (
    BEST,
    ERROR,
    ITERATIONS,
    STARTED,
    LevelArrays,
    SolveSettings,
    TargetArrays,
    plain_levels,
    plain_state,
    solve_state,
)
from .compiled.kernel import solve_kernel, solve_levels_kernel
from .compiled.linalg import Workspace
from .compiled.priority import PriorityWork, priority_work
from .options import IKOptions
from .target import Target, rotation_weight

PRIORITY_SOLVERS = ("pinv", "dls")
"""The solvers of targets in several levels of priority (:mod:`kinematics.ik.compiled.priority`)."""
EXACT_FRACTION = 1e-10
"""The first level of a solve in priorities is made exact to this fraction of the skeleton's
size (the total length of its bones) once the solve is over."""
LONGEST_FRACTION = 0.05
"""In a solve in priorities, a later level's target asks for a move of at most this fraction of
the skeleton's size per iteration."""


class PreparedSolve:
    """Solves of the same chains, kinds of targets and options, set up once.

    What a solve needs besides its start posture and its target points is
    built here once: the stacked chains, the kernel's target arrays, the
    limits (radians, and in each posture unit) and the solve state. Each
    solve then writes its points (:meth:`aim`) and start posture
    (:meth:`begin`) into those arrays and runs the compiled kernel
    (:meth:`advance`). :class:`IKSolve` (so :func:`solve_ik`) solves through
    one; :func:`kinematics.solve_frames` keeps one for a whole range of
    frames, so that per frame only the kernel runs.

    Parameters
    ----------
    skeleton : Skeleton
    chains : list of Chain
    goals : list of Target
        Checked (:func:`kinematics.ik.target.check_target_pairs`), one per chain.
    options : IKOptions
    balance : Balance, optional

    Raises
    ------
    ValueError
        When priorities or a balance are asked of a solver other than
        ``pinv`` and ``dls``, or the root's translation of ``ccd``.

    Attributes
    ----------
    levelled : bool
        Whether the solve is in levels of priority (several, or a balance):
        then the levelled loop runs (:func:`kinematics.ik.compiled.kernel.solve_levels_kernel`).
    stacked : StackedChains
    goal : TargetArrays
        Its ``points`` (T, 3) and ``target_rotations`` (T, 3, 3) are written by :meth:`aim`.
    state : SolveState
        The kernel's state of the current solve.
    angles : ndarray, shape (B, 3)
        The pose of the current solve, radians: the start posture after
        :meth:`begin`, the pose reached as it advances.
    start_theta : ndarray, shape (D,)
        The stacked dofs' start angles, radians, before the limits.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        chains: list[Chain],
        goals: list[Target],
        options: IKOptions,
        balance: Balance | None = None,
    ):
        self.skeleton, self.options, self.balance = skeleton, options, balance
        self.priorities = level_priorities(goals, balance)
        self.levelled = len(self.priorities) > 1 or balance is not None
        check_solver(options.solver, chains, self.levelled)
        stacked = stack_chains(skeleton, chains)
        if balance is not None:  # the centre of mass needs every bone posed
            stacked = stacked._replace(active=np.arange(skeleton.num_bones))
        self.stacked = stacked
        self.goal = target_arrays(skeleton, chains, goals, options)
        self.levels = level_arrays(
            skeleton, goals, self.goal.keeps, len(stacked.dof_bone), balance, self.priorities
        )
        self.limit_code = LIMIT_CODES[options.limits]
        size = max(skeleton.total_length, 1.0)
        self._settings = SolveSettings(
            SOLVERS[options.solver],
            self.limit_code,
            float(options.step),
            float(options.epsilon),
            int(options.max_iterations),
            int(options.restarts),
            float(options.damping),
            options.on_failure == "keep",
            EXACT_FRACTION * size,
            LONGEST_FRACTION * size,
        )
        limits_of_dofs = self.stacked.limits
        if self.limit_code == LIMITS_OFF:
            limits_of_dofs = np.full(limits_of_dofs.shape, np.inf) * [-1.0, 1.0]
        self._lower = limits_of_dofs[:, 0].copy()
        self._upper = limits_of_dofs[:, 1].copy()
        dofs = len(self.stacked.dof_bone)
        self.state = solve_state(skeleton.num_bones, dofs, len(chains), options.max_iterations)
        self.angles = np.zeros((skeleton.num_bones, 3))
        self.start_theta = np.zeros(dofs)
        self._translation = self._stretch = None
        self._scale = 1.0
        self._unit_limits: dict[bool, tuple[np.ndarray, np.ndarray]] = {}
        self._entry, self._dispatched = None, False
        levels = ONE_LEVEL_ARGUMENT if self.levels is ONE_LEVEL else plain_levels(self.levels)
        self._bundles = (
            skeleton.bone_arrays, tuple(stacked), tuple(self.goal), levels,
            self._lower, self._upper, tuple(self._settings), plain_state(self.state),
        )  # fmt: skip
        """The kernel's arguments but the pose and the budget, as it takes them (plain tuples)."""
        slides, flat = stacked.slides, stacked.dof_bone * 3 + stacked.dof_axis
        self._turns = flat[slides:]
        """Flat indices into (B, 3) angles of the rotational dofs."""
        self._moves = flat[:slides] - SLIDE
        """Flat indices into (B, 3) translations of the root's translation dofs."""

    def aim(self, points: np.ndarray) -> None:
        """Set the target points, shape (T, 3), file length units, of the next solves."""
        self.goal.points[:] = points

    def begin(
        self, angles: np.ndarray, translation: np.ndarray, stretch: np.ndarray, scale: float
    ) -> None:
        """Start a solve from the dof arrays of a posture (checked, float64 for the last two).

        ``angles`` (B, 3) is in radians times ``1 / scale``; ``translation``
        (B, 3) and ``stretch`` (B,) are kept, not copied, and must not change
        during the solve (the translation is copied when the chains move the
        root's: :attr:`translation` is the pose's then).
        """
        stacked, state = self.stacked, self.state
        # As new, as far as the kernel reads before it writes: the counters, the scores, the
        # dofs held on their limits; the error history as far as the last solve wrote it.
        state.errors[: int(state.counters[ITERATIONS]) + 1] = 0.0
        state.counters.fill(0)
        state.scores.fill(0.0)
        state.held.fill(False)
        np.multiply(angles, scale, out=self.angles)
        # The kernel's entry point takes C-ordered arrays (advance); copies only when not.
        translation = translation.copy() if stacked.slides else np.ascontiguousarray(translation)
        stretch = np.ascontiguousarray(stretch)
        if self.balance is not None and self.balance.point is None:
            self.levels.balance.point[:] = np.nan  # the kernel takes the start's centre of mass
        self._translation, self._stretch, self._scale = translation, stretch, scale
        self._dofs(self.angles, translation, self.start_theta)

    def advance(self, iterations: int) -> bool:
        """Run at most ``iterations`` more iterations (>= 1); returns whether the solve is over.

        The first calls go through numba's dispatcher, which types the
        arguments (about 5 us for these bundles); from the third on, calls of
        this solve (a drag's) go to the compiled entry point it chose, with
        the same types.
        """
        arguments = (
            self.angles, self._translation, self._stretch, *self._bundles, max(int(iterations), 1)
        )  # fmt: skip
        if self._entry is not None:
            return bool(self._entry(*arguments))
        kernel = solve_levels_kernel if self.levelled else solve_kernel
        if self._dispatched:  # a second call: take the entry point (a look-up of some 50 us)
            compiled = kernel.overloads
            if len(compiled) == 1:  # one typing of these bundles
                self._entry = next(iter(compiled.values())).entry_point
        self._dispatched = True
        return bool(kernel(*arguments))

    @property
    def translation(self) -> np.ndarray:
        """The translation dofs (B, 3) of the current pose, file length units."""
        return self._translation

    def _dofs(self, angles: np.ndarray, translation: np.ndarray, out: np.ndarray) -> None:
        """The stacked dofs (D,) of ``angles`` (B, 3) and ``translation`` (B, 3), into ``out``."""
        slides = self.stacked.slides
        angles.take(self._turns, out=out[slides:])
        if slides:
            translation.take(self._moves, out=out[:slides])

    @property
    def converged(self) -> bool:
        """Whether the current pose is within ``epsilon`` of the targets (once finished)."""
        return bool(self.state.scores[ERROR] < self.options.epsilon)

    @property
    def iterations(self) -> int:
        """Iterations done so far, restarts included."""
        return int(self.state.counters[ITERATIONS])

    @property
    def error(self) -> float:
        """Error of the closest pose found, file length units (see :attr:`IKResult.error`)."""
        return float(self.state.scores[BEST])

    def write_solution(self, angles: np.ndarray, translation: np.ndarray, degrees: bool) -> None:
        """Write the solved dofs into ``angles`` (B, 3) and ``translation`` (B, 3), copies of the
        start's, in their units (both C-ordered).

        The dofs that moved take the reached values; then the stacked
        rotational dofs are clamped exactly to the limits in that unit (:meth:`clamp`).
        """
        slides, turns, moves = self.stacked.slides, self._turns, self._moves
        reached = self.angles.take(turns)
        moved = reached != self.start_theta[slides:]
        np.put(angles, turns, np.where(moved, reached / self._scale, angles.take(turns)))
        if slides:
            reached = self._translation.take(moves)
            moved = reached != self.start_theta[:slides]
            np.put(translation, moves, np.where(moved, reached, translation.take(moves)))
        self.clamp(angles, degrees)

    def write_best(self, angles: np.ndarray, translation: np.ndarray, degrees: bool) -> None:
        """Write the closest pose found so far into ``angles`` and ``translation`` (for display)."""
        state, slides = self.state, self.stacked.slides
        best = state.best_theta if state.counters[STARTED] else self.start_theta
        np.put(angles, self._turns, best[slides:] / self._scale)
        np.put(translation, self._moves, best[:slides])
        self.clamp(angles, degrees)

    def clamp(self, angles: np.ndarray, degrees: bool) -> None:
        """Clamp the stacked rotational dofs of ``angles`` (B, 3) to the limits in its unit,
        unless off."""
        if self.limit_code == LIMITS_OFF:
            return
        limits = self._unit_limits.get(bool(degrees))
        if limits is None:
            stacked, slides = self.stacked, self.stacked.slides
            bones, axes = stacked.dof_bone[slides:], stacked.dof_axis[slides:]
            limits = limits_in_unit(self.skeleton, bones, axes, degrees)
            self._unit_limits[bool(degrees)] = limits
        np.put(angles, self._turns, np.clip(angles.take(self._turns), *limits))


def limits_in_unit(
    skeleton: Skeleton, dof_bone: np.ndarray, dof_axis: np.ndarray, degrees: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper limits, shape (D,), of some dofs in degrees (``degrees``) or radians.

    In the ASF's own unit these are the numbers it wrote
    (:attr:`kinematics.Skeleton.written_limits`), not the radian limits
    converted back.
    """
    if degrees != skeleton.degrees:
        limits = skeleton.limits[dof_bone, dof_axis]
        limits = np.degrees(limits) if degrees else limits
    else:
        limits = skeleton.written_limits[dof_bone, dof_axis]
    return limits[:, 0], limits[:, 1]


def level_priorities(goals: list[Target], balance: Balance | None) -> list[int]:
    """The distinct priorities of the targets and the balance, ascending: one per level."""
    priorities = {goal.priority for goal in goals}
    if balance is not None:
        priorities.add(balance.priority)
    return sorted(priorities)


def check_solver(solver: str, chains: list[Chain], levelled: bool) -> None:
    """``ValueError`` when ``solver`` cannot solve these chains, in levels of priority or with
    a balance when ``levelled``."""
    if levelled and solver not in PRIORITY_SOLVERS:
        raise ValueError(
            f"targets of several priorities, or a balance, are solved by "
            f"{' or '.join(PRIORITY_SOLVERS)}; got solver {solver!r}"
        )
    if solver == "ccd" and any(chain.translate for chain in chains):
        raise ValueError(
            "solver 'ccd' turns joints only: a chain that translates the root needs another solver"
        )


def target_arrays(
    skeleton: Skeleton, chains: list[Chain], goals: list[Target], options: IKOptions
) -> TargetArrays:
    """The kernel's arrays of checked targets (:func:`kinematics.ik.target.check_target_pairs`)."""
    count = len(goals)
    target_rotations = np.tile(np.eye(3), (count, 1, 1))
    keeps = np.zeros(count, dtype=np.int64)
    row_weights = np.zeros(count)
    for t, (chain, goal) in enumerate(zip(chains, goals, strict=True)):
        if goal.oriented:
            target_rotations[t] = goal.rotation
            keeps[t] = KEEP_CODES[goal.keep]
            row_weights[t] = rotation_weight(skeleton, chain, goal)
    effectors = [chain.effector_index for chain in chains]
    return TargetArrays(
        np.array([goal.position for goal in goals]),
        np.array([goal.weight for goal in goals]),
        keeps,
        target_rotations,
        row_weights,
        np.ascontiguousarray(skeleton.direction[effectors]),
        options.epsilon / math.radians(options.angle_tolerance),
    )


def level_arrays(
    skeleton: Skeleton,
    goals: list[Target],
    keeps: np.ndarray,
    dofs: int,
    balance: Balance | None,
    priorities: list[int],
) -> LevelArrays:
    """The kernel's :class:`LevelArrays` of targets (codes ``keeps`` (T,)) in ``priorities``.

    The rows are the targets' position rows, their orientation rows (of those
    with ``keeps`` not ``FREE``) and the balance's two; one level and no
    balance is :data:`ONE_LEVEL`.
    """
    count = len(priorities)
    if count == 1 and balance is None:
        return ONE_LEVEL
    level_of = {priority: level for level, priority in enumerate(priorities)}
    levels = np.array([level_of[goal.priority] for goal in goals], dtype=np.int64)
    balance_level = NO_BALANCE if balance is None else level_of[balance.priority]
    oriented = keeps != FREE
    row_level = np.concatenate([np.repeat(levels, 3), np.repeat(levels[oriented], 3)])
    if balance is not None:
        row_level = np.concatenate([row_level, [balance_level, balance_level]])
    row_level = row_level.astype(np.int64)
    bones = skeleton.num_bones if balance is not None else 0
    return LevelArrays(
        levels,
        count,
        balance_arrays(skeleton, balance, balance_level),
        np.zeros(count),
        np.zeros(count),
        row_level,
        priority_work(len(row_level), dofs),
        np.zeros((bones, 3)),
        np.zeros(bones),
        np.zeros(3),
    )


def _one_level() -> LevelArrays:
    """The :class:`LevelArrays` of a solve of one level and no balance: ``count`` 1, the rest
    empty and read-only (the one-level loop reads none of it)."""
    empty, empty_2d, empty_3d = np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0, 0))
    no_index = np.zeros(0, dtype=np.int64)
    for array in (empty, empty_2d, empty_3d, no_index):
        array.flags.writeable = False
    solve = Workspace(empty_3d, empty_2d, empty_2d, no_index)
    balance = BalanceArrays(NO_BALANCE, empty, empty, empty, no_index)
    work = PriorityWork(empty_2d, empty_2d, no_index, solve)
    return LevelArrays(no_index, 1, balance, empty, empty, no_index, work, empty_2d, empty, empty)


ONE_LEVEL = _one_level()
"""The :class:`LevelArrays` of every solve of one level and no balance (nothing in it changes)."""
ONE_LEVEL_ARGUMENT = plain_levels(ONE_LEVEL)
""":data:`ONE_LEVEL` as the kernel takes it."""


def effector_points(
    skeleton: Skeleton, values: DofArrays, active, effectors, scale: float
) -> tuple[np.ndarray, np.ndarray]:
    """End points (T, 3) and rotations (T, 3, 3) of bones ``effectors`` (FK of ``active``)."""
    count = skeleton.num_bones
    start, end, rotation = np.zeros((count, 3)), np.zeros((count, 3)), np.zeros((count, 3, 3))
    pose = PoseArrays(start, end, rotation)
    bones = SkeletonArrays(*skeleton.bone_arrays)
    pose_bones(values.angles, scale, values.translation, values.stretch, bones, active, pose)
    return end[effectors], rotation[effectors]
