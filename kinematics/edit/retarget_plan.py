"""What a retarget between two skeletons needs, worked out once from their rest poses.

The groups of the map with their segments (where each chain's segment
starts and ends in both skeletons) and their rest alignments (the turn
taking the target's rest segment onto the source's), the trunk (the spine's
groups, turned together), the up axes, the scale and the feet: see
:mod:`kinematics.edit.retarget` for how the motion is carried over with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.body import body_segments
from ..core.fk import Pose, forward_kinematics
from ..core.joints import up_axis
from ..core.motion import Posture
from ..core.rotations import rotation_between
from ..core.skeleton import Skeleton
from .retarget_map import RetargetMap, find_retarget_map

UP_TURNS = {
    ("y", "z"): np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    ("z", "y"): np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}
"""The rotation taking a file's axes with one up axis to a file's with the other (about x)."""
SIDES = ("left", "right")


@dataclass(eq=False)
class Group:
    """One group of the map, planned.

    Attributes
    ----------
    source, target : tuple of int
        The chains' bones, top first.
    source_end : tuple of (int, int) or None
        Where the source segment ends: (bone, 1) at the bone's end, (bone, 0)
        at its start; None when the group has no segment (only its turn is
        carried over).
    path : ndarray of int
        The target bones from the chain's top down to its segment's end.
    owner : ndarray of int
        Per bone of ``path``, the bone of ``target`` it turns with.
    fractions : ndarray, shape (m,)
        Per target bone, the share of the segment's rest length up to its
        end (the last 1): how much of the chain's turn it takes.
    align : ndarray, shape (3, 3)
        The rest alignment ``A``, target axes.
    alike : bool
        One bone onto one with the same local frame, order and dofs: the
        source's dof values tell which of the equivalent Euler triples to take.
    """

    source: tuple[int, ...]
    target: tuple[int, ...]
    source_end: tuple[int, int] | None
    path: np.ndarray
    owner: np.ndarray
    fractions: np.ndarray
    align: np.ndarray
    alike: bool


@dataclass(eq=False)
class Trunk:
    """The spine's groups, turned together so that the trunk points the source's way.

    The trunk runs from the root to the neck (the head, or the spine's end
    without one) in both skeletons.

    Attributes
    ----------
    groups : tuple of Group
        The groups of the target's spine, top first.
    source_end : tuple of (int, int)
        Where the source's trunk ends (bone, 0 start / 1 end).
    path, owner : ndarray of int
        The target bones from the spine's first bone to the trunk's end, and
        the group bone each turns with.
    offset : ndarray, shape (3,)
        From the root's start to the spine's first bone at rest, target units.
    """

    groups: tuple[Group, ...]
    source_end: tuple[int, int]
    path: np.ndarray
    owner: np.ndarray
    offset: np.ndarray


class RetargetPlan:
    """The groups, alignments, trunk, scale and feet of a retarget between two skeletons.

    Parameters
    ----------
    source, target : Skeleton
    mapping : RetargetMap, optional
        By default :func:`kinematics.find_retarget_map`.

    Attributes
    ----------
    mapping : RetargetMap
    groups : list of Group
        In the target's bone order (parents first).
    first_of : dict of int to Group
        The group starting at each target bone.
    trunk : Trunk or None
    turn : ndarray, shape (3, 3)
        From the source's axes to the target's (y up or z up).
    source_up, target_up : {"y", "z"}
    up : ndarray, shape (3,)
        The target's up axis, a unit vector.
    source_rest, target_rest : Pose
        The two skeletons' rest poses.
    source_parts, target_parts : dict of str to tuple of int
        Their body segments (:func:`kinematics.core.body.body_segments`).
    scale : float
        Target length units per source unit: the ratio of the legs' lengths
        (hip to knee to ankle at rest; of the standing heights when either
        has no legs found).
    heights : tuple of float
        How high the source's and the target's root stand at rest above
        their lowest point, target axes, each skeleton's units.
    feet : list of (tuple of str, tuple of str)
        Per foot, the source bones (foot, toes) whose ends touch the ground
        and the target bones they map onto.

    Raises
    ------
    ValueError
        When no bone could be paired, or the map does not fit the skeletons.
    """

    def __init__(self, source: Skeleton, target: Skeleton, mapping: RetargetMap | None = None):
        self.source, self.target = source, target
        self.mapping = find_retarget_map(source, target) if mapping is None else mapping
        if not self.mapping.groups:
            raise ValueError(
                f"no joints of {source.name or 'the source'} and {target.name or 'the target'} "
                "could be paired by name; give a retarget map"
            )
        self.mapping.check(source, target)
        self.source_up, self.target_up = up_axis(source), up_axis(target)
        self.turn = UP_TURNS.get((self.source_up, self.target_up), np.eye(3))
        self.up = np.eye(3)[1 if self.target_up == "y" else 2]
        self.source_rest = forward_kinematics(source, Posture.rest(source))
        self.target_rest = forward_kinematics(target, Posture.rest(target))
        self.source_parts, self.target_parts = body_segments(source), body_segments(target)
        self.scale = self._scale()
        self.heights = tuple(
            _root_height(rest, turn, self.up)
            for rest, turn in ((self.source_rest, self.turn), (self.target_rest, np.eye(3)))
        )
        self.groups = self._groups()
        self.first_of = {group.target[0]: group for group in self.groups}
        self.trunk = self._trunk()
        self.feet = self._feet()

    def source_point(self, point: tuple[int, int], pose: Pose) -> np.ndarray:
        """Where ``point`` (bone, 0 start / 1 end) of the source is in ``pose``, target axes."""
        bone, at = point
        return (pose.end if at else pose.start)[..., bone, :] @ self.turn.T

    def _target_point(self, point: tuple[int, int]) -> np.ndarray:
        bone, at = point
        return (self.target_rest.end if at else self.target_rest.start)[bone]

    def _scale(self) -> float:
        lengths = []
        for parts, rest in (
            (self.source_parts, self.source_rest),
            (self.target_parts, self.target_rest),
        ):
            legs = []
            for side in SIDES:
                if all(f"{side} {part}" in parts for part in ("thigh", "shin", "foot")):
                    joints = [
                        rest.start[parts[f"{side} {p}"][0]] for p in ("thigh", "shin", "foot")
                    ]
                    legs.append(np.linalg.norm(np.diff(joints, axis=0), axis=1).sum())
            lengths.append(np.mean(legs) if legs else 0.0)
        if min(lengths) > 0.0:
            return float(lengths[1] / lengths[0])
        heights = [
            np.ptp(np.concatenate([rest.start, rest.end]), axis=0).max()
            for rest in (self.source_rest, self.target_rest)
        ]
        return float(heights[1] / heights[0]) if min(heights) > 0.0 else 1.0

    def _groups(self) -> list[Group]:
        source, target = self.source, self.target
        pairs = [
            (
                tuple(source.bone_index(n) for n in chains[0]),
                tuple(target.bone_index(n) for n in chains[1]),
            )
            for chains in self.mapping.groups
        ]
        pairs.sort(key=lambda pair: pair[1][0])
        source_starts = {ours[0] for ours, _ in pairs}
        target_starts = {theirs[0] for _, theirs in pairs}
        planned: list[Group] = []
        for ours, theirs in pairs:
            parent = _parent_group(target, theirs[0], planned)
            above = self._heading() if parent is None else parent.align
            source_end = target_end = None
            if 0 not in theirs:  # the root's group has no segment: its heading aligns it
                source_end = segment_end(source, ours, source_starts, self.source_rest)
                target_end = segment_end(target, theirs, target_starts, self.target_rest)
            target_end = target_end or (theirs[-1], 1)
            path, owner, fractions = _chain_path(target, theirs, target_end)
            align = above
            if source_end is not None:
                rest_t = self._target_point(target_end) - self.target_rest.start[theirs[0]]
                rest_s = self.source_point(source_end, self.source_rest) - self.source_point(
                    (ours[0], 0), self.source_rest
                )
                if np.linalg.norm(rest_t) > 0.0 and np.linalg.norm(rest_s) > 0.0:
                    align = rotation_between(above @ rest_t, rest_s) @ above
                else:
                    source_end = None
            alike = (
                len(ours) == len(theirs) == 1
                and np.array_equal(source.rotation_order[ours[0]], target.rotation_order[theirs[0]])
                and np.array_equal(source.dof_mask[ours[0]], target.dof_mask[theirs[0]])
                and np.allclose(self.turn @ source.axis[ours[0]], target.axis[theirs[0]], atol=1e-9)
            )
            planned.append(Group(ours, theirs, source_end, path, owner, fractions, align, alike))
        return planned

    def _heading(self) -> np.ndarray:
        """The turn about the up axis taking the target's heading at rest onto the source's.

        Both rest poses stand upright in their files (once turned to the same
        up axis); only the way they face may differ. Target axes.
        """
        facing = []
        for parts, rest, turn in (
            (self.source_parts, self.source_rest, self.turn),
            (self.target_parts, self.target_rest, np.eye(3)),
        ):
            forward = _forward(parts, rest.start @ turn.T, self.up)
            if forward is None:
                return np.eye(3)
            facing.append(forward)
        return rotation_between(facing[1], facing[0])

    def _trunk(self) -> Trunk | None:
        """The trunk, when both skeletons' spines are all in groups (see :class:`Trunk`)."""
        spines = self.source_parts.get("spine"), self.target_parts.get("spine")
        if spines[0] is None or spines[1] is None:
            return None
        groups = [self.first_of[b] for b in spines[1] if b in self.first_of]
        covered = [b for group in groups for b in group.target]
        if covered != list(spines[1]) or [b for g in groups for b in g.source] != list(spines[0]):
            return None
        ends = []
        for parts, spine in ((self.source_parts, spines[0]), (self.target_parts, spines[1])):
            top = parts.get("neck", parts.get("head"))
            ends.append((top[0], 0) if top else (spine[-1], 1))
        path, owner, _ = _chain_path(self.target, tuple(spines[1]), ends[1])
        offset = self.target_rest.start[spines[1][0]] - self.target_rest.start[0]
        return Trunk(tuple(groups), ends[0], path, owner, offset)

    def _feet(self) -> list[tuple[tuple[str, ...], tuple[str, ...]]]:
        ends = {group.source[-1]: group.target[-1] for group in self.groups}
        feet = []
        for side in SIDES:
            bones = [
                self.source_parts[f"{side} {part}"][0]
                for part in ("foot", "toes")
                if f"{side} {part}" in self.source_parts
            ]
            pairs = [(bone, ends[bone]) for bone in bones if bone in ends]
            if pairs:
                feet.append(
                    (
                        tuple(self.source.bone_names[a] for a, _ in pairs),
                        tuple(self.target.bone_names[b] for _, b in pairs),
                    )
                )
        return feet


