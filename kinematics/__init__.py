"""Motion capture (Acclaim ASF/AMC, BVH and glTF): reading, writing, forward and inverse kinematics.

Pure numpy computation; nothing here imports OpenGL or the viewer. The names
below are imported when first used (PEP 562), so a program that needs only
some of them (``kinematics --version``, a reader) does not pay for the
compiled kernels (numba) or the study's figure (matplotlib).
"""

from __future__ import annotations

from importlib import import_module

PUBLIC = {
    "Balance": "ik.balance",
    "Chain": "ik.chain",
    "Contacts": "edit.contacts",
    "DisplacementKeys": "edit.warp",
    "Edits": "edit.edits",
    "FormatError": "formats.errors",
    "FramesResult": "ik.frames",
    "History": "edit.history",
    "IKOptions": "ik.options",
    "IKResult": "ik.solve",
    "IKSolve": "ik.solve",
    "Key": "edit.warp",
    "Lock": "edit.feet",
    "LockResult": "edit.feet",
    "Motion": "core.motion",
    "Pose": "core.fk",
    "Posture": "core.motion",
    "SegmentMasses": "core.mass",
    "RetargetMap": "edit.retarget_map",
    "Skeleton": "core.skeleton",
    "Target": "ik.target",
    "apply_keys": "edit.warp",
    "center_of_mass": "core.mass",
    "detect_contacts": "edit.contacts",
    "find_retarget_map": "edit.retarget_map",
    "foot_skate": "edit.feet",
    "forward_kinematics": "core.fk",
    "hold_orientation": "ik.target",
    "joint_positions": "core.joints",
    "key_from_posture": "edit.warp",
    "lock_feet": "edit.feet",
    "pin": "ik.target",
    "plan_locks": "edit.feet",
    "read_amc": "formats.amc",
    "read_asf": "formats.asf",
    "read_bvh": "formats.bvh",
    "read_gltf": "formats.gltf.read",
    "read_joint_limits": "formats.joint_limits",
    "read_retarget_map": "edit.retarget_map",
    "read_sidecar": "edit.sidecar",
    "sidecar_path": "edit.sidecar",
    "segment_masses": "core.mass",
    "retarget": "edit.retarget",
    "solve_frames": "ik.frames",
    "solve_ik": "ik.solve",
    "up_axis": "core.joints",
    "warm_start": "ik.frames",
    "write_amc": "formats.amc",
    "write_asf": "formats.asf_write",
    "write_bvh": "formats.bvh_write",
    "write_gltf": "formats.gltf.write",
    "write_retarget_map": "edit.retarget_map",
    "write_sidecar": "edit.sidecar",
}
"""Each public name and the module below this package that defines it."""

__all__ = sorted(PUBLIC)


def __getattr__(name: str):
    """The public ``name``, imported from its module on first use."""
    if name not in PUBLIC:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{PUBLIC[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
