"""What "Balance" shows: the centre of mass, its ground projection, the support of the feet.

Plain numpy, no GL: the window draws these (:mod:`viewer.ui.posing_overlay`)
and the trace records them. The support polygon is the convex hull of the
points of the pinned feet (the start and end of each foot's bones) on the
ground; the body balances while its centre of mass is above it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from kinematics import Pose, Posture, Skeleton, forward_kinematics

from .posing import body_center, foot_bones
from .scene import Scene


class BalanceShape(NamedTuple):
    """The balance of one posture in display space (metres, y up).

    Attributes
    ----------
    center : ndarray, shape (3,)
        The centre of mass.
    ground : ndarray, shape (3,)
        Its projection on the floor.
    support : ndarray, shape (K, 3)
        The corners of the support polygon on the floor, in order round it
        (counter-clockwise in x, z); fewer than three for a point or a line,
        none without pinned feet.
    inside : bool
        Whether ``ground`` is within the support polygon.
    """

    center: np.ndarray
    ground: np.ndarray
    support: np.ndarray
    inside: bool


def balance_shape(scene: Scene, posture: Posture, feet: set[str], floor: float) -> BalanceShape:
    """The centre of mass of ``posture`` and the support of the ``feet``, on the floor ``floor``.

    Parameters
    ----------
    scene : Scene
    posture : Posture
    feet : set of str
        The pinned foot bones (:meth:`viewer.model.posing.Posing.support_feet`).
    floor : float
        The floor's height, metres.
    """
    skeleton = scene.skeleton
    pose = forward_kinematics(skeleton, posture)
    center = scene.to_display(body_center(skeleton, pose))
    ground = np.array([center[0], floor, center[2]])
    corners = convex_hull(scene.to_display(support_points(skeleton, pose, feet))[:, [0, 2]])
    support = np.column_stack([corners[:, 0], np.full(len(corners), floor), corners[:, 1]])
    return BalanceShape(center, ground, support, within(corners, ground[[0, 2]]))


def support_points(skeleton: Skeleton, pose: Pose, feet: set[str]) -> np.ndarray:
    """Start and end points of the bones (foot, toes) of the feet named, shape (N, 3), file units.

    Parameters
    ----------
    skeleton : Skeleton
    pose : Pose
    feet : set of str
        Foot bones (the first of each :func:`foot_bones` entry).
    """
    bones = [
        skeleton.bone_index(b) for foot in foot_bones(skeleton) if foot[0] in feet for b in foot
    ]
    if not bones:
        return np.zeros((0, 3))
    return np.concatenate([pose.start[bones], pose.end[bones]])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of plane points, counter-clockwise (Andrew's monotone chain).

    Parameters
    ----------
    points : ndarray, shape (N, 2)

    Returns
    -------
    hull : ndarray, shape (K, 2)
        Its corners, K <= N, without repeats; the points themselves when
        fewer than three differ.
    """
    unique = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(unique) < 3:
        return unique

    def half(ordered) -> list:
        kept: list = []
        for point in ordered:
            while len(kept) >= 2 and _turn(kept[-2], kept[-1], point) <= 0.0:
                kept.pop()
            kept.append(point)
        return kept[:-1]

    return np.array(half(unique) + half(unique[::-1]))


def _turn(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """The z of ``(b - a) x (c - a)``: positive for a left turn."""
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def within(hull: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` (2,) is inside or on the convex polygon ``hull`` (K, 2), K >= 3."""
    if len(hull) < 3:
        return False
    following = np.roll(hull, -1, axis=0)
    turns = (following[:, 0] - hull[:, 0]) * (point[1] - hull[:, 1]) - (
        following[:, 1] - hull[:, 1]
    ) * (point[0] - hull[:, 0])
    return bool((turns >= 0.0).all())