def segment_end(
    skeleton: Skeleton, chain: tuple[int, ...], starts: set[int], rest: Pose
) -> tuple[int, int] | None:
    """Where the segment of ``chain`` ends: (bone, 1) its last bone's end, (bone, 0) a start.

    The end of the last bone when it has a length; else the start of the
    group below it that continues the chain (the nearest group below; of
    several, the one straightest on from the chain's rest direction, or from
    its parent's joint for a chain of one joint), or ``None`` when none can
    be told.

    Parameters
    ----------
    skeleton : Skeleton
    chain : tuple of int
        The group's bones on this side, top first.
    starts : set of int
        The first bones of every group on this side.
    rest : Pose
        The skeleton's rest pose.
    """
    last = chain[-1]
    if skeleton.length[last] > 0.0:
        return last, 1
    below = []
    for bone in skeleton.descendants(last):
        between = skeleton.ancestors(bone)[1:]
        between = between[: between.index(last)]
        if bone in starts and not any(b in starts for b in between):
            below.append(bone)
    if len(below) == 1:
        return below[0], 0
    along = rest.start[last] - rest.start[chain[0]]
    if not np.linalg.norm(along) > 0.0 and skeleton.parent[chain[0]] >= 0:
        along = rest.start[last] - rest.start[skeleton.visible_parent(chain[0])]
    if not below or not np.linalg.norm(along) > 0.0:
        return None
    offsets = rest.start[below] - rest.start[last]
    lengths = np.linalg.norm(offsets, axis=1)
    cosine = offsets @ along / np.maximum(lengths * np.linalg.norm(along), 1e-300)
    return below[int(np.argmax(cosine))], 0


