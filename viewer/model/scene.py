"""What is loaded: one skeleton, its motions, and their display geometry.

A :class:`Scene` is replaced, never edited, when files are opened, so a file
that fails to load leaves the previous scene untouched.

Files: an ASF starts a scene with its skeleton, AMC files are read against
it. A BVH or glTF file holds its own skeleton: it starts a scene with it,
unless the scene shown comes from a file of its format with the same
skeleton (joint names, hierarchy, channels and offsets), which it then
joins with its motions (a glTF file's animations).

Display space is metres with y up: file points are turned by the scene's
up axis (:func:`viewer.model.figure.up_rotation`) and scaled to metres
(:meth:`Scene.to_display`); IK targets stay in file units.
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
    read_bvh,
    read_gltf,
    read_joint_limits,
    up_axis,
)
from kinematics.core.skeleton import TRANSLATION_DOFS
from kinematics.edit.edits import Edits
from kinematics.edit.history import History
from kinematics.edit.warp import apply_keys
from kinematics.formats.dispatch import (
    AMC_SUFFIX,
    ASF_SUFFIX,
    JOINT_LIMITS_SUFFIXES,
    SUFFIXES,
    holds_skeleton,
    is_bvh,
)

from . import figure

HISTORY_BYTES = 50 * 2**20
"""Most bytes a motion's undo history keeps (the oldest steps are dropped beyond it)."""

Z_UP_NOTE = "Z-up file: shown with z up (--up y to override)"
"""What the viewer says of a file it found to be Z up (:func:`kinematics.up_axis`)."""

BESIDE_MARGIN = 0.4
"""Metres between a figure drawn beside the character and the character, at rest."""

HISTORY_STEPS = 1000
"""Most steps the viewer's undo history keeps: a small step (a drag) holds about 5 KiB
of Python objects beside the arrays its bytes count."""


class BonePoints(NamedTuple):
    """Where the bones of one posture are drawn.

    Attributes
    ----------
    start, end : ndarray, shape (B, 3)
        Bone start and end points, display space (metres, y up).
    """

    start: np.ndarray
    end: np.ndarray


class Segments(NamedTuple):
    """What is drawn of one posture: a cylinder per segment and a sphere at its end.

    The bones, then a *link* from each bone's parent's end to where the
    bone starts, for the bones whose translation dofs place them (BVH joints
    with position channels, which Truebones and MakeHuman give every joint,
    often with ``OFFSET 0 0 0``): the bone from a joint to its child joint.

    Attributes
    ----------
    start, end : ndarray, shape (S, 3)
        Segment ends, display space (metres, y up); the first B are the bones'.
    radius : ndarray, shape (S,)
        Cylinder radius at the start, metres.
    joint_radius : ndarray, shape (S,)
        Radius of the sphere at the end, metres.
    bone : ndarray of int, shape (S,)
        The bone each segment belongs to (a link: the bone it leads to).
    """

    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray
    joint_radius: np.ndarray
    bone: np.ndarray


@dataclass(eq=False)
class LoadedMotion:
    """A motion with where it came from and where its floor is.

    Attributes
    ----------
    name : str
        Shown in the motion list (the file name).
    motion : Motion
    floor_height : float
        Floor y in metres: under the lowest joint of all its frames.
    modified : bool
        It was edited and not saved since.
    path : Path or None
        The file it was read from (saves go next to it by default).
    base : Motion
        The motion before its keys: ``motion`` is ``apply_keys(base, edits.keys)``
        (:mod:`viewer.edit.motion_document`); ``motion`` itself by default.
    edits : Edits
        Its displacement keys and foot locks.
    history : History
        Its undo and redo steps, at most :data:`HISTORY_BYTES`.
    """

    name: str
    motion: Motion
    floor_height: float
    modified: bool = False
    path: Path | None = None
    base: Motion | None = None
    edits: Edits = field(default_factory=Edits)
    history: History = field(default_factory=lambda: History(HISTORY_BYTES))

    def __post_init__(self) -> None:
        if self.base is None:
            self.base = self.motion

    @property
    def nbytes(self) -> int:
        """Bytes it holds: the motion's arrays, the base's when it has keys, and the history."""
        held = self.motion.nbytes + self.history.nbytes
        return held if self.base is self.motion else held + self.base.nbytes

    def show(self, base: Motion, edits: Edits) -> None:
        """Take ``base`` and ``edits`` as its document, the shown motion warped by the keys."""
        self.base, self.edits = base, edits
        self.motion = apply_keys(base, edits.keys)
        self.modified = True


