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
from dataclasses import dataclass, replace

import numpy as np

from ..core.motion import Motion, Posture
from ..core.skeleton import Skeleton
from ..core.validation import TARGET_RANGE, check_motion, check_targets
from .chain import Chain
from .options import IKOptions
from .reference import (
    character_frame,
    character_frames,
    check_reference,
    from_character,
    to_character,
)
from .solve import PreparedSolve, check_solve
from .target import Target, check_target_pairs, rotation_matrix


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
        start.angles[chain.dof_bone, chain.dof_axis] = previous.angles[
            chain.dof_bone, chain.dof_axis
        ]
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
    last = motion.num_frames - 1 if last is None else last
    first, last = max(min(first, last), 0), min(max(first, last), motion.num_frames - 1)
    frames = np.arange(first, last + 1)
    chains, paths, given, goals = _target_paths(skeleton, targets, len(frames))
    references = ["world"] * len(chains) if references is None else list(references)
    if len(references) != len(chains):
        raise ValueError(f"got {len(references)} references for {len(chains)} targets")
    following = [check_reference(r) == "character" for r in references]
    for t in np.flatnonzero(following):
        if given[t]:
            raise ValueError(f"target {t}: a path is given in the world, not the character frame")
    if any(following):
        placed = character_frame(
            skeleton, motion.posture(first if placed_at is None else placed_at), up
        )
        for t in np.flatnonzero(following):
            paths[:, t] = to_character(paths[0, t], placed)
            if goals[t] is not None and goals[t].rotation is not None:
                goals[t] = replace(goals[t], rotation=placed[0].T @ goals[t].rotation)
    active = _active(active, len(frames), len(chains))
    converged = np.zeros(len(frames), dtype=bool)
    iterations = np.zeros(len(frames), dtype=np.int64)
    errors = np.zeros(len(frames))
    solved = motion.copy()
    frame_range = _FrameRange(skeleton, motion, values, first, last)
    headings = character_frames(skeleton, motion, first, last, up) if any(following) else None
    turning = [
        following[t] and goals[t] is not None and goals[t].rotation is not None
        for t in range(len(chains))
    ]
    dofs = np.zeros(motion.angles.shape[1:], dtype=bool)
    for chain in chains:
        dofs[chain.dof_bone, chain.dof_axis] = True
    scale = math.pi / 180.0 if motion.degrees else 1.0
    prepared: dict[bytes, PreparedSolve] = {}
    solution, original = _warm_source(start, motion), None
    last_solution, kept_frame = start, None
    for row, frame in enumerate(frames):
        on = np.flatnonzero(active[row])
        if len(on) == 0:
            converged[row], solution, original = True, None, None
            last_solution, kept_frame = None, None
        else:
            here = None if headings is None else (headings[0][row], headings[1][row])
            points = paths[row, on]
            for i, t in enumerate(on):
                if following[t]:
                    points[i] = from_character(points[i], here)
            angles = _start_angles(motion.angles[frame], solution, original, dofs, warm)

            if not frame_range.passes(row, angles, points):
                # Something the checks of solve_ik may refuse: they say what.
                check_solve(
                    skeleton,
                    frame_range.start_posture(frame, angles),
                    _pairs(chains, goals, following, on, points, here),
                )
            key = on.tobytes()
            if key not in prepared:
                prepared[key] = PreparedSolve(
                    skeleton,
                    *check_target_pairs(
                        skeleton, _pairs(chains, goals, following, on, points, here)
                    ),
                    options,
                )
            solve = prepared[key]
            solve.aim(points)
            for i, t in enumerate(on):
                if turning[t]:
                    solve.goal.target_rotations[i] = rotation_matrix(here[0] @ goals[t].rotation)
            solve.begin(angles, values.translation[frame], values.stretch[frame], scale)
            solve.advance(options.max_iterations + 1)
            converged[row], iterations[row], errors[row] = (
                solve.converged,
                solve.iterations,
                solve.error,
            )
            if converged[row] or options.on_failure == "keep":
                result = np.array(angles, dtype=np.float64)
                solve.write_solution(result, motion.degrees)
                solved.angles[frame] = result
                solution, original, kept_frame = result, motion.angles[frame], frame
        if progress is not None and progress(row + 1, len(frames)) is False:
            keep = slice(0, row + 1)
            frames, converged, iterations, errors = (
                frames[keep],
                converged[keep],
                iterations[keep],
                errors[keep],
            )
            break
    if kept_frame is not None:
        last_solution = frame_range.start_posture(kept_frame, solution)
    return FramesResult(solved, frames, converged, iterations, errors, last_solution)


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
        size = skeleton.length.sum() + np.abs(stretch).sum(axis=1)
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


def _target_paths(
    skeleton: Skeleton, targets, count: int
) -> tuple[list[Chain], np.ndarray, np.ndarray, list[Target | None]]:
    """The chains, the points of each frame (count, T, 3), which were paths (T,), and each
    pair's :class:`~kinematics.Target` (None for a plain point or path)."""
    try:
        pairs = list(targets)
    except TypeError:
        raise ValueError("targets must be a sequence of (chain, xyz) pairs") from None
    goals = [
        pair[1]
        if isinstance(pair, (tuple, list)) and len(pair) == 2 and isinstance(pair[1], Target)
        else None
        for pair in pairs
    ]
    pairs = [
        (pair[0], goal.position) if goal is not None else pair
        for pair, goal in zip(pairs, goals, strict=True)
    ]
    fixed = []
    for i, pair in enumerate(pairs):
        point = pair[1] if isinstance(pair, (tuple, list)) and len(pair) == 2 else None
        if np.ndim(point) == 2:
            if np.shape(point) != (count, 3):
                raise ValueError(
                    f"target {i}: a path must have shape ({count}, 3), one point per frame; "
                    f"got {np.shape(point)}"
                )
            pair = (pair[0], np.asarray(point, dtype=np.float64)[0])
        fixed.append(pair)
    chains, points = check_targets(skeleton, fixed)
    paths = np.repeat(points[None], count, axis=0)
    for i, pair in enumerate(pairs):
        if np.ndim(pair[1]) == 2:
            path = np.asarray(pair[1], dtype=np.float64)
            if not np.isfinite(path).all():
                raise ValueError(
                    f"target {i} for chain {chains[i]}: its path holds non-finite values"
                )
            paths[:, i] = path
    given = np.array([np.ndim(pair[1]) == 2 for pair in pairs], dtype=bool)
    return chains, paths, given, goals


def _pairs(
    chains: list[Chain],
    goals: list[Target | None],
    following: list[bool],
    on: np.ndarray,
    points: np.ndarray,
    here,
) -> list:
    """The (chain, target) pairs of a frame as :func:`kinematics.solve_ik` takes them.

    For the targets ``on`` (indices), at ``points`` (len(on), 3); ``here`` is
    the frame's character frame (None when no target follows it).
    """
    return [
        (chains[t], _goal_at(goals[t], point, here if following[t] else None))
        for t, point in zip(on, points, strict=True)
    ]


def _goal_at(goal: Target | None, point: np.ndarray, heading_frame) -> Target | np.ndarray:
    """What a frame solves for: the point, or the target there (turned with the heading)."""
    if goal is None:
        return point
    rotation = goal.rotation
    if rotation is not None and heading_frame is not None:
        rotation = heading_frame[0] @ rotation
    return replace(goal, position=point, rotation=rotation)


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