def _parent_group(skeleton: Skeleton, bone: int, planned: list[Group]) -> Group | None:
    """The planned group holding the nearest ancestor of ``bone`` (target side), if any."""
    owners = {b: group for group in planned for b in group.target}
    for above in skeleton.ancestors(bone)[1:]:
        if above in owners:
            return owners[above]
    return None


def _chain_path(
    skeleton: Skeleton, chain: tuple[int, ...], end: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bones from the chain's top to the segment's ``end``, the chain bone each turns
    with (as an index into ``chain``), and each chain bone's share of the rest length."""
    bone, at = end
    last = bone if at else int(skeleton.parent[bone])
    path = skeleton.ancestors(last)
    path = path[: path.index(chain[0]) + 1][::-1]
    owner, k = [], 0
    for b in path:
        while k + 1 < len(chain) and b == chain[k + 1]:
            k += 1
        owner.append(k)
    owner = np.array(owner, dtype=np.intp)
    lengths = skeleton.length[path]
    total = lengths.sum()
    if total > 0.0:
        fractions = np.array([lengths[owner <= k].sum() / total for k in range(len(chain))])
    else:
        fractions = np.arange(1, len(chain) + 1) / len(chain)
    return np.array(path, dtype=np.intp), np.array(chain)[owner], fractions


def _forward(parts: dict, start: np.ndarray, up: np.ndarray) -> np.ndarray | None:
    """The horizontal way a body faces at rest (3,), from its hips and shoulders; None if unknown.

    Left is from the right thigh (upper arm) to the left one, forward is
    left x up, across the ``up`` axis.
    """
    sides = [
        start[parts[f"left {part}"][0]] - start[parts[f"right {part}"][0]]
        for part in ("thigh", "upper arm")
        if f"left {part}" in parts and f"right {part}" in parts
    ]
    if not sides:
        return None
    forward = np.cross(np.sum(sides, axis=0), up)
    forward -= up * (forward @ up)
    return forward if np.linalg.norm(forward) > 0.0 else None


def _root_height(rest: Pose, turn: np.ndarray, up: np.ndarray) -> float:
    """How high the root stands at rest above the rest pose's lowest point, along ``up``."""
    heights = np.concatenate([rest.start, rest.end]) @ turn.T @ up
    return float(heights[0] - heights.min())
