"""How a skeleton is drawn: display units, the up axis, bone thickness and colours.

The renderer works in metres with y up. Acclaim files give lengths in file
units, where ``:units length L`` means one file unit is ``1 / L`` inches (CMU
captures use ``L = 0.45``). BVH files say nothing of their unit (Mixamo and
LAFAN1 use centimetres, others metres or inches): a BVH skeleton is shown
:data:`HUMAN_HEIGHT` tall. Files with z up (Blender, some exports) are turned
for display only (:func:`up_rotation`); the data keeps its axes.
"""

from __future__ import annotations

import numpy as np

METRES_PER_INCH = 0.0254
HUMAN_HEIGHT = 1.7  # metres: how tall a BVH skeleton is shown, whatever its unit
UP_AXES = ("y", "z")
"""The vertical axis of the files, as ``--up`` and the View panel choose it."""
BONE_RADIUS_PER_LENGTH = 0.1
MIN_BONE_RADIUS = 0.011
MAX_BONE_RADIUS = 0.026
END_RADIUS_RATIO = 0.7
JOINT_MARGIN = 1.3
ROOT_JOINT_RADIUS = 0.04
BONE_COLOR = np.array([0.90, 0.45, 0.13])
JOINT_COLOR = np.array([0.97, 0.80, 0.55])


def display_scale(length_unit: float) -> float:
    """Metres per file length unit.

    Parameters
    ----------
    length_unit : float
        The ASF ``:units length`` value; values <= 0 count as 1.

    Returns
    -------
    scale : float
        Metres per file unit.
    """
    return METRES_PER_INCH / (length_unit if length_unit > 0 else 1.0)


def height_scale(points: np.ndarray) -> float:
    """Metres per file unit that show ``points`` :data:`HUMAN_HEIGHT` tall.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        The joints of a skeleton at rest, file units.

    Returns
    -------
    scale : float
        Metres per file unit; the largest side of the points' bounding box
        (the height, or the arm span of a T-pose, whichever axis is up) is
        shown :data:`HUMAN_HEIGHT` long. 1 for points without extent.
    """
    extent = float(np.ptp(points, axis=0).max()) if len(points) else 0.0
    return HUMAN_HEIGHT / extent if extent > 0.0 and np.isfinite(extent) else 1.0


def up_rotation(up: str) -> np.ndarray:
    """The display rotation of files whose vertical axis is ``up``.

    Parameters
    ----------
    up : {"y", "z"}

    Returns
    -------
    rotation : ndarray, shape (3, 3)
        ``display = rotation @ file``: the identity for y up; for z up a
        quarter turn about x taking z to y (and y to -z), so a right-handed
        file stays right-handed.
    """
    if up == "y":
        return np.eye(3)
    if up == "z":
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    raise ValueError(f"the up axis is one of {', '.join(UP_AXES)}; got {up!r}")


def bone_radii(length: np.ndarray, scale: float) -> np.ndarray:
    """Display radius of each bone at its start.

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


def joint_radii(bone_radius: np.ndarray, parent: np.ndarray) -> np.ndarray:
    """Radius of the sphere at each bone's end, covering the joint it makes.

    Parameters
    ----------
    bone_radius : ndarray, shape (B,)
        Radius of each bone at its start, metres; a bone narrows to
        ``END_RADIUS_RATIO`` of it at its end.
    parent : ndarray of int, shape (B,)
        Parent index of each bone, -1 for the root (index 0).

    Returns
    -------
    radius : ndarray, shape (B,)
        Metres; each sphere is a little wider than the bone ending there and
        the bones starting there. The root gets a sphere marking the pelvis.
    """
    radius = bone_radius * END_RADIUS_RATIO
    children = parent >= 0
    np.maximum.at(radius, parent[children], bone_radius[children])
    radius = radius * JOINT_MARGIN
    radius[0] = ROOT_JOINT_RADIUS
    return radius


def link_joint_radii(link_radius: np.ndarray, parent: np.ndarray, bone: np.ndarray) -> np.ndarray:
    """Radius of the sphere at the end of each link (see :class:`viewer.model.scene.Segments`).

    Parameters
    ----------
    link_radius : ndarray, shape (L,)
        Radius of each link at its start, metres.
    parent : ndarray of int, shape (L,)
        The bone each link starts from (at its end).
    bone : ndarray of int, shape (L,)
        The bone each link leads to (its end is that bone's start).

    Returns
    -------
    radius : ndarray, shape (L,)
        Metres; as :func:`joint_radii`, a little wider than the link ending
        there and the links starting there.
    """
    radius = link_radius * END_RADIUS_RATIO
    for index, end in enumerate(bone.tolist()):
        starting = link_radius[parent == end]
        radius[index] = max(radius[index], starting.max(initial=0.0))
    return radius * JOINT_MARGIN
