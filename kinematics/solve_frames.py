"""Inverse kinematics over the frames of a motion: a motion operation, no GL.

Each frame is solved from its own posture with the chains' dofs taken from
the previous frame's solution (:func:`warm_start`), so the solved chains move
smoothly from frame to frame and the rest of the body keeps the motion.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .chain import Chain
from .ik import solve_ik
from .ik_options import IKOptions
from .motion import Motion, Posture
from .reference import character_frame, check_reference, from_character, to_character
from .skeleton import Skeleton
from .target import Target
from .validation import check_motion, check_targets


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
    :mod:`kinematics.reference`), or follows a path given frame by frame.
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
    check_motion(skeleton, motion)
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
    arguments = options.arguments()
    solution, original = start, None
    for row, frame in enumerate(frames):
        on = np.flatnonzero(active[row])
        if len(on) == 0:
            converged[row], solution, original = True, None, None
        else:
            posture = motion.posture(frame)
            if any(following):
                here = character_frame(skeleton, posture, up)
            points = [
                from_character(paths[row, t], here) if following[t] else paths[row, t] for t in on
            ]
            pairs = [
                (chains[t], _goal_at(goals[t], point, here if following[t] else None))
                for t, point in zip(on, points, strict=True)
            ]
            result = solve_ik(
                skeleton,
                _start(posture, solution, original, chains, warm),
                pairs,
                **arguments,
            )
            converged[row], iterations[row], errors[row] = (
                result.converged,
                result.iterations,
                result.error,
            )
            if result.converged or options.on_failure == "keep":
                solved.set_posture(frame, result.posture)
                solution, original = result.posture, posture
        if progress is not None and progress(row + 1, len(frames)) is False:
            keep = slice(0, row + 1)
            frames, converged, iterations, errors = (
                frames[keep],
                converged[keep],
                iterations[keep],
                errors[keep],
            )
            break
    return FramesResult(solved, frames, converged, iterations, errors, solution)


def _start(
    posture: Posture,
    solution: Posture | None,
    original: Posture | None,
    chains: list[Chain],
    warm: str,
) -> Posture:
    """The start posture of a frame's solve for :func:`solve_frames`'s ``warm`` mode."""
    if warm == "frame" or solution is None:
        return posture
    if warm == "solution" or original is None or original.degrees != posture.degrees:
        return warm_start(posture, solution, chains)
    start = posture.copy()
    moved = np.zeros(start.angles.shape, dtype=bool)
    for chain in chains:
        moved[chain.dof_bone, chain.dof_axis] = True
    start.angles[moved] += solution.angles[moved] - original.angles[moved]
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
