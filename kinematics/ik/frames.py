"""Inverse kinematics over the frames of a motion: a motion operation, no GL.

Each frame is solved from its own posture with the chains' dofs taken from
the previous frame's solution (:func:`warm_start`), so the solved chains move
smoothly from frame to frame and the rest of the body keeps the motion.

A range is checked and set up once: the targets, the options and the motion's
arrays, the stacked chains and the solver's arrays (a
:class:`kinematics.ik.solve.PreparedSolve` per set of active targets), the character
frames of all its frames. Per frame only the start angles and the target
points are written into those arrays and the compiled kernel runs; a frame
whose values the cheap per-frame test does not clear goes through the checks of
:func:`kinematics.solve_ik`, which name what is wrong. The results are those
of :func:`kinematics.solve_ik` on each frame with the same warm start, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.motion import Motion, Posture
from ..core.skeleton import Skeleton
from ..core.validation import check_motion
from .chain import Chain
from .checks import TARGET_RANGE
from .options import IKOptions
from .reference import RangeTargets
from .solve import PreparedSolve, check_solve
from .target import check_target_pairs, rotation_matrix


def warm_start(frame_posture: Posture, previous: Posture | None, chains: list[Chain]) -> Posture:
    """The start posture of a frame's solve: the frame's own, with the chains' dofs of ``previous``.

    Parameters
    ----------
    frame_posture : Posture
        The motion's posture of the frame; not modified.
    previous : Posture or None
        The last solution (of the previous frame, or of the same frame during
        a drag); ``None``, or one of another unit or shape, starts from the
        frame's own posture.
    chains : list of Chain
        The chains whose dofs carry over.

    Returns
    -------
    start : Posture
        A new posture.
    """
    start = frame_posture.copy()
    if previous is None or previous.degrees != start.degrees:
        return start
    if previous.angles.shape != start.angles.shape:
        return start
    for chain in chains:
        turns = chain.rotation_dofs
        start.angles[turns] = previous.angles[turns]
        if chain.translate:
            start.translation[chain.bones[0]] = previous.translation[chain.bones[0]]
    return start


@dataclass(eq=False)
class FramesResult:
    """The outcome of :func:`solve_frames`.

    Attributes
    ----------
    motion : Motion
        A new motion: the input with the solved frames replaced.
    frames : ndarray of int, shape (N,)
        The frames solved, 0-based indices, in order.
    converged : ndarray of bool, shape (N,)
    iterations : ndarray of int, shape (N,)
    errors : ndarray, shape (N,)
        Worst target distance of each frame's closest pose, file length units.
    solution : Posture or None
        The last frame's solution (the start of a solve that continues).
    """

    motion: Motion
    frames: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    errors: np.ndarray
    solution: Posture | None

    @property
    def failed(self) -> int:
        """Frames that did not converge (left unchanged under ``on_failure="revert"``)."""
        return int((~self.converged).sum())


WARM_STARTS = ("solution", "change", "frame")
"""How :func:`solve_frames` starts each frame's solve (see its ``warm`` parameter)."""


