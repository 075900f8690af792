"""Rays from the mouse cursor: which target or joint it points at, and where a drag moves it.

All positions are display-space metres (the camera's world); cursor positions
are window pixels with the origin at the top left, in the same units as the
``size`` given (screen points for the mouse).
"""

from __future__ import annotations

import numpy as np

from ..model.camera import OrbitCamera

PICK_RADIUS = 0.06
"""Metres: a little more than a target sphere's radius, so it is easy to grab."""
JOINT_PICK_RADIUS = 0.045
"""Metres: how near the ray a joint is grabbed, a little more than twice a joint sphere's radius."""


def target_points(targets, scene) -> np.ndarray:
    """Display positions of IK targets, shape (T, 3), metres.

    Parameters
    ----------
    targets : sequence of viewer.model.ik_session.IKTarget
        Their positions are in file length units.
    scene : viewer.model.scene.Scene
        Maps file points to display space (:meth:`~viewer.model.scene.Scene.to_display`).
    """
    if not targets:
        return np.zeros((0, 3))
    return scene.to_display(np.array([target.position for target in targets]))


def cursor_ray(
    camera: OrbitCamera, cursor: tuple[float, float], size: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """The ray from the eye through the cursor.

    Parameters
    ----------
    camera : OrbitCamera
    cursor : tuple of float
        Cursor x (right) and y (down) from the window's top-left corner.
    size : tuple of float
        Window width and height in the cursor's units.

    Returns
    -------
    origin : ndarray, shape (3,)
        A point on the near plane, metres.
    direction : ndarray, shape (3,)
        Unit direction away from the eye.
    """
    width, height = size
    ndc_x = 2.0 * cursor[0] / width - 1.0
    ndc_y = 1.0 - 2.0 * cursor[1] / height
    inverse = np.linalg.inv(camera.view_projection(width / height))
    near = inverse @ np.array([ndc_x, ndc_y, -1.0, 1.0])
    far = inverse @ np.array([ndc_x, ndc_y, 1.0, 1.0])
    near, far = near[:3] / near[3], far[:3] / far[3]
    direction = far - near
    return near, direction / np.linalg.norm(direction)


def ray_plane(
    origin: np.ndarray, direction: np.ndarray, point: np.ndarray, normal: np.ndarray
) -> np.ndarray | None:
    """Where a ray meets a plane.

    Parameters
    ----------
    origin, direction : ndarray, shape (3,)
        The ray; ``direction`` need not be unit.
    point, normal : ndarray, shape (3,)
        A point on the plane and its normal.

    Returns
    -------
    hit : ndarray, shape (3,) or None
        The intersection; ``None`` when the ray is parallel to the plane or
        the plane lies behind the origin.
    """
    facing = float(np.dot(direction, normal))
    if abs(facing) < 1e-9:
        return None
    distance = float(np.dot(point - origin, normal)) / facing
    if distance < 0.0:
        return None
    return origin + distance * direction


def pick_sphere(
    origin: np.ndarray, direction: np.ndarray, centres: np.ndarray, radius: float
) -> int | None:
    """The nearest sphere a ray passes through.

    Parameters
    ----------
    origin, direction : ndarray, shape (3,)
        The ray; ``direction`` unit.
    centres : ndarray, shape (N, 3)
        Sphere centres, metres.
    radius : float
        Radius of every sphere, metres.

    Returns
    -------
    index : int or None
        Row of ``centres`` hit first along the ray, ``None`` for none.
    """
    if len(centres) == 0:
        return None
    offset = np.asarray(centres, dtype=float) - origin
    along = offset @ direction
    miss = np.sum(offset**2, axis=1) - along**2
    hit = (miss <= radius**2) & (along > 0.0)
    if not hit.any():
        return None
    return int(np.flatnonzero(hit)[np.argmin(along[hit])])


def drag_point(
    camera: OrbitCamera,
    cursor: tuple[float, float],
    size: tuple[float, float],
    through: np.ndarray,
) -> np.ndarray | None:
    """The point under the cursor in the camera-facing plane through ``through``.

    Parameters
    ----------
    camera : OrbitCamera
    cursor, size : tuple of float
        As for :func:`cursor_ray`.
    through : ndarray, shape (3,)
        A point of the plane (the dragged target), metres.

    Returns
    -------
    point : ndarray, shape (3,) or None
        Metres; ``None`` if the plane cannot be hit (never for a point in
        front of the camera).
    """
    origin, direction = cursor_ray(camera, cursor, size)
    return ray_plane(origin, direction, through, camera.forward())


def pick_nearest(
    origin: np.ndarray, direction: np.ndarray, points: np.ndarray, radius: float
) -> int | None:
    """The point nearest the ray among those within ``radius`` of it, in front of ``origin``.

    Joints crowd (a hand's, a shoulder's): the one the cursor is nearest to
    wins, not the first along the ray.

    Parameters
    ----------
    origin, direction : ndarray, shape (3,)
        The ray; ``direction`` unit.
    points : ndarray, shape (N, 3)
        Metres.
    radius : float
        Metres.

    Returns
    -------
    index : int or None
        Row of ``points``, ``None`` for none.
    """
    if len(points) == 0:
        return None
    offset = np.asarray(points, dtype=float) - origin
    along = offset @ direction
    miss = np.sum(offset**2, axis=1) - along**2
    miss[along <= 0.0] = np.inf
    nearest = int(np.argmin(miss))
    return nearest if miss[nearest] <= radius**2 else None
