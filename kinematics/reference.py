"""Frames of reference of IK targets: fixed in the world, or moving and turning with the character.

A target in the **world** frame stays where it was put (a planted foot). A
target in the **character** frame keeps its place relative to the character's
heading frame: the root position, turned about the vertical (y) axis by the
root's heading, ignoring the root's pitch and roll, so a hand held up while
walking stays up as the body bobs and turns.
"""

from __future__ import annotations

import numpy as np

from .fk import forward_kinematics
from .motion import Posture
from .skeleton import Skeleton

REFERENCES = ("world", "character")
"""The frames of reference a target can be given in."""


def check_reference(reference: str) -> str:
    """``reference`` when it is one of :data:`REFERENCES`; ``ValueError`` otherwise."""
    if reference not in REFERENCES:
        raise ValueError(
            f"a target's frame of reference is one of {', '.join(REFERENCES)}; got {reference!r}"
        )
    return reference


def character_frame(skeleton: Skeleton, posture: Posture) -> tuple[np.ndarray, np.ndarray]:
    """The character's heading frame in a posture.

    Returns
    -------
    heading : ndarray, shape (3, 3)
        Rotation about the y axis by the root's heading: the angle of the
        root's z axis (its x axis when z is vertical) projected on the floor.
    origin : ndarray, shape (3,)
        The root position, file length units.
    """
    rotation = forward_kinematics(skeleton, posture).rotation[0]
    forward = rotation[:, 2] if np.hypot(rotation[0, 2], rotation[2, 2]) > 1e-6 else rotation[:, 0]
    yaw = np.arctan2(forward[0], forward[2])
    c, s = np.cos(yaw), np.sin(yaw)
    heading = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return heading, np.asarray(posture.translation[0], dtype=np.float64).copy()


def to_character(point, frame: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A world point (3,) in the character frame ``(heading, origin)``: ``H^T (p - o)``."""
    heading, origin = frame
    return heading.T @ (np.asarray(point, dtype=np.float64) - origin)


def from_character(anchor, frame: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A point (3,) of the character frame ``(heading, origin)`` in the world: ``H a + o``."""
    heading, origin = frame
    return heading @ np.asarray(anchor, dtype=np.float64) + origin