def solve_frames(
    skeleton: Skeleton,
    motion: Motion,
    targets,
    first: int = 0,
    last: int | None = None,
    options: IKOptions | None = None,
    *,
    start: Posture | None = None,
    references=None,
    placed_at: int | None = None,
    active=None,
    warm: str = "solution",
    progress=None,
    up: str = "y",
) -> FramesResult:
    """Solve the (chain, target) pairs on frames ``first`` to ``last`` of a motion.

    Each target stays fixed in the world, follows the character (see
    :mod:`kinematics.ik.reference`), or follows a path given frame by frame.
    Frames are solved in order, each warm-started from the previous solution
    (``warm``). A frame that does not converge is left as it was under
    ``on_failure="revert"`` (and the next frame starts from the last solution
    that was kept); with ``"keep"`` it takes the closest pose found.
    ``start`` and the parameters after it are keyword-only.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion
        Not modified.
    targets : sequence of (Chain, array_like of shape (3,) or (N, 3))
        As for :func:`kinematics.solve_ik`, file length units; a target of
        shape (N, 3), N the number of frames in the range, gives the point
        of each frame (in the world: its reference must be ``"world"``).
    first, last : int
        Frame range, 0-based indices, inclusive; ``last`` defaults to the
        final frame. Clamped to the motion.
    options : IKOptions, optional
        The solver's options; the defaults if omitted.
    start : Posture, optional
        The solution the first frame is warm-started from.
    references : sequence of {"world", "character"}, optional
        Each target's frame of reference; all ``"world"`` if omitted.
    placed_at : int, optional
        The frame (0-based index) where the targets that follow the character
        are at the given world points; ``first`` if omitted.
    active : array_like of bool, shape (N, T), optional
        Which targets each frame solves for; all if omitted. A frame with no
        active target is left as it is (converged, 0 iterations) and the
        next one starts afresh.
    warm : {"solution", "change", "frame"}
        Each frame starts from its own posture with the chains' dofs of the
        previous solution (:func:`warm_start`, the default), or from its own
        posture plus the change the previous frame's solve made to those dofs
        (the redundant dofs then keep the motion's own movement: feet
        locking), or from its own posture (a cold start).
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame; when it returns
        ``False`` the solve stops and the result holds the frames solved so far.
    up : {"y", "z"}
        The file's vertical axis, for targets that follow the character.

    Returns
    -------
    result : FramesResult

    Raises
    ------
    ValueError
        For targets :func:`kinematics.solve_ik` refuses, paths or ``active``
        of the wrong shape, an unknown ``warm``, or a motion whose arrays do
        not have the skeleton's shapes (F, B, 3), (F, B, 3), (F, B) or hold
        something other than real numbers (the frames' values are checked as
        each is solved).
    """
    options = options or IKOptions()
    values = check_motion(skeleton, motion)
    if warm not in WARM_STARTS:
        raise ValueError(f"warm must be one of {', '.join(WARM_STARTS)}; got {warm!r}")
    first, last = _clamped(motion, first, last)
    frames = np.arange(first, last + 1)
    goals = RangeTargets.of(skeleton, motion, targets, first, last, references, placed_at, up)
    active = _active(active, len(frames), len(goals.chains))
    solver = _RangeSolver(skeleton, motion, values, goals, options, first, last)
    starts = _WarmStarts(start, motion, warm, goals.dofs(motion.angles.shape[1:]))
    solved, tally = motion.copy(), _Tally.zeros(len(frames))
    for row, frame in enumerate(frames):
        on = np.flatnonzero(active[row])
        if len(on) == 0:
            tally.converged[row] = True
            starts.forget()
        else:
            angles = starts.angles(motion.angles[frame])
            solve = solver.solve(row, frame, on, angles)
            tally.record(row, solve)
            if solve.converged or options.on_failure == "keep":
                result, translation = solver.solution(solve, angles, frame)
                solved.angles[frame] = starts.keep(frame, result, motion.angles[frame])
                solved.translation[frame] = translation
        if progress is not None and progress(row + 1, len(frames)) is False:
            frames, tally = frames[: row + 1], tally.head(row + 1)
            break
    solution = starts.last_solution(solver.checks)
    return FramesResult(solved, frames, tally.converged, tally.iterations, tally.errors, solution)


def _clamped(motion: Motion, first: int, last: int | None) -> tuple[int, int]:
    """``first`` and ``last`` (0-based, inclusive; ``None``: the final frame) in order, clamped."""
    last = motion.num_frames - 1 if last is None else last
    return max(min(first, last), 0), min(max(first, last), motion.num_frames - 1)


