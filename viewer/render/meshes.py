"""Unit meshes the renderer instances: a bone cylinder and a joint sphere.

Each mesh is returned as interleaved vertices (position, normal) and triangle
indices, ready for one vertex buffer and one index buffer.
"""

from __future__ import annotations

import numpy as np


def cylinder(segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder of radius 1 from y = 0 to y = 1.

    Parameters
    ----------
    segments : int
        Number of sides.

    Returns
    -------
    vertices : ndarray of float32, shape (V, 6)
        Position and unit normal per vertex.
    indices : ndarray of uint32, shape (T, 3)
        Counter-clockwise triangles seen from outside.
    """
    angle = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.c_[np.cos(angle), np.zeros(segments), -np.sin(angle)]
    up = np.array([0.0, 1.0, 0.0])
    side_low = np.c_[ring, ring]
    side_high = np.c_[ring + up, ring]
    cap_low = np.c_[ring, np.tile(-up, (segments, 1))]
    cap_high = np.c_[ring + up, np.tile(up, (segments, 1))]
    centres = np.array([[0, 0, 0, 0, -1, 0], [0, 1, 0, 0, 1, 0]], dtype=float)
    vertices = np.vstack([side_low, side_high, cap_low, cap_high, centres])
    i = np.arange(segments)
    j = (i + 1) % segments
    low, high = i, segments + i
    low_next, high_next = j, segments + j
    side = np.r_[np.c_[low, low_next, high_next], np.c_[low, high_next, high]]
    centre_low, centre_high = 4 * segments, 4 * segments + 1
    bottom = np.c_[np.full(segments, centre_low), 2 * segments + j, 2 * segments + i]
    top = np.c_[np.full(segments, centre_high), 3 * segments + i, 3 * segments + j]
    indices = np.vstack([side, bottom, top])
    return vertices.astype(np.float32), indices.astype(np.uint32)


def sphere(rings: int = 8, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radius 1 around the origin.

    Parameters
    ----------
    rings : int
        Number of latitude bands.
    segments : int
        Number of longitude bands.

    Returns
    -------
    vertices : ndarray of float32, shape (V, 6)
        Position and unit normal (equal for a unit sphere) per vertex.
    indices : ndarray of uint32, shape (T, 3)
        Counter-clockwise triangles seen from outside.
    """
    theta = np.linspace(0.0, np.pi, rings + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    points = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], axis=-1)
    points = points.reshape(-1, 3)
    row = segments + 1
    r, s = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    a = (r * row + s).ravel()
    b = a + row
    indices = np.r_[np.c_[a, b, b + 1], np.c_[a, b + 1, a + 1]]
    return np.c_[points, points].astype(np.float32), indices.astype(np.uint32)
