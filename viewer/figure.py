"""How a skeleton is drawn: display units, bone thickness and colours.

The renderer works in metres with y up. Acclaim files give lengths in file
units, where ``:units length L`` means one file unit is ``1 / L`` inches (CMU
captures use ``L = 0.45``).
"""

from __future__ import annotations

import numpy as np

METRES_PER_INCH = 0.0254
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
