"""Which reader and writer a file needs, by its extension, for the CLI and the viewer alike.

A BVH file (``.bvh``) holds a skeleton and its motion; an ASF file
(``.asf``) a skeleton, and an AMC file (``.amc``) a motion of it; a JSON
(``.json``) or TOML (``.toml``) file joint limits for a skeleton
(:func:`kinematics.read_joint_limits`). Extensions are compared without
regard to case.
"""

from __future__ import annotations

from pathlib import Path

from ..core.motion import CMU_FRAME_RATE, Motion
from ..core.skeleton import Skeleton
from .amc import read_amc, write_amc
from .asf import read_asf
from .asf_write import asf_skeleton, write_asf
from .bvh import read_bvh
from .bvh_write import write_bvh

ASF_SUFFIX = ".asf"
"""An Acclaim skeleton."""
AMC_SUFFIX = ".amc"
"""An Acclaim motion, read against its ASF skeleton."""
BVH_SUFFIX = ".bvh"
"""A BVH file: a skeleton and its motion."""
MOTION_SUFFIXES = (BVH_SUFFIX, AMC_SUFFIX)
"""Extensions of the motion files written (:func:`write_motion`)."""
JOINT_LIMITS_SUFFIXES = (".json", ".toml")
"""Joint-limit files (:func:`kinematics.read_joint_limits`), applied to a skeleton."""
SUFFIXES = (ASF_SUFFIX, AMC_SUFFIX, BVH_SUFFIX, *JOINT_LIMITS_SUFFIXES)
"""Extensions of every file read."""


def is_bvh(path: Path) -> bool:
    """Whether ``path`` names a BVH file (by extension)."""
    return Path(path).suffix.lower() == BVH_SUFFIX


def read_motion_files(
    skeleton_path: Path, motion_path: Path | None, frame_rate: float = CMU_FRAME_RATE
) -> tuple[Skeleton, Motion | None]:
    """A BVH file, or an ASF with an optional AMC, as a skeleton and its motion.

    Parameters
    ----------
    skeleton_path : Path
        A ``.bvh`` file, or else an ASF skeleton.
    motion_path : Path or None
        The AMC motion of the ASF; ``None`` for a BVH file (which holds its
        motion) or for an ASF alone.
    frame_rate : float
        Frames per second of the AMC (the file does not say), Hz.

    Returns
    -------
    skeleton : Skeleton
    motion : Motion or None
        ``None`` for an ASF without an AMC.

    Raises
    ------
    ValueError
        A ``motion_path`` given with a BVH file.
    FormatError
        A file is malformed.
    OSError
        A file cannot be read.
    """
    if is_bvh(skeleton_path):
        if motion_path is not None:
            raise ValueError(f"a BVH file holds its motion; unexpected {motion_path}")
        return read_bvh(skeleton_path)
    skeleton = read_asf(skeleton_path)
    if motion_path is None:
        return skeleton, None
    return skeleton, read_amc(motion_path, skeleton, frame_rate=frame_rate)


def write_motion(output: Path, skeleton: Skeleton, motion: Motion, asf_beside: bool) -> Path | None:
    """Write ``motion`` as BVH or AMC, as the extension of ``output`` asks.

    Parameters
    ----------
    output : Path
        Ending in ``.bvh`` or ``.amc``.
    skeleton : Skeleton
    motion : Motion
    asf_beside : bool
        For AMC, also write the skeleton as ``output`` with the extension
        ``.asf`` (an AMC file needs its ASF; a BVH skeleton has none).

    Returns
    -------
    asf : Path or None
        The ASF written beside the AMC, if any.
    """
    if is_bvh(output):
        write_bvh(output, skeleton, motion)
        return None
    if not asf_beside:
        write_amc(output, motion, skeleton)
        return None
    asf = output.with_suffix(ASF_SUFFIX)
    write_asf(asf, skeleton)
    write_amc(output, motion, asf_skeleton(skeleton))
    return asf