@dataclass(eq=False)
class Scene:
    """A skeleton, its loaded motions and how to draw them.

    Attributes
    ----------
    skeleton : Skeleton
    name : str
        The skeleton file's name (the BVH file's for a BVH skeleton).
    motions : list of LoadedMotion
    scale : float
        Metres per file length unit.
    up : {"y", "z"}
        The files' vertical axis, turned to the display's y.
    source : {"asf", "bvh", "gltf"}
        The format the skeleton was read from (a BVH or glTF skeleton saved
        as AMC needs its ASF written beside it).
    bone_radius : ndarray, shape (B,)
        Display radius of each bone, metres.
    joint_radius : ndarray, shape (B,)
        Display radius of the sphere at each bone's end, metres.
    rest_floor_height : float
        Floor y in metres under the rest posture (used without motions).
    limited_from : Skeleton or None
        The skeleton this one is with other joint limits, when a limits file
        made it (:meth:`with_joint_limits`): the IK targets carry over.
    links : ndarray of int, shape (L,)
        The bones (not the root) with translation dofs, whose start is away
        from their parent's end by them: each gets a link segment
        (:meth:`segments`).
    link_radius, link_joint_radius : ndarray, shape (L,)
        Display radius of each link and of the sphere at its end, metres.
    up_given : bool
        ``up`` was asked for (``--up``, the View panel), not found from the
        skeleton: files opened into this scene's place keep it.
    up_note : str
        What to tell of the up axis found (:data:`Z_UP_NOTE` for a Z-up
        file), "" when there is nothing to tell.
    beside : tuple of Beside
        Other characters drawn beside this scene's (retargets of its motions).
    """

    skeleton: Skeleton
    name: str
    motions: list[LoadedMotion] = field(default_factory=list)
    scale: float = 1.0
    bone_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    joint_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rest_floor_height: float = 0.0
    up: str = "y"
    source: str = "asf"
    limited_from: Skeleton | None = field(default=None, repr=False)
    links: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    link_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    link_joint_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    up_given: bool = True
    up_note: str = ""
    beside: tuple[Beside, ...] = ()

    @classmethod
    def from_skeleton(
        cls,
        skeleton: Skeleton,
        name: str,
        up: str | None = None,
        source: str = "asf",
        motion: Motion | None = None,
    ) -> Scene:
        """A scene with no motions, display sizes derived from the skeleton.

        An ASF skeleton is shown at its ``:units length`` (inches), a BVH
        skeleton :data:`viewer.model.figure.HUMAN_HEIGHT` tall: its rest
        pose, or the first frame of ``motion`` when position channels place
        its joints (their ``OFFSET`` may all be 0, the rest pose a point).
        Without ``up`` the up axis is found from that pose
        (:func:`kinematics.up_axis`), and a Z-up file gets :data:`Z_UP_NOTE`.
        """
        links = np.array(
            [
                b
                for b in range(1, skeleton.num_bones)
                if any(d in TRANSLATION_DOFS for d in skeleton.dofs[b])
            ],
            dtype=np.intp,
        )
        posture = Posture.rest(skeleton)
        if len(links) and motion is not None and motion.num_frames:
            posture = motion.posture(0)
        found = up_axis(skeleton, posture) if up is None else up
        pose = forward_kinematics(skeleton, posture)
        if source == "bvh":
            scale = figure.height_scale(np.concatenate([pose.start, pose.end]))
        else:
            scale = figure.display_scale(skeleton.length_unit)
        bone_radius = figure.bone_radii(skeleton.length, scale)
        joint_radius = figure.joint_radii(bone_radius, skeleton.parent)
        link_length = np.linalg.norm(pose.start[links] - pose.end[skeleton.parent[links]], axis=-1)
        link_radius = figure.bone_radii(link_length, scale)
        scene = cls(
            skeleton,
            name,
            [],
            scale,
            bone_radius,
            joint_radius,
            source=source,
            links=links,
            link_radius=link_radius,
            link_joint_radius=figure.link_joint_radii(link_radius, skeleton.parent[links], links),
        )
        note = Z_UP_NOTE if up is None and found == "z" else ""
        return replace(scene.with_up(found), up_given=up is not None, up_note=note)

    def to_display(self, points: np.ndarray) -> np.ndarray:
        """File points in display space.

        Parameters
        ----------
        points : ndarray, shape (..., 3)
            File length units, the file's axes.

        Returns
        -------
        display : ndarray, shape (..., 3)
            Metres, y up.
        """
        return np.asarray(points, dtype=np.float64) @ (figure.up_rotation(self.up).T * self.scale)

    def from_display(self, points: np.ndarray) -> np.ndarray:
        """Display points (metres, y up), shape (..., 3), back in file units and axes."""
        return np.asarray(points, dtype=np.float64) @ figure.up_rotation(self.up) / self.scale

    def display_points(self, posture: Posture) -> BonePoints:
        """Forward kinematics of one posture in display space (metres, y up).

        Parameters
        ----------
        posture : Posture
            Dof values for this scene's skeleton.
        """
        pose = forward_kinematics(self.skeleton, posture)
        return BonePoints(self.to_display(pose.start), self.to_display(pose.end))

    def segments(self, points: BonePoints) -> Segments:
        """What is drawn of ``points``: the bones, then the links (see :class:`Segments`).

        Parameters
        ----------
        points : BonePoints
            From :meth:`display_points`.
        """
        links, parent = self.links, self.skeleton.parent[self.links]
        return Segments(
            np.concatenate([points.start, points.end[parent]]),
            np.concatenate([points.end, points.start[links]]),
            np.concatenate([self.bone_radius, self.link_radius]),
            np.concatenate([self.joint_radius, self.link_joint_radius]),
            np.concatenate([np.arange(self.skeleton.num_bones), links]),
        )

    def floor_under(self, values: Posture | Motion) -> float:
        """Floor y in metres touching the lowest joint sphere of a posture or of all frames."""
        end = self.to_display(forward_kinematics(self.skeleton, values).end)
        return float((end[..., 1] - self.joint_radius).min())

    def with_motion(self, name: str, motion: Motion, path: Path | None = None) -> Scene:
        """A new scene with ``motion`` (read from ``path``) appended to the motion list."""
        loaded = LoadedMotion(name, motion, self.floor_under(motion), path=path)
        return replace(self, motions=[*self.motions, loaded])

    def with_beside(self, figure: Beside) -> Scene:
        """A new scene with ``figure`` drawn beside the character too."""
        return replace(self, beside=(*self.beside, figure))

    def beside_of(self, loaded: LoadedMotion | None) -> list[Beside]:
        """The figures made from ``loaded``, drawn while it is the motion shown."""
        return [f for f in self.beside if loaded is not None and f.made_from is loaded.history]

    def with_joint_limits(self, path: Path) -> Scene:
        """This scene with the joint limits of ``path`` on its skeleton (and its motions')."""
        skeleton = read_joint_limits(path, self.skeleton)
        motions = [
            replace(
                loaded,
                motion=replace(loaded.motion, skeleton=skeleton),
                base=replace(loaded.base, skeleton=skeleton),
            )
            for loaded in self.motions
        ]
        return replace(self, skeleton=skeleton, motions=motions, limited_from=self.skeleton)

    def with_up(self, up: str) -> Scene:
        """This scene shown with ``up`` ("y" or "z") as the vertical axis, floors put under it.

        The motions are the same objects' copies (their changes and paths
        kept); the skeleton is the same object, so IK targets stay. The axis
        counts as asked for (``up_given``), for the files opened after too.
        """
        figure.up_rotation(up)  # checks ``up``
        scene = replace(self, up=up, up_given=True, up_note="")
        scene.rest_floor_height = scene.floor_under(Posture.rest(self.skeleton))
        scene.motions = [
            replace(loaded, floor_height=scene.floor_under(loaded.motion))
            for loaded in self.motions
        ]
        return scene


