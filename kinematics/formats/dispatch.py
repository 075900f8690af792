"""Which reader and writer a file needs, by its extension, for the CLI and the viewer alike.

A BVH file (``.bvh``) holds a skeleton and its motion, a glTF file
(``.glb``, ``.gltf``) a skeleton and any number of motions (its
animations); an ASF file (``.asf``) a skeleton, and an AMC file (``.amc``)
a motion of it; a JSON (``.json``) or TOML (``.toml``) file joint limits for
a skeleton (:func:`kinematics.read_joint_limits`). Extensions are compared
without regard to case.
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
from .gltf import GLB_SUFFIX, GLTF_SUFFIX

ASF_SUFFIX = ".asf"
"""An Acclaim skeleton."""
AMC_SUFFIX = ".amc"
"""An Acclaim motion, read against its ASF skeleton."""
BVH_SUFFIX = ".bvh"
"""A BVH file: a skeleton and its motion."""
GLTF_SUFFIXES = (GLB_SUFFIX, GLTF_SUFFIX)
"""glTF 2.0 files: binary, or JSON."""
MOTION_SUFFIXES = (BVH_SUFFIX, AMC_SUFFIX, *GLTF_SUFFIXES)
"""Extensions of the motion files written (:func:`write_motion`)."""
JOINT_LIMITS_SUFFIXES = (".json", ".toml")
"""Joint-limit files (:func:`kinematics.read_joint_limits`), applied to a skeleton."""
SUFFIXES = (ASF_SUFFIX, AMC_SUFFIX, BVH_SUFFIX, *GLTF_SUFFIXES, *JOINT_LIMITS_SUFFIXES)
"""Extensions of every file read."""


def is_bvh(path: Path) -> bool:
    """Whether ``path`` names a BVH file (by extension)."""
    return Path(path).suffix.lower() == BVH_SUFFIX


def is_gltf(path: Path) -> bool:
    """Whether ``path`` names a glTF file (by extension)."""
    return Path(path).suffix.lower() in GLTF_SUFFIXES


def holds_skeleton(path: Path) -> bool:
    """Whether ``path`` names a file with its own skeleton and motions (BVH, glTF)."""
    return is_bvh(path) or is_gltf(path)


def read_named_motions(
    skeleton_path: Path, motion_path: Path | None, frame_rate: float = CMU_FRAME_RATE
) -> tuple[Skeleton, dict[str, Motion]]:
    """A BVH or glTF file, or an ASF with an optional AMC, as a skeleton and its named motions.

    Parameters
    ----------
    skeleton_path, motion_path, frame_rate
        As :func:`read_motion_files` takes them.

    Returns
    -------
    skeleton : Skeleton
    motions : dict of str to Motion
        A glTF file's animations by name; the motion of a BVH file or of the
        AMC by the file's name; none for an ASF alone.
    """
    if is_gltf(skeleton_path):
        if motion_path is not None:
            raise ValueError(f"a glTF file holds its motions; unexpected {motion_path}")
        from .gltf.read import read_gltf  # pygltflib only when a glTF file is read

        return read_gltf(skeleton_path)
    skeleton, motion = read_motion_files(skeleton_path, motion_path, frame_rate)
    if motion is None:
        return skeleton, {}
    return skeleton, {Path(motion_path or skeleton_path).name: motion}


def read_motion_files(
    skeleton_path: Path, motion_path: Path | None, frame_rate: float = CMU_FRAME_RATE
) -> tuple[Skeleton, Motion | None]:
    """A BVH file, or an ASF with an optional AMC, as a skeleton and its motion.

    Parameters
    ----------
    skeleton_path : Path
        A ``.bvh`` or glTF file, or else an ASF skeleton.
    motion_path : Path or None
        The AMC motion of the ASF; ``None`` for a BVH or glTF file (which
        holds its motion) or for an ASF alone.
    frame_rate : float
        Frames per second of the AMC (the file does not say), Hz.

    Returns
    -------
    skeleton : Skeleton
    motion : Motion or None
        ``None`` for an ASF without an AMC; a glTF file's first animation
        (``None`` without any).

    Raises
    ------
    ValueError
        A ``motion_path`` given with a BVH or glTF file.
    FormatError
        A file is malformed.
    OSError
        A file cannot be read.
    """
    if is_bvh(skeleton_path):
        if motion_path is not None:
            raise ValueError(f"a BVH file holds its motion; unexpected {motion_path}")
        return read_bvh(skeleton_path)
    if is_gltf(skeleton_path):
        skeleton, motions = read_named_motions(skeleton_path, motion_path)
        return skeleton, next(iter(motions.values()), None)
    skeleton = read_asf(skeleton_path)
    if motion_path is None:
        return skeleton, None
    return skeleton, read_amc(motion_path, skeleton, frame_rate=frame_rate)


def write_motion(output: Path, skeleton: Skeleton, motion: Motion, asf_beside: bool) -> Path | None:
    """Write ``motion`` as BVH, AMC or glTF, as the extension of ``output`` asks.

    Parameters
    ----------
    output : Path
        Ending in ``.bvh``, ``.amc``, ``.glb`` or ``.gltf`` (one animation,
        named after the file, in metres with y up: :func:`kinematics.write_gltf`).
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
    if is_gltf(output):
        from .gltf.write import write_gltf  # pygltflib only when a glTF file is written

        write_gltf(output, skeleton, {Path(output).stem: motion})
        return None
    if not asf_beside:
        write_amc(output, motion, skeleton)
        return None
    asf = output.with_suffix(ASF_SUFFIX)
    write_asf(asf, skeleton)
    write_amc(output, motion, asf_skeleton(skeleton))
    return asf
