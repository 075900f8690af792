"""A simple skinned mesh for a glTF file: a capsule round every bone, as the viewer draws them.

Tools that show only meshes (most web viewers, Unity's scene view) then
show the character. Each capsule follows one joint rigidly (weight 1): a
bone's capsule the joint the bone starts at, a helper's that of the joint
it hangs from. The sizes are the viewer's (it imports them from here): a
radius of a tenth of the bone's length, between 11 and 26 mm.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

BONE_RADIUS_PER_LENGTH = 0.1
MIN_BONE_RADIUS = 0.011
"""Metres."""
MAX_BONE_RADIUS = 0.026
"""Metres."""
BONE_COLOR = np.array([0.90, 0.45, 0.13])
"""Linear RGB of the bones."""
AROUND = 8
"""Vertices round a capsule."""
RINGS = 3
"""Rings of vertices on each end's half sphere, its pole aside."""


def bone_radii(length: np.ndarray, scale: float) -> np.ndarray:
    """Radius of each bone's capsule.

    Parameters
    ----------
    length : ndarray, shape (B,)
        Bone lengths, file units.
    scale : float
        Metres per file unit.

    Returns
    -------
    radius : ndarray, shape (B,)
        Metres; thin bones stay visible and long ones do not get fat.
    """
    return np.clip(length * scale * BONE_RADIUS_PER_LENGTH, MIN_BONE_RADIUS, MAX_BONE_RADIUS)


class Capsules(NamedTuple):
    """Triangles of capsules, each vertex bound to one joint.

    Attributes
    ----------
    position, normal : ndarray of float32, shape (V, 3)
        Metres in the rest pose; unit normals.
    joint : ndarray of int, shape (V,)
        The joint (index into the skin's joints) each vertex follows.
    triangles : ndarray of int, shape (T, 3)
        Vertex indices, counter-clockwise seen from outside.
    """

    position: np.ndarray
    normal: np.ndarray
    joint: np.ndarray
    triangles: np.ndarray


def capsules(start: np.ndarray, end: np.ndarray, radius: np.ndarray, joint: np.ndarray) -> Capsules:
    """Capsules from ``start`` to ``end`` of each segment.

    Parameters
    ----------
    start, end : ndarray, shape (S, 3)
        The segments' ends, metres (segments of length 0 are left out).
    radius : ndarray, shape (S,)
        Metres.
    joint : ndarray of int, shape (S,)
        The joint each segment follows.
    """
    keep = np.linalg.norm(end - start, axis=1) > 0.0
    start, end, radius, joint = start[keep], end[keep], radius[keep], joint[keep]
    sphere, upper, faces = _unit_capsule()
    count = len(sphere)
    positions, normals, joints, triangles = [], [], [], []
    for s in range(len(start)):
        axis = end[s] - start[s]
        length = np.linalg.norm(axis)
        along = axis / length
        side = np.cross(along, [1.0, 0.0, 0.0] if abs(along[0]) < 0.9 else [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side)
        frame = np.column_stack([side, np.cross(along, side), along])  # z along the bone
        normal = sphere @ frame.T
        positions.append(start[s] + radius[s] * normal + np.outer(upper * length, along))
        normals.append(normal)
        joints.append(np.full(count, joint[s]))
        triangles.append(faces + s * count)
    return Capsules(
        np.concatenate([np.zeros((0, 3)), *positions]).astype(np.float32),
        np.concatenate([np.zeros((0, 3)), *normals]).astype(np.float32),
        np.concatenate([np.zeros(0, dtype=np.intp), *joints]),
        np.concatenate([np.zeros((0, 3), dtype=np.intp), *triangles]),
    )


def _unit_capsule() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A capsule of radius 1 and length 0 along z: its unit normals, which of them belong to
    the end's half sphere (moved to the bone's end), and its triangles."""
    phi = np.linspace(0.0, 2.0 * np.pi, AROUND, endpoint=False)
    lower = np.linspace(-np.pi / 2, 0.0, RINGS + 1)[1:]  # the start's half sphere, to its equator
    angles = np.concatenate([lower, -lower[::-1]])  # then the end's, from its equator up
    rings = [
        np.column_stack(
            [np.cos(a) * np.cos(phi), np.cos(a) * np.sin(phi), np.full(AROUND, np.sin(a))]
        )
        for a in angles
    ]
    normal = np.concatenate([[[0.0, 0.0, -1.0]], *rings, [[0.0, 0.0, 1.0]]])
    upper = np.arange(len(normal)) >= 1 + RINGS * AROUND
    triangles = []
    last = len(normal) - 1
    for i in range(AROUND):
        j = (i + 1) % AROUND
        triangles.append((0, 1 + j, 1 + i))
        for ring in range(len(rings) - 1):
            a, b = 1 + ring * AROUND, 1 + (ring + 1) * AROUND
            triangles += [(a + i, a + j, b + j), (a + i, b + j, b + i)]
        top = 1 + (len(rings) - 1) * AROUND
        triangles.append((top + i, top + j, last))
    return normal, upper.astype(np.float64), np.array(triangles, dtype=np.intp)
