"""Acclaim ASF/AMC motion capture: reading, writing, forward and inverse kinematics.

Pure numpy computation; nothing here imports OpenGL or the viewer.
"""

from .amc import read_amc, write_amc
from .asf import read_asf
from .chain import Chain
from .errors import FormatError
from .fk import Pose, forward_kinematics
from .ik import IKResult, solve_ik
from .motion import Motion, Posture
from .skeleton import Skeleton

__all__ = [
    "Chain",
    "FormatError",
    "IKResult",
    "Motion",
    "Pose",
    "Posture",
    "Skeleton",
    "forward_kinematics",
    "read_amc",
    "read_asf",
    "solve_ik",
    "write_amc",
]