class _RangeSolver:
    """The solves of a range's frames, one :class:`PreparedSolve` per set of active targets.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion
    values : DofArrays
        The motion's arrays, checked.
    targets : RangeTargets
    options : IKOptions
    first, last : int
        The range, 0-based indices, inclusive.

    Attributes
    ----------
    checks : _FrameRange
        The range's checks at once.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        motion: Motion,
        values,
        targets: RangeTargets,
        options: IKOptions,
        first: int,
        last: int,
    ):
        self._skeleton, self._values, self._targets = skeleton, values, targets
        self._options, self._degrees = options, motion.degrees
        self._scale = math.pi / 180.0 if motion.degrees else 1.0
        self._prepared: dict[bytes, PreparedSolve] = {}
        self.checks = _FrameRange(skeleton, motion, values, first, last)

    def solve(self, row: int, frame: int, on: np.ndarray, angles: np.ndarray) -> PreparedSolve:
        """Solve ``frame`` (row ``row`` of the range) for the targets ``on`` from ``angles`` (B, 3).

        Returns
        -------
        solve : PreparedSolve
            Solved to its end: converged or out of iterations.
        """
        here = self._targets.heading(row)
        points = self._targets.points(row, on, here)
        if not self.checks.passes(row, angles, points):
            # Something the checks of solve_ik may refuse: they say what.
            start = self.checks.start_posture(frame, angles)
            check_solve(self._skeleton, start, self._targets.pairs(on, points, here))
        solve = self._prepared_for(on, points, here)
        solve.aim(points)
        self._turn(solve, on, here)
        solve.begin(
            angles, self._values.translation[frame], self._values.stretch[frame], self._scale
        )
        solve.advance(self._options.max_iterations + 1)
        return solve

    def solution(
        self, solve: PreparedSolve, angles: np.ndarray, frame: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """The solved angles (B, 3), the motion's unit, and translations (B, 3) of ``frame``.

        The start ``angles`` with the chains' dofs; the frame's own
        translations with the root's, when a chain moves it.
        """
        result = np.array(angles, dtype=np.float64)
        translation = np.array(self._values.translation[frame], dtype=np.float64)
        solve.write_solution(result, translation, self._degrees)
        return result, translation

    def _turn(self, solve: PreparedSolve, on: np.ndarray, here) -> None:
        """Turn the rotations of ``solve``'s targets that follow the heading ``here``."""
        targets = self._targets
        for i, t in enumerate(on):
            if targets.turning[t]:
                solve.goal.target_rotations[i] = rotation_matrix(
                    here[0] @ targets.goals[t].rotation
                )

    def _prepared_for(self, on: np.ndarray, points: np.ndarray, here) -> PreparedSolve:
        """The solve of the targets ``on``, made on the first frame that has just them."""
        key = on.tobytes()
        if key not in self._prepared:
            pairs = self._targets.pairs(on, points, here)
            chains, goals = check_target_pairs(self._skeleton, pairs)
            self._prepared[key] = PreparedSolve(self._skeleton, chains, goals, self._options)
        return self._prepared[key]


class _WarmStarts:
    """Where each frame's solve starts (``warm`` of :func:`solve_frames`), and the last solution.

    Parameters
    ----------
    start : Posture or None
        The solution the first frame is warm-started from.
    motion : Motion
    warm : {"solution", "change", "frame"}
    dofs : ndarray of bool, shape (B, 3)
        The chains' dofs.
    """

    def __init__(self, start: Posture | None, motion: Motion, warm: str, dofs: np.ndarray):
        self._warm, self._dofs = warm, dofs
        self._solution, self._original = _warm_source(start, motion), None
        self._kept_frame: int | None = None
        self._given = start

    def angles(self, frame_angles: np.ndarray) -> np.ndarray:
        """The start angles (B, 3) of the next frame's solve, of its angles ``frame_angles``."""
        return _start_angles(frame_angles, self._solution, self._original, self._dofs, self._warm)

    def keep(self, frame: int, solution: np.ndarray, original: np.ndarray) -> np.ndarray:
        """Start the next frames from ``solution`` (B, 3), kept for ``frame``; returns it.

        ``original`` (B, 3) holds the frame's own angles, whose change
        ``warm="change"`` carries on.
        """
        self._solution, self._original, self._kept_frame = solution, original, frame
        return solution

    def forget(self) -> None:
        """Start the next frame afresh (after a frame with no active target)."""
        self._solution = self._original = self._kept_frame = self._given = None

    def last_solution(self, checks: _FrameRange) -> Posture | None:
        """The posture of the last solution kept (or the given start, if none is)."""
        if self._kept_frame is None:
            return self._given
        return checks.start_posture(self._kept_frame, self._solution)


