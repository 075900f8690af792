"""Motion capture (Acclaim ASF/AMC and BVH): reading, writing, forward and inverse kinematics.

Pure numpy computation; nothing here imports OpenGL or the viewer.
"""

from .amc import read_amc, write_amc
from .asf import read_asf
from .asf_write import write_asf
from .bvh import read_bvh
from .bvh_write import write_bvh
from .chain import Chain
from .contacts import Contacts, detect_contacts
from .edits import Edits
from .errors import FormatError
from .feet import Lock, LockResult, foot_skate, lock_feet, plan_locks
from .fk import Pose, forward_kinematics
from .history import History
from .ik import IKResult, IKSolve, solve_ik
from .ik_options import IKOptions
from .joint_limits import read_joint_limits
from .joints import joint_positions
from .motion import Motion, Posture
from .sidecar import read_sidecar, sidecar_path, write_sidecar
from .skeleton import Skeleton
from .solve_frames import FramesResult, solve_frames, warm_start
from .target import Target, hold_orientation
from .warp import DisplacementKeys, Key, apply_keys, key_from_posture

__all__ = [
    "Chain",
    "Contacts",
    "DisplacementKeys",
    "Edits",
    "FormatError",
    "FramesResult",
    "History",
    "IKOptions",
    "IKResult",
    "IKSolve",
    "Key",
    "Lock",
    "LockResult",
    "Motion",
    "Pose",
    "Posture",
    "Skeleton",
    "Target",
    "apply_keys",
    "detect_contacts",
    "foot_skate",
    "forward_kinematics",
    "hold_orientation",
    "joint_positions",
    "key_from_posture",
    "lock_feet",
    "plan_locks",
    "read_amc",
    "read_asf",
    "read_bvh",
    "read_joint_limits",
    "read_sidecar",
    "sidecar_path",
    "solve_frames",
    "solve_ik",
    "warm_start",
    "write_amc",
    "write_asf",
    "write_bvh",
    "write_sidecar",
]
