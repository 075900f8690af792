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

from kinematics.core.joints import up_turn
from kinematics.core.skeleton import METRES_PER_INCH

# The capsules are those of a glTF file's mesh (defined once, there).
from kinematics.formats.gltf.mesh import BONE_COLOR as BONE_COLOR
from kinematics.formats.gltf.mesh import MAX_BONE_RADIUS as MAX_BONE_RADIUS
from kinematics.formats.gltf.mesh import MIN_BONE_RADIUS as MIN_BONE_RADIUS
from kinematics.formats.gltf.mesh import bone_radii as bone_radii

HUMAN_HEIGHT = 1.7  # metres: how tall a BVH skeleton is shown, whatever its unit
UP_AXES = ("y", "z")
"""The vertical axis of the files, as ``--up`` and the View panel choose it."""
END_RADIUS_RATIO = 0.7
JOINT_MARGIN = 1.3
ROOT_JOINT_RADIUS = 0.04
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
    return up_turn(up)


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
