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
