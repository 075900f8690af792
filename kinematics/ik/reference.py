"""Frames of reference of IK targets: fixed in the world, or moving and turning with the character.

A target in the **world** frame stays where it was put (a planted foot). A
target in the **character** frame keeps its place relative to the character's
heading frame: the root position, turned about the vertical axis (y, or z for
Z-up files) by the root's heading, ignoring the root's pitch and roll, so a
hand held up while walking stays up as the body bobs and turns.

:class:`RangeTargets` places the targets of a range of frames in their
frames of reference once, for :func:`kinematics.solve_frames`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..core.fk import forward_kinematics, forward_kinematics_arrays
from ..core.motion import Motion, Posture
from ..core.rotations import axis_rotation
from ..core.skeleton import Skeleton
from .chain import Chain
from .checks import check_targets
from .target import Target

REFERENCES = ("world", "character")
"""The frames of reference a target can be given in."""
UP_AXES = {"y": 1, "z": 2}
"""The vertical axis of a file, by name: its index."""
FORWARD = {1: 2, 2: 1}
"""For each vertical axis, the root axis whose turn on the floor is the heading (z for y up,
y for z up); the third axis stands in when that one points straight up."""


def check_reference(reference: str) -> str:
    """``reference`` when it is one of :data:`REFERENCES`; ``ValueError`` otherwise."""
    if reference not in REFERENCES:
        raise ValueError(
            f"a target's frame of reference is one of {', '.join(REFERENCES)}; got {reference!r}"
        )
    return reference


def character_frame(
    skeleton: Skeleton, posture: Posture, up: str = "y"
) -> tuple[np.ndarray, np.ndarray]:
    """The character's heading frame in a posture.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
    up : {"y", "z"}
        The file's vertical axis.

    Returns
    -------
    heading : ndarray, shape (3, 3)
        Rotation about the vertical axis by the root's heading: the turn on
        the floor of the root's :data:`FORWARD` axis (of its x axis when that
        one is vertical) from where it is at rest.
    origin : ndarray, shape (3,)
        The root position, file length units.
    """
    vertical = _vertical(up)
    rotation = forward_kinematics(skeleton, posture).rotation[0]
    heading = _headings(rotation[None], vertical)[0]
    return heading, np.asarray(posture.translation[0], dtype=np.float64).copy()


def character_frames(
    skeleton: Skeleton, motion: Motion, first: int, last: int, up: str = "y"
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`character_frame` of frames ``first`` to ``last`` (0-based, inclusive), at once.

    Returns
    -------
    headings : ndarray, shape (N, 3, 3)
    origins : ndarray, shape (N, 3)
        The same numbers as :func:`character_frame` of each frame's posture.
    """
    vertical = _vertical(up)
    rows = slice(first, last + 1)
    scale = np.pi / 180.0 if motion.degrees else 1.0
    rotations = forward_kinematics_arrays(
        skeleton, motion.angles[rows], motion.translation[rows], motion.stretch[rows], scale
    ).rotation[:, 0]
    origins = np.array(motion.translation[rows, 0], dtype=np.float64)
    return _headings(rotations, vertical), origins


def _vertical(up: str) -> int:
    if up not in UP_AXES:
        raise ValueError(f"the vertical axis is y or z; got {up!r}")
    return UP_AXES[up]


def _headings(rotations: np.ndarray, vertical: int) -> np.ndarray:
    """The heading rotations (N, 3, 3) of root rotations (N, 3, 3) about axis ``vertical``."""
    axis = np.full(len(rotations), FORWARD[vertical])
    forward = rotations[:, :, FORWARD[vertical]].copy()
    forward[:, vertical] = 0.0
    upright = np.sqrt((forward * forward).sum(axis=1)) < 1e-6
    axis[upright] = 0
    forward[upright] = rotations[upright, :, 0]
    forward[upright, vertical] = 0.0
    rest = np.eye(3)[axis]
    yaw = np.arctan2(np.cross(rest, forward)[:, vertical], (rest * forward).sum(axis=1))
    return axis_rotation(vertical, yaw)


