"""Positions of a skeleton's joints and end sites (BVH's view of a skeleton)."""

from __future__ import annotations

import numpy as np

from .fk import Pose, forward_kinematics
from .motion import Motion, Posture
from .skeleton import Skeleton


def joint_positions(skeleton: Skeleton, motion: Motion | Posture | Pose) -> np.ndarray:
    """World positions of ``skeleton.joint_names``: every joint, then its End Site.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion, Posture or Pose
        Posed by :func:`kinematics.forward_kinematics` unless already a Pose.

    Returns
    -------
    positions : ndarray, shape (F, J, 3) for a motion, (J, 3) for a posture
        File length units; for a BVH skeleton the joints and End Sites in file
        order (End Sites named ``<joint>_end``), for an ASF skeleton every
        bone's start and each leaf bone's end.
    """
    pose = motion if isinstance(motion, Pose) else forward_kinematics(skeleton, motion)
    bones, at_end = skeleton.joint_points[:, 0], skeleton.joint_points[:, 1] == 1
    return np.where(at_end[:, None], pose.end[..., bones, :], pose.start[..., bones, :])


def up_axis(skeleton: Skeleton, posture: Posture | None = None) -> str:
    """The file's vertical axis, found from a standing pose: y (ASF, most BVH) or z (Blender).

    A person stands taller than they are deep, so the axis (y or z) along
    which the joints spread the most is taken as up: the head is above the
    feet along it. x is never up (it is the files' left-right axis).

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture, optional
        The pose to look at (a first frame, when position channels place the
        joints and the rest pose is a point); the rest pose by default.

    Returns
    -------
    up : {"y", "z"}
        ``"z"`` when the joints' extent along z exceeds that along y, else ``"y"``.
    """
    posture = Posture.rest(skeleton) if posture is None else posture
    points = joint_positions(skeleton, posture)
    extent = np.ptp(points, axis=0) if len(points) else np.zeros(3)
    return "z" if extent[2] > extent[1] else "y"


UP_TURNS = {
    "y": np.eye(3),
    "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}
"""For each vertical axis of a file, the rotation that stands it on y (``y_up = turn @ file``):
the identity for y up; for z up a quarter turn about x taking z to y (and y to -z), so a
right-handed file stays right-handed."""


def up_turn(up: str) -> np.ndarray:
    """The rotation, shape (3, 3), that turns points of a file whose vertical axis is ``up`` y up.

    Parameters
    ----------
    up : {"y", "z"}

    Raises
    ------
    ValueError
        For another axis.
    """
    try:
        return UP_TURNS[up].copy()
    except KeyError:
        raise ValueError(f"the up axis is one of {', '.join(UP_TURNS)}; got {up!r}") from None