@dataclass(eq=False)
class _Tally:
    """What each frame's solve came to, one row per frame of the range.

    Attributes
    ----------
    converged : ndarray of bool, shape (N,)
    iterations : ndarray of int, shape (N,)
    errors : ndarray, shape (N,)
        Worst target distance of the closest pose, file length units.
    """

    converged: np.ndarray
    iterations: np.ndarray
    errors: np.ndarray

    @classmethod
    def zeros(cls, count: int) -> _Tally:
        """A tally of ``count`` frames, none converged yet."""
        return cls(np.zeros(count, dtype=bool), np.zeros(count, dtype=np.int64), np.zeros(count))

    def record(self, row: int, solve: PreparedSolve) -> None:
        """Note the outcome of ``solve`` on frame ``row``."""
        self.converged[row] = solve.converged
        self.iterations[row] = solve.iterations
        self.errors[row] = solve.error

    def head(self, count: int) -> _Tally:
        """The tally of the first ``count`` frames (views)."""
        return _Tally(self.converged[:count], self.iterations[:count], self.errors[:count])


class _FrameRange:
    """The checks of :func:`kinematics.solve_ik` that a range of frames can make at once.

    :meth:`passes` tells cheaply when a frame's start posture and points
    surely pass them (finite values, targets well within range); any other
    frame goes through the full checks, which say what is wrong.
    """

    def __init__(self, skeleton: Skeleton, motion: Motion, values, first: int, last: int):
        rows = slice(first, last + 1)
        self._motion, self._values, self._first = motion, values, first
        translation, stretch = values.translation[rows], values.stretch[rows]
        self._finite = np.isfinite(translation).all(axis=(1, 2)) & np.isfinite(stretch).all(axis=1)
        size = skeleton.total_length + np.abs(stretch).sum(axis=1)
        size = size + np.abs(translation).sum(axis=(1, 2))
        # A margin below the bound keeps rounding from deciding a target on it.
        self._reach = TARGET_RANGE * np.maximum(size, 1.0) * (1.0 - 1e-9)
        self._roots = translation[:, 0]

    def passes(self, row: int, angles: np.ndarray, points: np.ndarray) -> bool:
        """Whether frame ``row`` of the range with start ``angles`` and ``points`` surely passes."""
        if not (self._finite[row] and np.isfinite(angles).all() and np.isfinite(points).all()):
            return False
        offsets = points - self._roots[row]
        return bool(np.sqrt((offsets * offsets).sum(axis=1)).max() <= self._reach[row])

    def start_posture(self, frame: int, angles: np.ndarray) -> Posture:
        """The posture a frame's solve starts from, with start ``angles`` (B, 3)."""
        values = self._values
        return Posture(
            angles,
            values.translation[frame].copy(),
            values.stretch[frame].copy(),
            self._motion.degrees,
            self._motion.skeleton,
        )


def _warm_source(start: Posture | None, motion: Motion) -> np.ndarray | None:
    """The first frame's warm start angles: ``start``'s, when of the motion's unit and shape."""
    if start is None or start.degrees != motion.degrees:
        return None
    if np.shape(start.angles) != motion.angles.shape[1:]:
        return None
    return start.angles


def _start_angles(
    frame_angles: np.ndarray,
    solution: np.ndarray | None,
    original: np.ndarray | None,
    dofs: np.ndarray,
    warm: str,
) -> np.ndarray:
    """The start angles (B, 3) of a frame's solve, a new array of the motion's type.

    ``solution`` holds the previous solution's angles and ``original`` those
    of the frame it solved (None for a start given by the caller); ``dofs``
    (B, 3) marks the chains' dofs. The same numbers as :func:`warm_start`
    (``warm="solution"``), or the frame's angles plus the previous change.
    """
    start = frame_angles.copy()
    if warm == "frame" or solution is None:
        return start
    if warm == "solution" or original is None:
        start[dofs] = solution[dofs]
        return start
    start[dofs] += solution[dofs] - original[dofs]
    return start


def _active(active, count: int, targets: int) -> np.ndarray:
    """``active`` as a bool array (count, targets), all True when None."""
    if active is None:
        return np.ones((count, targets), dtype=bool)
    array = np.asarray(active)
    if array.shape != (count, targets) or array.dtype != bool:
        raise ValueError(
            f"active must be booleans of shape ({count}, {targets}), a row per frame and a "
            f"column per target; got {array.dtype} of shape {array.shape}"
        )
    return array
