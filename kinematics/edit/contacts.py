"""Foot contacts: the frames where a foot point rests on the ground, no GL.

A contact point is the end of a bone: for the CMU skeletons the end of
``lfoot`` (the ball of the foot) and of ``ltoes`` (the tip of the toes), and
the same on the right. A point is in contact while it is near the ground and
slow, with hysteresis: a contact begins at a frame where the point is lower
than ``ground + height`` and slower than ``speed``, and lasts while it stays
lower than ``ground + 1.5 height`` and slower than ``1.5 speed``. Gaps
shorter than ``min_frames`` are closed, then contacts shorter than
``min_frames`` are dropped, so contacts do not flicker. The vertical axis is
y, as in the CMU files and most BVH, or z for Z-up exports (``up="z"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.fk import Pose, forward_kinematics
from ..core.motion import Motion, Posture
from ..core.skeleton import Skeleton

HYSTERESIS = 1.5
"""A contact lasts while the point stays within this many times the thresholds."""
HEIGHT_FRACTION = 0.05
"""Default height threshold: this fraction of the skeleton's standing height."""
SPEED_FRACTION = 0.25
"""Default speed threshold: this fraction of the standing height per second."""
MIN_SECONDS = 0.05
"""Default shortest contact, and longest gap closed, in seconds."""
UP_AXES = {"y": 1, "z": 2}
"""The vertical axes a motion may have, and their coordinate index."""
GROUND_PERCENTILE = 5.0
"""Default ground: this percentile of the contact points' heights over the motion."""

FOOT_NAMES = (
    ("lfoot", "ltoes"),
    ("rfoot", "rtoes"),
    ("leftfoot", "lefttoebase"),
    ("rightfoot", "righttoebase"),
    ("leftfoot", "lefttoe"),
    ("rightfoot", "righttoe"),
    ("l_foot", "l_toe"),
    ("r_foot", "r_toe"),
    ("foot_l", "ball_l"),
    ("foot_r", "ball_r"),
)
"""Bone names of feet (foot, toes) in CMU ASF, CMU BVH, Mixamo (after its ``prefix:``),
LAFAN1 and other exports, compared without case."""


def default_feet(skeleton: Skeleton) -> list[tuple[str, ...]]:
    """The feet of a skeleton found by :data:`FOOT_NAMES`: per foot, its bones (foot, toes).

    Raises
    ------
    ValueError
        When no foot bone is found (name them instead).
    """
    plain = {name.rsplit(":", 1)[-1].lower(): name for name in skeleton.bone_names}
    feet = []
    for foot, *toes in FOOT_NAMES:
        if foot in plain and not any(plain[foot] in found for found in feet):
            feet.append((plain[foot], *(plain[toe] for toe in toes if toe in plain)))
    if not feet:
        raise ValueError(
            "found no foot bones (lfoot/ltoes, LeftFoot/LeftToeBase, ...); name the bones whose "
            f"ends touch the ground; bones are {', '.join(skeleton.bone_names)}"
        )
    return feet


def vertical(up: str) -> int:
    """The coordinate index of the up axis ``"y"`` or ``"z"``; ``ValueError`` otherwise."""
    if up not in UP_AXES:
        raise ValueError(f"the up axis is one of {', '.join(UP_AXES)}; got {up!r}")
    return UP_AXES[up]


def standing_height(skeleton: Skeleton, up: str = "y") -> float:
    """Vertical extent of the skeleton's bone ends at rest, file length units (at least 1)."""
    ends = forward_kinematics(skeleton, Posture.rest(skeleton)).end[:, vertical(up)]
    return max(float(np.ptp(ends)), 1.0)


@dataclass(frozen=True)
class ContactSettings:
    """The thresholds contacts were detected with.

    Attributes
    ----------
    ground : float
        Height of the ground, file length units.
    height : float
        A contact begins below ``ground + height``, file length units.
    speed : float
        ... and slower than this, file length units per second.
    min_frames : int
        Shortest contact kept and longest gap closed, frames.
    up : {"y", "z"}
        The vertical axis.
    """

    ground: float
    height: float
    speed: float
    min_frames: int
    up: str = "y"


@dataclass(eq=False)
class Contacts:
    """Contact intervals of points, the end of each bone named.

    Attributes
    ----------
    feet : tuple of tuple of str
        The bones of each foot.
    bones : tuple of str
        The bones whose end points were looked at, foot by foot.
    intervals : dict of str to ndarray of int, shape (N, 2)
        Per bone, first and last frame (0-based, inclusive) of each contact, in order.
    settings : ContactSettings
    num_frames : int
        Frames of the motion.
    """

    feet: tuple[tuple[str, ...], ...]
    bones: tuple[str, ...]
    intervals: dict[str, np.ndarray]
    settings: ContactSettings
    num_frames: int

    def mask(self, bone: str) -> np.ndarray:
        """Whether the end of ``bone`` is in contact, per frame: bool, shape (F,)."""
        mask = np.zeros(self.num_frames, dtype=bool)
        for first, last in self.intervals[bone]:
            mask[first : last + 1] = True
        return mask


