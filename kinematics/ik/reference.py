"""Frames of reference of IK targets: fixed in the world, or moving and turning with the character.

A target in the **world** frame stays where it was put (a planted foot). A
target in the **character** frame keeps its place relative to the character's
heading frame: the root position, turned about the vertical axis (y, or z for
Z-up files) by the root's heading, ignoring the root's pitch and roll, so a
hand held up while walking stays up as the body bobs and turns.
"""

from __future__ import annotations

import numpy as np

from ..core.fk import forward_kinematics, forward_kinematics_arrays
from ..core.motion import Motion, Posture
from ..core.rotations import axis_rotation
from ..core.skeleton import Skeleton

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