@dataclass(frozen=True, eq=False)
class Beside:
    """Another character drawn beside the scene's, playing a motion made from one of its motions.

    Attributes
    ----------
    name : str
        What the Files panel calls it ("walk.amc on mixamo.bvh").
    scene : Scene
        Its skeleton and its one motion, with its own display scale and up axis.
    made_from : History
        The undo history of the scene's motion it was made from, which stays
        that motion's whatever else changes: the figure plays frame for frame
        with it, while it is the motion shown.
    shift : float
        How far to the side (display x) of the character it stands, metres.
    """

    name: str
    scene: Scene
    made_from: History
    shift: float

    def points(self, frame: int, floor: float) -> BonePoints:
        """Its bones at ``frame`` (0-based, held at its last), display space, on ``floor`` (m)."""
        loaded = self.scene.motions[0]
        posture = loaded.motion.posture(min(frame, loaded.motion.num_frames - 1))
        points = self.scene.display_points(posture)
        offset = np.array([self.shift, floor - loaded.floor_height, 0.0])
        return BonePoints(points.start + offset, points.end + offset)


def figure_beside(scene: Scene, loaded: LoadedMotion, name: str, other: Scene) -> Beside:
    """``other`` (a scene of one motion) as a figure beside ``scene``'s character.

    It stands to the side (display x) of the character and of the figures
    already beside it, clear of their rest poses (half of each one's width
    across, plus :data:`BESIDE_MARGIN`), and plays with ``loaded``.
    """
    last = scene.beside[-1] if scene.beside else None
    start = _half_width(scene) if last is None else last.shift + _half_width(last.scene)
    return Beside(name, other, loaded.history, start + _half_width(other) + BESIDE_MARGIN)


