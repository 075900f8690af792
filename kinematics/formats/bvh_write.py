"""Writing any skeleton and motion (BVH or ASF/AMC) as a BVH file.

Every bone but the helpers (see :mod:`kinematics.formats.bvh`) becomes a joint at the
bone's start; a bone whose end is an end site (an ASF leaf) gets an
``End Site`` there. A joint's ``OFFSET`` is the rest-pose vector from its
parent joint (for an ASF bone: the parent bone's ``direction · length``).

Channels: a bone with ``C = I`` (every BVH skeleton, and ASF bones with
``axis 0 0 0``, such as the CMU root) keeps its dofs, written as channels by
:func:`dofs_to_channels`, and its values as they are. Any other bone with
rotational dofs gets three rotation channels, the outermost first in the
reverse of its dof order, whose angles are the Euler angles of
``C_b · M_b · C_b^-1`` for every frame, so the joint turns exactly as the
bone does; translation dofs of such a bone become three position channels
holding ``OFFSET + C_b · t_b``.

Values taken as they are get the shortest text that reads back to the same
float (so read -> write -> read is exact); values computed here (Euler
angles, radians turned to degrees, offsets added) are rounded to 10
decimals, far below 1e-6 of any position.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..core.rotations import AXIS_LETTERS, euler_to_matrix
from ..core.skeleton import ROTATION_DOFS, TRANSLATION_DOFS, Skeleton
from .atomic import atomic_write_text
from .bvh_hierarchy import span_geometry


def dofs_to_channels(dofs: tuple[str, ...]) -> list[str]:
    """BVH channel names of a bone's dofs: rotations reversed in their slots.

    The inverse of :func:`kinematics.formats.bvh_hierarchy.channels_to_dofs`: ``("tx", "ty",
    "tz", "rx", "ry", "rz")`` gives ``Xposition Yposition Zposition Zrotation
    Yrotation Xrotation``. ``l`` dofs have no channel.
    """
    rotations = [d for d in dofs if d in ROTATION_DOFS][::-1]
    channels, taken = [], 0
    for dof in dofs:
        if dof in ROTATION_DOFS:
            channels.append(f"{rotations[taken][1].upper()}rotation")
            taken += 1
        elif dof in TRANSLATION_DOFS:
            channels.append(f"{dof[1].upper()}position")
    return channels


def write_bvh(path: str | Path, skeleton: Skeleton, motion: Motion) -> None:
    """Write a skeleton and its motion as BVH, atomically.

    Parameters
    ----------
    path : str or Path
        Replaced only once the whole new content is on disk.
    skeleton : Skeleton
        From :func:`kinematics.read_bvh` or :func:`kinematics.read_asf`.
    motion : Motion
        Angles in either unit (written in degrees); see the module docstring
        for how values are written. The frame time
        is ``motion.frame_time`` when it matches ``frame_rate``, else
        :func:`frame_time_for` the rate.

    Raises
    ------
    ValueError
        When a bone stretches (non-zero ``l`` dof values; BVH has no stretch)
        or a name is not one word.
    """
    if np.any(motion.stretch != 0.0):
        bone = skeleton.bone_names[int(np.flatnonzero(np.any(motion.stretch != 0.0, axis=0))[0])]
        raise ValueError(f"BVH has no bone stretch, but bone {bone!r} has non-zero 'l' values")
    for name in skeleton.bone_names:
        if not name or any(c.isspace() or c in "{}" for c in name):
            raise ValueError(f"bone name {name!r} cannot be a BVH joint name (one word, no braces)")
    layout = _Layout(skeleton, motion)
    lines = ["HIERARCHY"]
    _write_joint(lines, layout, 0, 0)
    frame_time = motion.frame_time
    if frame_time is None or 1.0 / frame_time != motion.frame_rate:
        frame_time = frame_time_for(motion.frame_rate)
    lines += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {frame_time!r}"]
    texts = [
        [repr(round(v, 10)) for v in column.tolist()]
        if computed
        else list(map(repr, column.tolist()))
        for column, computed in layout.columns
    ]
    lines += map(" ".join, zip(*texts, strict=True)) if texts else [""] * motion.num_frames
    atomic_write_text(path, "\n".join(lines) + "\n")


class _Layout:
    """The BVH joints of a skeleton: children, offsets, channels and their values."""

    def __init__(self, skeleton: Skeleton, motion: Motion):
        self.skeleton = skeleton
        count = skeleton.num_bones
        self.joint_of = np.arange(count)
        for b in range(1, count):
            if skeleton.helper[b]:
                self.joint_of[b] = self.joint_of[skeleton.parent[b]]
        self.items: dict[int, list[tuple[str, int]]] = {b: [] for b in skeleton.visible_bones}
        for b in range(1, count):
            owner = int(self.joint_of[skeleton.parent[b]])
            if skeleton.helper[b]:
                if skeleton.end_site[b]:
                    self.items[owner].append(("end", b))
            else:
                self.items[owner].append(("joint", b))
        for b in skeleton.visible_bones:
            if skeleton.end_site[b]:
                self.items[b].append(("end", b))
        angles = np.degrees(motion.angles) if not motion.degrees else motion.angles
        self.converted = not motion.degrees
        self.channels: dict[int, list[str]] = {}
        self.offsets: dict[int, np.ndarray] = {}
        self.columns: list[tuple[np.ndarray, bool]] = []
        for b in skeleton.visible_bones:
            self.add_joint(b, angles, motion.translation)

    def add_joint(self, b: int, angles: np.ndarray, translation: np.ndarray) -> None:
        skeleton = self.skeleton
        parent = skeleton.parent[b]
        offset = skeleton.rest_translation[0].copy() if parent < 0 else self.span_to(parent)
        rest = skeleton.rest_translation[b]
        dofs = [d for d in skeleton.dofs[b] if d != "l"]
        moved = [TRANSLATION_DOFS.index(d) for d in dofs if d in TRANSLATION_DOFS]
        axis = skeleton.axis[b]
        if np.array_equal(axis, np.eye(3)):
            channels = dofs_to_channels(tuple(dofs))
            columns = []
            for channel in channels:
                k = AXIS_LETTERS.index(channel[0].lower())
                if channel.endswith("rotation"):
                    columns.append((angles[:, b, k], self.converted))
                else:
                    base = 0.0 if parent < 0 else offset[k]
                    columns.append((base + translation[:, b, k], base != 0.0))
        else:
            channels, columns = [], []
            if moved:
                channels += [f"{a}position" for a in "XYZ"]
                if parent < 0:
                    shifted = translation[:, 0]
                else:
                    shifted = offset + translation[:, b] @ axis.T
                columns += [(column, True) for column in shifted.T]
            if skeleton.dof_mask[b].any():
                order = skeleton.rotation_order[b]
                channels += [f"{AXIS_LETTERS[a].upper()}rotation" for a in order[::-1]]
                mask = np.where(skeleton.dof_mask[b], 1.0, 0.0)
                local = euler_to_matrix(np.radians(angles[:, b] * mask)[:, None], order)[:, 0]
                turned = axis @ local @ axis.T
                euler = np.degrees(matrix_to_euler_exact(turned, tuple(order)))
                columns += [(euler[:, a], True) for a in order[::-1]]
        for k in moved:
            offset[k] = offset[k] + rest[k] if parent >= 0 else offset[k]
        self.channels[b] = channels
        self.offsets[b] = _vector(offset) if moved or parent < 0 else self.span_text(parent)
        self.columns += columns

    def span_to(self, bone: int) -> np.ndarray:
        """Rest vector from the joint owning ``bone`` to the end of ``bone``."""
        skeleton, total = self.skeleton, np.zeros(3)
        path = [bone]
        while skeleton.helper[path[-1]]:
            path.append(int(skeleton.parent[path[-1]]))
        for b in reversed(path):
            total = total + skeleton.direction[b] * skeleton.length[b]
        return total

    def span_text(self, bone: int) -> str:
        """:meth:`span_to` as text that reads back to the same direction and length."""
        skeleton = self.skeleton
        span = self.span_to(bone)
        if not np.array_equal(span, skeleton.direction[bone] * skeleton.length[bone]):
            return _vector(span)
        wanted = (skeleton.direction[bone], skeleton.length[bone])
        for digits in range(1, 18):
            text = [f"{v:.{digits}g}" for v in span]
            direction, length = span_geometry(np.array([[float(t) for t in text]]))
            if np.array_equal(direction[0], wanted[0]) and length[0] == wanted[1]:
                return " ".join(text)
        return _vector(span)


def frame_time_for(frame_rate: float) -> float:
    """The BVH ``Frame Time`` of a frame rate: the shortest decimal whose inverse is the rate.

    Parameters
    ----------
    frame_rate : float
        Frames per second, Hz (positive).

    Returns
    -------
    frame_time : float
        Seconds per frame: of the decimals with 1 to 17 significant digits
        near ``1 / frame_rate``, the shortest ``t`` with ``1 / t ==
        frame_rate`` (a rate read from ``Frame Time: 0.0333333`` gives
        0.0333333 back, where ``1 / frame_rate`` would be
        0.033333300000000004); ``1 / frame_rate`` when none has.
    """
    exact = 1.0 / frame_rate
    for digits in range(1, 18):
        frame_time = float(f"{exact:.{digits}g}")
        if 1.0 / frame_time == frame_rate:
            return frame_time
    return exact


def _write_joint(lines: list[str], layout: _Layout, b: int, depth: int) -> None:
    indent = "\t" * depth
    skeleton = layout.skeleton
    keyword = "ROOT" if depth == 0 else "JOINT"
    lines += [f"{indent}{keyword} {skeleton.bone_names[b]}", f"{indent}{{"]
    inner = indent + "\t"
    lines.append(f"{inner}OFFSET {layout.offsets[b]}")
    channels = layout.channels[b]
    lines.append(f"{inner}CHANNELS {len(channels)}" + "".join(f" {c}" for c in channels))
    for kind, child in layout.items[b]:
        if kind == "joint":
            _write_joint(lines, layout, child, depth + 1)
        else:
            tip = layout.span_text(child)
            lines += [f"{inner}End Site", f"{inner}{{", f"{inner}\tOFFSET {tip}"]
            lines.append(f"{inner}}}")
    lines.append(f"{indent}}}")


def _vector(values: np.ndarray) -> str:
    return " ".join(map(repr, (float(v) + 0.0 for v in values)))


def matrix_to_euler_exact(rotation: np.ndarray, order: tuple[int, int, int]) -> np.ndarray:
    """Euler angles that compose back to ``rotation`` to rounding, near gimbal lock too.

    Parameters
    ----------
    rotation : ndarray, shape (..., 3, 3)
    order : tuple of 3 int
        Axis indices in the order applied: ``R = R[o2] · R[o1] · R[o0]``.

    Returns
    -------
    angles : ndarray, shape (..., 3)
        Radians about x, y, z (indexed by axis).

    Notes
    -----
    The middle angle comes from ``atan2`` (accurate where ``arcsin`` is not),
    the first from the last row as in :func:`kinematics.core.rotations.matrix_to_euler`,
    and the last from what remains once the first two are undone, so that the
    composition matches even when the first is ill-determined.
    """
    rotation = np.asarray(rotation, dtype=np.float64)
    i, j, k = order
    sign = 1.0 if (j - i) % 3 == 1 else -1.0
    cosine = np.hypot(rotation[..., k, j], rotation[..., k, k])
    middle = np.arctan2(-sign * rotation[..., k, i], cosine)
    first = np.where(
        cosine > 1e-12,
        np.arctan2(sign * rotation[..., k, j], rotation[..., k, k]),
        0.0,
    )
    angles = np.zeros(rotation.shape[:-2] + (3,))
    angles[..., i] = first
    angles[..., j] = middle
    undone = np.zeros_like(angles)
    undone[..., i] = first
    undone[..., j] = middle
    partial = euler_to_matrix(undone[..., None, :], np.array([i, j, k]))[..., 0, :, :]
    rest = rotation @ np.swapaxes(partial, -1, -2)
    a, b = (k + 1) % 3, (k + 2) % 3
    angles[..., k] = np.arctan2(rest[..., b, a], rest[..., a, a])
    return angles
