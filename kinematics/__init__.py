"""Motion capture (Acclaim ASF/AMC and BVH): reading, writing, forward and inverse kinematics.

Pure numpy computation; nothing here imports OpenGL or the viewer.
"""

from .amc import read_amc, write_amc
from .asf import read_asf
from .asf_write import write_asf
from .bvh import read_bvh
from .bvh_write import write_bvh
from .chain import Chain
from .errors import FormatError
from .fk import Pose, forward_kinematics
from .ik import IKResult, IKSolve, solve_ik
from .ik_options import IKOptions
from .joint_limits import read_joint_limits
from .joints import joint_positions
from .motion import Motion, Posture
from .skeleton import Skeleton
from .solve_frames import FramesResult, solve_frames, warm_start
from .target import Target, hold_orientation

__all__ = [
    "Chain",
    "FormatError",
    "FramesResult",
    "IKOptions",
    "IKResult",
    "IKSolve",
    "Motion",
    "Pose",
    "Posture",
    "Skeleton",
    "Target",
    "forward_kinematics",
    "hold_orientation",
    "joint_positions",
    "read_amc",
    "read_asf",
    "read_bvh",
    "read_joint_limits",
    "solve_frames",
    "solve_ik",
    "warm_start",
    "write_amc",
    "write_asf",
    "write_bvh",
]