def _half_width(scene: Scene) -> float:
    """Half the width across (display x) of ``scene``'s skeleton at rest, metres."""
    rest = scene.display_points(Posture.rest(scene.skeleton))
    return 0.5 * float(np.ptp(np.concatenate([rest.start, rest.end])[:, 0]))


def same_skeleton(one: Skeleton, other: Skeleton) -> bool:
    """Whether two skeletons have the same bones, hierarchy, dofs and rest geometry."""
    if one.bone_names != other.bone_names or one.dofs != other.dofs:
        return False
    size = max(float(np.abs(one.length).max(initial=0.0)), 1.0)
    arrays = (
        (one.parent, other.parent),
        (one.helper, other.helper),
        (one.direction * one.length[:, None], other.direction * other.length[:, None]),
        (one.rest_translation, other.rest_translation),
        (one.axis, other.axis),
    )
    return all(
        a.shape == b.shape and np.allclose(a, b, rtol=0.0, atol=1e-9 * size) for a, b in arrays
    )


def load_files(paths: list[str | Path], scene: Scene | None, up: str | None = None) -> Scene:
    """Open skeleton and motion files on top of the current scene.

    An ASF among ``paths`` starts a new scene with that skeleton (its old
    motions are dropped); joint-limit files (``.json``, ``.toml``) are applied
    last, to the resulting scene's skeleton; AMC files are read against the resulting skeleton
    and appended to its motions. BVH and glTF files are opened on their own
    (not with ASF or AMC files): each joins the current scene when that holds
    a skeleton of its format the same as its own (:func:`same_skeleton`), and
    otherwise starts a new scene with its skeleton; such files opened
    together must share one skeleton. A glTF file brings each of its
    animations, as ``walk.glb`` for one, ``walk-Run.glb`` for an animation
    called Run among several.

    Parameters
    ----------
    paths : list of str or Path
        ASF and AMC files in any order, or BVH or glTF files.
    scene : Scene or None
        What is loaded now; not modified.
    up : {"y", "z"}, optional
        The vertical axis of a new scene; by default that of ``scene`` when
        it was asked for (``--up``, the View panel), else found from the
        new skeleton (:func:`kinematics.up_axis`; see ``Scene.up_note``).

    Returns
    -------
    scene : Scene
        The new scene.

    Raises
    ------
    FormatError
        A file is malformed, has an unknown suffix, motions come without
        any skeleton, BVH or glTF files come with ASF/AMC files or with
        different skeletons.
    ValueError
        ``paths`` is empty.
    OSError
        A file cannot be read.
    """
    paths = [Path(p) for p in paths]
    for path in paths:
        if path.suffix.lower() not in SUFFIXES:
            raise FormatError(
                path, None, "not an ASF skeleton, AMC motion, BVH, glTF or joint-limits file"
            )
    limits = [p for p in paths if p.suffix.lower() in JOINT_LIMITS_SUFFIXES]
    paths = [p for p in paths if p not in limits]
    if limits and not paths and scene is None:
        raise FormatError(limits[0], None, "open a skeleton before its joint limits")
    scene = load_motion_files(paths, scene, up) if paths else scene
    for path in limits:
        scene = scene.with_joint_limits(path)
    return scene


