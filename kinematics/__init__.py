"""Motion capture (Acclaim ASF/AMC and BVH): reading, writing, forward and inverse kinematics.

Pure numpy computation; nothing here imports OpenGL or the viewer.
"""

from .core.fk import Pose, forward_kinematics
from .core.joints import joint_positions, up_axis
from .core.motion import Motion, Posture
from .core.skeleton import Skeleton
from .edit.contacts import Contacts, detect_contacts
from .edit.edits import Edits
from .edit.feet import Lock, LockResult, foot_skate, lock_feet, plan_locks
from .edit.history import History
from .edit.sidecar import read_sidecar, sidecar_path, write_sidecar
from .edit.warp import DisplacementKeys, Key, apply_keys, key_from_posture
from .formats.amc import read_amc, write_amc
from .formats.asf import read_asf
from .formats.asf_write import write_asf
from .formats.bvh import read_bvh
from .formats.bvh_write import write_bvh
from .formats.errors import FormatError
from .formats.joint_limits import read_joint_limits
from .ik.chain import Chain
from .ik.frames import FramesResult, solve_frames, warm_start
from .ik.options import IKOptions
from .ik.solve import IKResult, IKSolve, solve_ik
from .ik.target import Target, hold_orientation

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
    "up_axis",
    "warm_start",
    "write_amc",
    "write_asf",
    "write_bvh",
    "write_sidecar",
]
