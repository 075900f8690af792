"""Writing a skeleton as an Acclaim ASF 1.10 file (the inverse of :func:`kinematics.read_asf`).

Bone local frames C are written as ``axis`` angles in the ``XYZ`` order (the
CMU files' order), angles in the skeleton's unit; each angle triple is the
shortest decimal text whose matrix is the skeleton's C exactly, when one
with at most 17 significant digits exists. Helper bones of a BVH skeleton
are written as ordinary bones without dofs (ASF has no hidden bones); the
root is always called ``root`` in ASF. The root's ``position`` is
``Skeleton.root_position``, an offset that the AMC's root translation is
added to: for a BVH skeleton ``0`` on the axes of its root's position
channels (an AMC written from the BVH motion holds the root's positions as
they are).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..core.rotations import euler_to_matrix
from ..core.skeleton import Skeleton
from .atomic import atomic_write_text
from .bvh_write import matrix_to_euler_exact

_XYZ = (0, 1, 2)


def write_asf(path: str | Path, skeleton: Skeleton) -> None:
    """Write ``skeleton`` as ASF, atomically.

    Parameters
    ----------
    path : str or Path
        Replaced only once the whole new content is on disk.
    skeleton : Skeleton
        Any skeleton (read from ASF or BVH). Reading the file back gives the
        same bones, parents, dofs, limits and lengths, and directions and
        axes equal to rounding.

    Raises
    ------
    ValueError
        When a bone name cannot be written in ASF (not one word, has ``#``,
        starts with ``:``, or a bone other than the root is called ``root``).
    """
    for name in skeleton.bone_names[1:]:
        if (
            name == "root"
            or not name
            or name.startswith(":")
            or "#" in name
            or len(name.split()) != 1
        ):
            raise ValueError(f"bone name {name!r} cannot be written in an ASF file")
    scale = math.pi / 180.0 if skeleton.degrees else 1.0
    out = [
        "# written by kinematics",
        f":version {skeleton.version}",
        f":name {skeleton.name}",
        ":units",
        f"  mass {skeleton.mass_unit!r}",
        f"  length {skeleton.length_unit!r}",
        f"  angle {'deg' if skeleton.degrees else 'rad'}",
    ]
    if skeleton.documentation:
        out.append(":documentation")
        out += [f"  {line}" for line in skeleton.documentation.split("\n")]
    out += [
        ":root",
        f"  order {' '.join(d.upper() for d in skeleton.dofs[0])}",
        "  axis XYZ",
        f"  position {_numbers(skeleton.root_position)}",
        f"  orientation {_axis_text(skeleton.axis[0], scale)}",
        ":bonedata",
    ]
    for b in range(1, skeleton.num_bones):
        out += [
            "  begin",
            f"    id {b}",
            f"    name {skeleton.bone_names[b]}",
            f"    direction {_direction_text(skeleton.direction[b])}",
            f"    length {float(skeleton.length[b])!r}",
            f"    axis {_axis_text(skeleton.axis[b], scale)} XYZ",
        ]
        if skeleton.dofs[b]:
            out.append(f"    dof {' '.join(skeleton.dofs[b])}")
        for k, (low, high) in enumerate(skeleton.dof_limits[b]):
            out.append(f"    {'limits' if k == 0 else '      '} ({low!r} {high!r})")
        out.append("  end")
    out += [":hierarchy", "  begin"]
    for b, name in enumerate(skeleton.bone_names):
        children = skeleton.children(b)
        if children:
            names = " ".join(skeleton.bone_names[c] for c in children)
            out.append(f"    {'root' if b == 0 else name} {names}")
    out.append("  end")
    atomic_write_text(path, "\n".join(out) + "\n")


def asf_skeleton(skeleton: Skeleton) -> Skeleton:
    """``skeleton`` with its root called ``root``, as ASF names it (for ``write_amc``).

    A BVH root (``Hips``) becomes ``root``; every other bone and array is shared.
    """
    if skeleton.bone_names[0] == "root":
        return skeleton
    return dataclasses.replace(skeleton, bone_names=("root", *skeleton.bone_names[1:]))


def _numbers(values) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)


def _axis_text(axis: np.ndarray, scale: float) -> str:
    """The shortest ``XYZ`` angle triple (file units) whose matrix is ``axis`` exactly.

    ``read_asf`` multiplies degrees by ``pi / 180`` and composes; so does this check.
    """
    if np.array_equal(axis, np.eye(3)):
        return "0 0 0"
    angles = matrix_to_euler_exact(axis, _XYZ) / scale
    for digits in range(1, 18):
        text = [f"{a:.{digits}g}" for a in angles]
        rounded = np.array([float(t) for t in text]) * scale
        if np.array_equal(euler_to_matrix(rounded[None], _XYZ)[0], axis):
            return " ".join(text)
    return _numbers(angles)


def _direction_text(direction: np.ndarray) -> str:
    """The shortest text that :func:`kinematics.read_asf` normalises to ``direction`` exactly."""
    if not direction.any():
        return "0 0 0"
    for digits in range(1, 18):
        text = [f"{v:.{digits}g}" for v in direction]
        vector = np.array([float(t) for t in text])
        if np.array_equal(vector / np.linalg.norm(vector), direction):
            return " ".join(text)
    return _numbers(direction)
