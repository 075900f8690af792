"""What is loaded: one skeleton, its motions, and their display geometry.

A :class:`Scene` is replaced, never edited, when files are opened, so a file
that fails to load leaves the previous scene untouched.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from kinematics import (
    FormatError,
    Motion,
    Posture,
    Skeleton,
    forward_kinematics,
    read_amc,
    read_asf,
)

from . import figure

SKELETON_SUFFIX = ".asf"
MOTION_SUFFIX = ".amc"


class BonePoints(NamedTuple):
    """Where the bones of one posture are drawn.

    Attributes
    ----------
    start, end : ndarray, shape (B, 3)
        Bone start and end points, metres, y up.
    """

    start: np.ndarray
    end: np.ndarray


@dataclass(eq=False)
class LoadedMotion:
    """A motion with where it came from and where its floor is.

    Attributes
    ----------
    name : str
        Shown in the motion list (the file name).
    motion : Motion
    floor_height : float
        Floor y in metres: under the lowest joint of the first frame.
    modified : bool
        IK was baked into ``motion`` and it was not saved since.
    path : Path or None
        The file it was read from (saves go next to it by default).
    """

    name: str
    motion: Motion
    floor_height: float
    modified: bool = False
    path: Path | None = None


@dataclass(eq=False)
class Scene:
    """A skeleton, its loaded motions and how to draw them.

    Attributes
    ----------
    skeleton : Skeleton
    name : str
        The skeleton file's name.
    motions : list of LoadedMotion
    scale : float
        Metres per file length unit.
    bone_radius : ndarray, shape (B,)
        Display radius of each bone, metres.
    joint_radius : ndarray, shape (B,)
        Display radius of the sphere at each bone's end, metres.
    rest_floor_height : float
        Floor y in metres under the rest posture (used without motions).
    """

    skeleton: Skeleton
    name: str
    motions: list[LoadedMotion] = field(default_factory=list)
    scale: float = 1.0
    bone_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    joint_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rest_floor_height: float = 0.0

    @classmethod
    def from_skeleton(cls, skeleton: Skeleton, name: str) -> Scene:
        """A scene with no motions, display sizes derived from the skeleton."""
        scale = figure.display_scale(skeleton.length_unit)
        bone_radius = figure.bone_radii(skeleton.length, scale)
        scene = cls(
            skeleton, name, [], scale, bone_radius, figure.joint_radii(bone_radius, skeleton.parent)
        )
        scene.rest_floor_height = scene.floor_under(Posture.rest(skeleton))
        return scene

    def display_points(self, posture: Posture) -> BonePoints:
        """Forward kinematics of one posture in display units (metres).

        Parameters
        ----------
        posture : Posture
            Dof values for this scene's skeleton.
        """
        pose = forward_kinematics(self.skeleton, posture)
        return BonePoints(pose.start * self.scale, pose.end * self.scale)

    def floor_under(self, posture: Posture) -> float:
        """Floor y in metres touching the lowest joint sphere of ``posture``."""
        end = self.display_points(posture).end
        return float((end[:, 1] - self.joint_radius).min())

    def with_motion(self, name: str, motion: Motion, path: Path | None = None) -> Scene:
        """A new scene with ``motion`` (read from ``path``) appended to the motion list."""
        loaded = LoadedMotion(name, motion, self.floor_under(motion.posture(0)), path=path)
        return replace(self, motions=[*self.motions, loaded])


def load_files(paths: list[str | Path], scene: Scene | None) -> Scene:
    """Open skeleton and motion files on top of the current scene.

    An ASF among ``paths`` starts a new scene with that skeleton (its old
    motions are dropped); AMC files are read against the resulting skeleton
    and appended to its motions.

    Parameters
    ----------
    paths : list of str or Path
        ASF and AMC files, in any order.
    scene : Scene or None
        What is loaded now; not modified.

    Returns
    -------
    scene : Scene
        The new scene.

    Raises
    ------
    FormatError
        A file is malformed, has an unknown suffix, or motions come without
        any skeleton.
    ValueError
        ``paths`` is empty.
    OSError
        A file cannot be read.
    """
    paths = [Path(p) for p in paths]
    for path in paths:
        if path.suffix.lower() not in (SKELETON_SUFFIX, MOTION_SUFFIX):
            raise FormatError(path, None, "not an ASF skeleton or AMC motion file")
    skeletons = [p for p in paths if p.suffix.lower() == SKELETON_SUFFIX]
    for path in skeletons:
        scene = Scene.from_skeleton(read_asf(path), path.name)
    for path in paths:
        if path.suffix.lower() == MOTION_SUFFIX:
            if scene is None:
                raise FormatError(path, None, "open a skeleton (ASF) before its motions")
            scene = scene.with_motion(path.name, read_amc(path, scene.skeleton), path.resolve())
    if scene is None:
        raise ValueError("no skeleton or motion files given")
    return scene
