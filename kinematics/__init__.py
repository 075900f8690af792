"""Acclaim ASF/AMC motion capture: reading, writing, forward and inverse kinematics.

Pure numpy computation; nothing here imports OpenGL or the viewer.
"""

from .amc import read_amc, write_amc
from .asf import read_asf
from .errors import FormatError
from .fk import Pose, forward_kinematics
from .motion import Motion, Posture
from .skeleton import Skeleton

__all__ = [
    "FormatError",
    "Motion",
    "Pose",
    "Posture",
    "Skeleton",
    "forward_kinematics",
    "read_amc",
    "read_asf",
    "write_amc",
]