def load_motion_files(paths: list[Path], scene: Scene | None, up: str | None) -> Scene:
    """The skeleton and motion part of :func:`load_files` (no joint-limit files)."""
    if up is None and scene is not None and scene.up_given:
        up = scene.up
    whole = [p for p in paths if holds_skeleton(p)]
    if whole:
        return load_whole(whole, scene, up, others=[p for p in paths if p not in whole])
    skeletons = [p for p in paths if p.suffix.lower() == ASF_SUFFIX]
    for path in skeletons:
        scene = Scene.from_skeleton(read_asf(path), path.name, up)
    for path in paths:
        if path.suffix.lower() == AMC_SUFFIX:
            if scene is None:
                raise FormatError(path, None, "open a skeleton (ASF) before its motions")
            if scene.source != "asf":
                raise FormatError(
                    path,
                    None,
                    f"open its ASF first: the skeleton shown is a {scene.source.upper()}'s",
                )
            scene = scene.with_motion(path.name, read_amc(path, scene.skeleton), path.resolve())
    if scene is None:
        raise ValueError("no skeleton or motion files given")
    return scene


def load_whole(paths: list[Path], scene: Scene | None, up: str | None, others: list[Path]) -> Scene:
    """The BVH and glTF part of :func:`load_files`: ``paths`` joining ``scene`` or replacing it."""
    if others:
        raise FormatError(
            others[0],
            None,
            "open BVH and glTF files apart from ASF/AMC files (they hold their skeletons)",
        )
    first = None
    for path in paths:
        source = "bvh" if is_bvh(path) else "gltf"
        skeleton, motions = _read_whole(path)
        joins = scene is not None and scene.source == source
        if not (joins and same_skeleton(scene.skeleton, skeleton)):
            if first is not None:
                raise FormatError(
                    path, None, f"its skeleton is not that of {first.name}: open them one at a time"
                )
            start = next(iter(motions.values()), None)
            scene = Scene.from_skeleton(skeleton, path.name, up, source=source, motion=start)
        first = first or path
        for name, motion in motions.items():
            motion = replace(motion, skeleton=scene.skeleton)
            scene = scene.with_motion(name, motion, path.resolve())
    return scene


def _read_whole(path: Path) -> tuple[Skeleton, dict[str, Motion]]:
    """A BVH or glTF file's skeleton and its motions, named for the motion list."""
    if is_bvh(path):
        skeleton, motion = read_bvh(path)
        return skeleton, {path.name: motion}
    skeleton, motions = read_gltf(path)
    if len(motions) == 1:
        return skeleton, {path.name: next(iter(motions.values()))}
    return skeleton, {f"{path.stem}-{name}{path.suffix}": m for name, m in motions.items()}
