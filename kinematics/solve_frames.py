"""Inverse kinematics over the frames of a motion: a motion operation, no GL.

Each frame is solved from its own posture with the chains' dofs taken from
the previous frame's solution (:func:`warm_start`), so the solved chains move
smoothly from frame to frame and the rest of the body keeps the motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chain import Chain
from .ik import solve_ik
from .ik_options import IKOptions
from .motion import Motion, Posture
from .reference import character_frame, check_reference, from_character, to_character
from .skeleton import Skeleton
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
) -> FramesResult:
    """Solve the (chain, target) pairs on frames ``first`` to ``last`` of a motion.

    Each target stays fixed in the world, or follows the character (see
    :mod:`kinematics.reference`). Frames are solved in order, each from
    :func:`warm_start` of the previous solution. A frame that does not
    converge is left as it was under ``on_failure="revert"`` (and the next
    frame starts from the last solution that was kept); with ``"keep"`` it
    takes the closest pose found.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion
        Not modified.
    targets : sequence of (Chain, array_like of shape (3,))
        As for :func:`kinematics.solve_ik`, file length units.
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

    Returns
    -------
    result : FramesResult

    Raises
    ------
    ValueError
        For targets :func:`kinematics.solve_ik` refuses, or a motion whose
        arrays do not have the skeleton's shapes (F, B, 3), (F, B, 3), (F, B)
        or hold something other than real numbers (the frames' values are
        checked as each is solved).
    """
    options = options or IKOptions()
    check_motion(skeleton, motion)
    chains, points = check_targets(skeleton, targets)
    pairs = list(zip(chains, points, strict=True))
    references = ["world"] * len(pairs) if references is None else list(references)
    if len(references) != len(pairs):
        raise ValueError(f"got {len(references)} references for {len(pairs)} targets")
    following = [check_reference(r) == "character" for r in references]
    last = motion.num_frames - 1 if last is None else last
    first, last = max(min(first, last), 0), min(max(first, last), motion.num_frames - 1)
    if any(following):
        placed = character_frame(
            skeleton, motion.posture(first if placed_at is None else placed_at)
        )
        anchors = [to_character(point, placed) for _, point in pairs]
    frames = np.arange(first, last + 1)
    converged = np.zeros(len(frames), dtype=bool)
    iterations = np.zeros(len(frames), dtype=np.int64)
    errors = np.zeros(len(frames))
    solved = motion.copy()
    solution = start
    for row, frame in enumerate(frames):
        if any(following):
            here = character_frame(skeleton, motion.posture(frame))
            pairs = [
                (chain, from_character(anchor, here) if follows else point)
                for (chain, point), anchor, follows in zip(pairs, anchors, following, strict=True)
            ]
        result = solve_ik(
            skeleton,
            warm_start(motion.posture(frame), solution, chains),
            pairs,
            **options.arguments(),
        )
        converged[row], iterations[row], errors[row] = (
            result.converged,
            result.iterations,
            result.error,
        )
        if result.converged or options.on_failure == "keep":
            solved.set_posture(frame, result.posture)
            solution = result.posture
    return FramesResult(solved, frames, converged, iterations, errors, solution)