def point_paths(skeleton: Skeleton, motion: Motion, bones, pose: Pose | None = None) -> np.ndarray:
    """World positions of the ends of ``bones`` at every frame, shape (F, P, 3)."""
    pose = forward_kinematics(skeleton, motion) if pose is None else pose
    return pose.end[:, [skeleton.bone_index(bone) for bone in bones]]


def detect_contacts(
    skeleton: Skeleton,
    motion: Motion,
    feet=None,
    ground: float | None = None,
    height: float | None = None,
    speed: float | None = None,
    min_frames: int | None = None,
    pose: Pose | None = None,
    up: str = "y",
) -> Contacts:
    """Find the frames where each foot point is near the ground and slow.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion
    feet : sequence of sequence of str, optional
        Per foot, the bones whose ends may touch the ground; by default
        :func:`default_feet`.
    ground : float, optional
        Ground height (y), file length units; by default the
        :data:`GROUND_PERCENTILE` percentile of all the points' heights.
    height : float, optional
        Height threshold above the ground, file length units; by default
        :data:`HEIGHT_FRACTION` of :func:`standing_height`.
    speed : float, optional
        Speed threshold, file length units per second; by default
        :data:`SPEED_FRACTION` of the standing height per second.
    min_frames : int, optional
        Shortest contact and longest gap closed; by default
        :data:`MIN_SECONDS` at the motion's frame rate (at least 1).
    pose : Pose, optional
        Forward kinematics of ``motion``, when already computed.
    up : {"y", "z"}
        The vertical axis of the motion's files.

    Returns
    -------
    contacts : Contacts

    Raises
    ------
    ValueError
        For an unknown bone or a threshold that is not a finite number > 0.
    """
    feet = default_feet(skeleton) if feet is None else [tuple(foot) for foot in feet]
    bones = tuple(bone for foot in feet for bone in foot)
    if len(set(bones)) != len(bones) or not all(feet):
        raise ValueError(f"each foot names its own bones, at least one; got {feet}")
    for bone in bones:
        if bone not in skeleton.bone_names:
            raise ValueError(
                f"unknown foot bone {bone!r}; bones are {', '.join(skeleton.bone_names)}"
            )
    axis = vertical(up)
    paths = point_paths(skeleton, motion, bones, pose)
    size = standing_height(skeleton, up)
    settings = ContactSettings(
        float(np.percentile(paths[..., axis], GROUND_PERCENTILE)) if ground is None else ground,
        HEIGHT_FRACTION * size if height is None else height,
        SPEED_FRACTION * size if speed is None else speed,
        max(round(MIN_SECONDS * motion.frame_rate), 1) if min_frames is None else min_frames,
        up,
    )
    for name in ("ground", "height", "speed"):
        value = getattr(settings, name)
        if not np.isfinite(value) or (name != "ground" and value <= 0):
            raise ValueError(
                f"the contact {name} must be a finite number"
                f"{'' if name == 'ground' else ' > 0'}; got {value!r}"
            )
    if (
        isinstance(settings.min_frames, bool)
        or not isinstance(settings.min_frames, (int, np.integer))
        or settings.min_frames < 1
    ):
        raise ValueError(f"min_frames must be an integer >= 1; got {settings.min_frames!r}")
    if motion.num_frames > 1:
        speeds = np.linalg.norm(np.gradient(paths, axis=0), axis=2) * motion.frame_rate
    else:
        speeds = np.zeros(paths.shape[:2])
    above = paths[..., axis] - settings.ground
    begins = (above < settings.height) & (speeds < settings.speed)
    lasts = (above < HYSTERESIS * settings.height) & (speeds < HYSTERESIS * settings.speed)
    intervals = {
        bone: contact_intervals(begins[:, p], lasts[:, p], settings.min_frames)
        for p, bone in enumerate(bones)
    }
    return Contacts(tuple(feet), bones, intervals, settings, motion.num_frames)


def runs(mask: np.ndarray) -> np.ndarray:
    """First and last index (inclusive) of each run of True in a bool array (F,): shape (N, 2)."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.stack([np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1], axis=1)


def contact_intervals(begins: np.ndarray, lasts: np.ndarray, min_frames: int) -> np.ndarray:
    """Contacts with hysteresis: from a frame of ``begins`` while ``lasts`` holds.

    Parameters
    ----------
    begins, lasts : ndarray of bool, shape (F,)
        Where a contact may begin (inside the strict thresholds) and go on
        (inside the loose ones); ``begins`` implies ``lasts``.
    min_frames : int
        Gaps shorter than this are closed, then shorter contacts dropped.

    Returns
    -------
    intervals : ndarray of int, shape (N, 2)
        First and last frame of each contact, inclusive, ascending.
    """
    begins = begins & lasts
    found = []
    for first, last in runs(lasts):
        started = np.flatnonzero(begins[first : last + 1])
        if len(started):
            found.append([first + started[0], last])
    merged = []
    for first, last in found:
        if merged and first - merged[-1][1] - 1 < min_frames:
            merged[-1][1] = last
        else:
            merged.append([first, last])
    kept = [pair for pair in merged if pair[1] - pair[0] + 1 >= min_frames]
    return np.array(kept, dtype=np.int64).reshape(-1, 2)