def to_character(point, frame: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A world point (3,) in the character frame ``(heading, origin)``: ``H^T (p - o)``."""
    heading, origin = frame
    return heading.T @ (np.asarray(point, dtype=np.float64) - origin)


def from_character(anchor, frame: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A point (3,) of the character frame ``(heading, origin)`` in the world: ``H a + o``."""
    heading, origin = frame
    return heading @ np.asarray(anchor, dtype=np.float64) + origin


@dataclass(eq=False)
class RangeTargets:
    """The targets of a range of N frames, set up once: where each is on every frame.

    Attributes
    ----------
    chains : list of Chain, length T
    paths : ndarray, shape (N, T, 3)
        Each target's point on each frame, file length units: in the world,
        or in the character frame for a target that follows the character.
    goals : list of Target or None, length T
        The target of each pair (None for a plain point or path); the
        rotation of one that follows the character is in the character frame.
    following : list of bool, length T
        Which targets follow the character.
    headings : tuple of ndarray, shapes (N, 3, 3) and (N, 3), or None
        The character frame (heading, origin) of each frame; None when no
        target follows it.
    turning : list of bool, length T
        Which targets turn with the character's heading (oriented and following it).
    """

    chains: list[Chain]
    paths: np.ndarray
    goals: list[Target | None]
    following: list[bool]
    headings: tuple[np.ndarray, np.ndarray] | None
    turning: list[bool] = field(init=False)

    def __post_init__(self):
        self.turning = [
            follows and goal is not None and goal.rotation is not None
            for follows, goal in zip(self.following, self.goals, strict=True)
        ]

    @classmethod
    def of(
        cls,
        skeleton: Skeleton,
        motion: Motion,
        targets,
        first: int,
        last: int,
        references,
        placed_at: int | None,
        up: str,
    ) -> RangeTargets:
        """The targets of :func:`solve_frames` on frames ``first`` to ``last``, checked."""
        chains, paths, given, goals = _target_paths(skeleton, targets, last - first + 1)
        following = _following(references, given)
        if not any(following):
            return cls(chains, paths, goals, following, None)
        placed_posture = motion.posture(first if placed_at is None else placed_at)
        placed = character_frame(skeleton, placed_posture, up)
        for t in np.flatnonzero(following):
            paths[:, t] = to_character(paths[0, t], placed)
            if goals[t] is not None and goals[t].rotation is not None:
                goals[t] = replace(goals[t], rotation=placed[0].T @ goals[t].rotation)
        headings = character_frames(skeleton, motion, first, last, up)
        return cls(chains, paths, goals, following, headings)

    def dofs(self, shape: tuple[int, int]) -> np.ndarray:
        """Which rotational dofs the chains move: booleans of ``shape`` (B, 3)."""
        dofs = np.zeros(shape, dtype=bool)
        for chain in self.chains:
            dofs[chain.rotation_dofs] = True
        return dofs

    def heading(self, row: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The character frame (heading (3, 3), origin (3,)) of frame ``row`` of the range."""
        return None if self.headings is None else (self.headings[0][row], self.headings[1][row])

    def points(self, row: int, on: np.ndarray, here) -> np.ndarray:
        """The world points (len(on), 3) of the targets ``on`` on frame ``row``, a new array."""
        points = self.paths[row, on]
        for i, t in enumerate(on):
            if self.following[t]:
                points[i] = from_character(points[i], here)
        return points

    def pairs(self, on: np.ndarray, points: np.ndarray, here) -> list:
        """The (chain, target) pairs of the targets ``on`` at ``points`` (:func:`_pairs`)."""
        return _pairs(self.chains, self.goals, self.following, on, points, here)


def _following(references, given: np.ndarray) -> list[bool]:
    """Which of the T targets follow the character, by their ``references`` (None: the world).

    ``given`` (T,) marks the targets given as paths, which are in the world.
    """
    count = len(given)
    references = ["world"] * count if references is None else list(references)
    if len(references) != count:
        raise ValueError(f"got {len(references)} references for {count} targets")
    following = [check_reference(r) == "character" for r in references]
    for t in np.flatnonzero(following):
        if given[t]:
            raise ValueError(f"target {t}: a path is given in the world, not the character frame")
    return following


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
