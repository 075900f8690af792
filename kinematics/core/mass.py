"""Segment masses of a skeleton and its centre of mass.

The body's mass is shared out over its segments as de Leva (1996) gives
it: P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia
parameters", Journal of Biomechanics 29(9):1223-1230, Table 4, the male
columns (:data:`DE_LEVA`). Each segment's centre of mass lies on the line
between its two landmarks, at the table's percentage of that length from
the first (the origin).

A skeleton's segments are found by bone names (:data:`CONVENTIONS`: CMU's
ASF files, BVH files of CMU's conversions, Mixamo and LAFAN1, SMPL, Blender
and Rigify), and lie on these paths of bones at rest, measured along the
bones' lengths:

- thigh: from the thigh bone's start (the hip) to the shank's start (the
  knee); shank: to the foot's start (the ankle); upper arm: from the upper
  arm's start (the shoulder) to the forearm's; forearm: to the hand's start
  (the wrist), so CMU's ``lradius`` and ``lwrist`` share it.
- foot: from the foot bone's start through the toes to their end. The rigs
  have no heel, so the table's fraction from the heel is taken from the
  ankle (the foot's centre of mass lands a few centimetres too far forward,
  under a millimetre of the whole body's).
- hand: from the hand bone's start to the fingers' start (CMU's
  ``lfingers``, Mixamo's ``LeftHandMiddle1``: the knuckles), or the hand
  bone's end when the rig has no fingers; the fingers and thumb carry no
  mass of their own (the table's hand holds them).
- trunk: from the root to the neck's start (the seventh cervical vertebra),
  cut into the table's upper, middle and lower trunk by their lengths, the
  root standing for the midpoint of the hip joints; CMU's ``lowerback``,
  ``upperback`` and ``thorax`` carry the lower, middle and upper trunk.
  Clavicles and hip bones (``lclavicle``, ``lhipjoint``) carry none.
- head and neck: from the neck's start to the head's end (the vertex),
  CMU's ``lowerneck``, ``upperneck`` and ``head``.

A segment's centre of mass is the point at its fraction along the path; the
bone it falls on carries the segment's mass there. A skeleton whose names
match no convention (or lack a limb) gets mass in proportion to its bones'
lengths, each centred on its bone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .fk import Pose, forward_kinematics
from .motion import Motion, Posture
from .skeleton import Skeleton


class TableRow(NamedTuple):
    """One segment of de Leva's Table 4 (male).

    Attributes
    ----------
    segment : str
    origin, other : str
        The landmarks the segment runs between (the centre of mass is
        measured from ``origin``).
    mass : float
        Percent of the body's mass (of each side's segment, for the limbs).
    center : float
        Percent of the segment's length from ``origin`` to its centre of mass.
    length : float
        The segment's mean length, mm (de Leva's Table 1); the trunk's three
        parts are cut by these.
    """

    segment: str
    origin: str
    other: str
    mass: float
    center: float
    length: float


DE_LEVA = (
    TableRow("head", "vertex", "cervicale", 6.94, 50.02, 242.9),
    TableRow("upper trunk", "cervicale", "xiphoid", 15.96, 50.66, 242.1),
    TableRow("middle trunk", "xiphoid", "omphalion", 16.33, 45.02, 215.5),
    TableRow("lower trunk", "omphalion", "mid-hip", 11.17, 61.15, 145.7),
    TableRow("upper arm", "shoulder joint", "elbow joint", 2.71, 57.72, 281.7),
    TableRow("forearm", "elbow joint", "wrist joint", 1.62, 45.74, 268.9),
    TableRow("hand", "wrist joint", "third knuckle", 0.61, 79.00, 86.2),
    TableRow("thigh", "hip joint", "knee joint", 14.16, 40.95, 422.2),
    TableRow("shank", "knee joint", "ankle joint", 4.33, 43.95, 440.3),
    TableRow("foot", "heel", "toe tip", 1.37, 44.15, 258.1),
)
"""de Leva (1996), Table 4, male: the head from the vertex to the seventh cervical vertebra
(cervicale), the trunk from there to the midpoint of the hip joints in three parts, the shank
from the knee to the ankle joint. The limbs are one side's; the two sides and the rest make 100."""
LIMBS = ("upper arm", "forearm", "hand", "thigh", "shank", "foot")
"""The segments of :data:`DE_LEVA` that each side has."""
TRUNK = ("upper trunk", "middle trunk", "lower trunk")
"""The trunk's parts, from the neck down."""

REQUIRED = ("neck", "head", "thigh", "shank", "foot", "upper arm", "forearm", "hand")
"""The bones a convention must find (the limbs' on both sides) for the table to apply."""
OPTIONAL = ("toes", "fingers")
"""The bones used when found below the foot or hand: the foot runs to the toes' end, the hand
to the fingers' start."""
CONVENTIONS = {
    "CMU ASF": (
        ("l", "r"),
        {
            "neck": "lowerneck",
            "head": "head",
            "thigh": "{}femur",
            "shank": "{}tibia",
            "foot": "{}foot",
            "toes": "{}toes",
            "upper arm": "{}humerus",
            "forearm": "{}radius",
            "hand": "{}hand",
            "fingers": "{}fingers",
        },
    ),
    "BVH (CMU, Mixamo, LAFAN1)": (
        ("left", "right"),
        {
            "neck": "neck",
            "head": "head",
            "thigh": "{}upleg",
            "shank": "{}leg",
            "foot": "{}foot",
            "toes": ("{}toebase", "{}toe"),
            "upper arm": "{}arm",
            "forearm": "{}forearm",
            "hand": "{}hand",
            "fingers": ("{}fingerbase", "{}handmiddle1"),
        },
    ),
    "SMPL": (
        (("l_", "r_"), ("left_", "right_")),
        {
            "neck": "neck",
            "head": "head",
            "thigh": "{}hip",
            "shank": "{}knee",
            "foot": "{}ankle",
            "toes": "{}foot",
            "upper arm": "{}shoulder",
            "forearm": "{}elbow",
            "hand": "{}wrist",
            "fingers": "{}hand",
        },
    ),
    "Blender (Rigify)": (
        (".l", ".r"),
        {
            "neck": ("spine.004", "neck"),
            "head": ("spine.006", "head"),
            "thigh": "thigh{}",
            "shank": "shin{}",
            "foot": "foot{}",
            "toes": "toe{}",
            "upper arm": "upper_arm{}",
            "forearm": "forearm{}",
            "hand": "hand{}",
            "fingers": "f_middle.01{}",
        },
    ),
}
"""Bone names by role in each convention, compared in lower case after any namespace
(``mixamorig:``) and without Rigify's ``DEF-``: ``{}`` is the side (left then right); a tuple
gives names tried in turn; SMPL's sides are ``L_``/``R_`` or ``left_``/``right_``."""
SIDES = ("left", "right")


@dataclass(eq=False)
class SegmentMasses:
    """The mass each bone carries and where on the bone its centre lies.

    Attributes
    ----------
    bone_names : tuple of str, length B
        The skeleton's bones, in its order.
    mass : ndarray, shape (B,)
        Each bone's share of the body's mass (sums to 1; 0 for the bones
        that carry none).
    center : ndarray, shape (B,)
        Where each bone's mass is centred, as a fraction of the bone from its
        start (0) to its end (1); 0 where it carries none.
    segments : tuple of str, length B
        The segments each bone carries (``"left thigh"``, ``"upper trunk,
        middle trunk"``), ``""`` for none.
    source : str
        How the masses were found: the table and the naming convention, or
        the bones' lengths.
    """

    bone_names: tuple[str, ...]
    mass: np.ndarray
    center: np.ndarray
    segments: tuple[str, ...]
    source: str

    def __str__(self) -> str:
        carrying = np.flatnonzero(self.mass > 0)
        width = max([len("bone")] + [len(self.bone_names[b]) for b in carrying])
        parts = max([len("segment")] + [len(self.segments[b]) for b in carrying])
        lines = [f"Segment masses: {self.source}"]
        lines.append(f"{'bone':<{width}}  {'segment':<{parts}}  mass %  centre")
        for b in carrying:
            lines.append(
                f"{self.bone_names[b]:<{width}}  {self.segments[b]:<{parts}}  "
                f"{100 * self.mass[b]:6.2f}  {self.center[b]:6.3f}"
            )
        lines.append(f"{'total':<{width}}  {'':<{parts}}  {100 * self.mass.sum():6.2f}")
        none = [self.bone_names[b] for b in np.flatnonzero(self.mass <= 0)]
        if none:
            lines.append(f"no mass: {', '.join(none)}")
        return "\n".join(lines)


def segment_masses(skeleton: Skeleton) -> SegmentMasses:
    """The masses of ``skeleton``'s segments, from de Leva (1996) or by bone length.

    Parameters
    ----------
    skeleton : Skeleton

    Returns
    -------
    masses : SegmentMasses
        Fractions of the body's mass per bone and their centres; ``print``
        shows them as a table. See the module docstring for which segment
        each bone carries; a skeleton of no known convention gets mass in
        proportion to bone length, centred on each bone (all of it on the
        root when no bone has a length).
    """
    found = _find_convention(skeleton)
    if found is None:
        return _by_length(skeleton)
    convention, roles = found
    count = skeleton.num_bones
    mass, moment = np.zeros(count), np.zeros(count)
    carried: list[list[str]] = [[] for _ in range(count)]
    for name, path, fraction, share in _placements(skeleton, roles):
        bone, along = _point_on_path(skeleton, path, fraction)
        mass[bone] += share
        moment[bone] += share * along
        carried[bone].append(name)
    center = np.divide(moment, mass, out=np.zeros(count), where=mass > 0)
    return SegmentMasses(
        skeleton.bone_names,
        mass / mass.sum(),
        center,
        tuple(", ".join(names) for names in carried),
        f"de Leva (1996), Table 4, male; bones named as in {convention}",
    )


def center_of_mass(
    skeleton: Skeleton,
    posture_or_motion: Posture | Motion | Pose,
    masses: SegmentMasses | None = None,
) -> np.ndarray:
    """The centre of mass of a posture, or of every frame of a motion.

    ``sum_b m_b (start_b + c_b (end_b - start_b)) / sum_b m_b`` over the
    bones, with their masses ``m`` and centres ``c`` (fractions along the
    bones) from ``masses``.

    Parameters
    ----------
    skeleton : Skeleton
    posture_or_motion : Posture, Motion or Pose
        Posed by :func:`kinematics.forward_kinematics` unless already a Pose.
    masses : SegmentMasses, optional
        Default: :func:`segment_masses` of ``skeleton`` (de Leva 1996). Any
        positive scale (fractions, kilograms) gives the same point.

    Returns
    -------
    center : ndarray, shape (3,) for a posture, (F, 3) for a motion
        File length units.

    Raises
    ------
    ValueError
        When ``masses`` is for other bones, or its arrays are of the wrong
        shape, not finite, negative or all zero; or when the posture or
        motion does not fit the skeleton.
    """
    masses = segment_masses(skeleton) if masses is None else _check_masses(skeleton, masses)
    if isinstance(posture_or_motion, Pose):
        pose = posture_or_motion
    else:
        pose = forward_kinematics(skeleton, posture_or_motion)
    weights = masses.mass / masses.mass.sum()
    points = pose.start + masses.center[:, None] * (pose.end - pose.start)
    return np.einsum("b,...bi->...i", weights, points)


def _check_masses(skeleton: Skeleton, masses: SegmentMasses) -> SegmentMasses:
    """``masses`` when it fits ``skeleton``; ``ValueError`` saying what is wrong otherwise."""
    if not isinstance(masses, SegmentMasses):
        raise ValueError(f"masses must be SegmentMasses; got {type(masses).__name__}")
    if tuple(masses.bone_names) != skeleton.bone_names:
        raise ValueError("masses are for other bones than the skeleton's")
    count = skeleton.num_bones
    for name in ("mass", "center"):
        values = np.asarray(getattr(masses, name))
        if values.shape != (count,) or not np.issubdtype(values.dtype, np.number):
            raise ValueError(f"masses.{name} must be numbers of shape ({count},)")
        if not np.isfinite(values).all():
            raise ValueError(f"masses.{name} must be finite")
    if (np.asarray(masses.mass) < 0).any() or not np.asarray(masses.mass).sum() > 0:
        raise ValueError("masses.mass must be >= 0 with a positive sum")
    return masses


def _by_length(skeleton: Skeleton) -> SegmentMasses:
    """Mass in proportion to bone length, each bone's centred on it; on the root with no lengths."""
    length = np.asarray(skeleton.length, dtype=float)
    if length.sum() > 0:
        mass, center = length / length.sum(), np.where(length > 0, 0.5, 0.0)
    else:
        mass, center = np.zeros(skeleton.num_bones), np.zeros(skeleton.num_bones)
        mass[0] = 1.0
    segments = tuple("bone" if m > 0 else "" for m in mass)
    return SegmentMasses(
        skeleton.bone_names, mass, center, segments, "by bone length (no known bone names)"
    )


def _plain(name: str) -> str:
    """A bone name as the conventions compare it: lower case, no namespace, no ``def-``."""
    name = name.rsplit(":", 1)[-1].lower()
    return name[4:] if name.startswith("def-") else name


def _find_convention(skeleton: Skeleton) -> tuple[str, dict[str, int]] | None:
    """The first convention naming every required role of ``skeleton``, and its roles' bones.

    Roles are keyed ``"neck"``, ``"head"`` and ``"left thigh"``...; toes and
    fingers only when they lie below the foot or hand. A convention whose
    limbs are not chains (each bone below the one before it) is passed over.
    """
    by_name: dict[str, int] = {}
    for bone in skeleton.visible_bones:
        by_name.setdefault(_plain(skeleton.bone_names[bone]), bone)
    for convention, (sides, names) in CONVENTIONS.items():
        side_sets = sides if isinstance(sides[0], tuple) else (sides,)
        for side_words in side_sets:
            roles = _roles(by_name, side_words, names)
            if roles is not None and _chains_hold(skeleton, roles):
                return convention, roles
    return None


def _roles(by_name: dict[str, int], side_words, names) -> dict[str, int] | None:
    """The bones of every role under ``names`` with these side words; None when one is missing."""
    roles: dict[str, int] = {}
    for role, patterns in names.items():
        patterns = patterns if isinstance(patterns, tuple) else (patterns,)
        sides = zip(SIDES, side_words, strict=True) if "{}" in patterns[0] else [("", "")]
        for side, word in sides:
            key = f"{side} {role}".strip()
            for pattern in patterns:
                if pattern.format(word) in by_name:
                    roles[key] = by_name[pattern.format(word)]
                    break
            else:
                if role in REQUIRED:
                    return None
    return roles


def _chains_hold(skeleton: Skeleton, roles: dict[str, int]) -> bool:
    """Whether each limb's bones lie one below the other, and the head below the neck.

    Optional toes and fingers that do not lie below their foot or hand are
    dropped from ``roles``.
    """
    pairs = [("neck", "head")]
    for side in SIDES:
        for upper, lower in (("thigh", "shank"), ("shank", "foot"), ("upper arm", "forearm")):
            pairs.append((f"{side} {upper}", f"{side} {lower}"))
        pairs.append((f"{side} forearm", f"{side} hand"))
    if not all(_path(skeleton, roles[top], roles[bottom]) for top, bottom in pairs):
        return False
    for side in SIDES:
        for extra, owner in (("toes", "foot"), ("fingers", "hand")):
            key = f"{side} {extra}"
            if key in roles and not _path(skeleton, roles[f"{side} {owner}"], roles[key]):
                del roles[key]
    return True


def _path(skeleton: Skeleton, top: int, bottom: int) -> list[int]:
    """The bones from ``top`` down to ``bottom``, both included; [] when ``top`` is not above."""
    bones = [bottom]
    while bones[-1] != top:
        parent = int(skeleton.parent[bones[-1]])
        if parent < 0:
            return []
        bones.append(parent)
    return bones[::-1]


def _placements(skeleton: Skeleton, roles: dict[str, int]):
    """Each segment as (name, path of bones, fraction along the path from its start, mass %).

    Limb paths run from their proximal landmark; the head's and trunk's
    upwards from the neck or root, so their fractions from the vertex and
    cervicale are turned round.
    """
    table = {row.segment: row for row in DE_LEVA}
    for side in SIDES:
        role = {name: roles.get(f"{side} {name}") for name in REQUIRED[2:] + OPTIONAL}
        paths = {
            "thigh": _path(skeleton, role["thigh"], role["shank"])[:-1],
            "shank": _path(skeleton, role["shank"], role["foot"])[:-1],
            "foot": _path(skeleton, role["foot"], role["toes"] or role["foot"]),
            "upper arm": _path(skeleton, role["upper arm"], role["forearm"])[:-1],
            "forearm": _path(skeleton, role["forearm"], role["hand"])[:-1],
            "hand": (
                _path(skeleton, role["hand"], role["fingers"])[:-1]
                if role["fingers"] is not None
                else [role["hand"]]
            ),
        }
        for name in LIMBS:
            row = table[name]
            yield f"{side} {name}", paths[name], row.center / 100, row.mass
    head = table["head"]
    yield "head", _path(skeleton, roles["neck"], roles["head"]), 1 - head.center / 100, head.mass
    trunk = _path(skeleton, 0, roles["neck"])[:-1]
    total = sum(table[name].length for name in TRUNK)
    above = 0.0  # length of the trunk's parts above this one, mm
    for name in TRUNK:
        row = table[name]
        from_top = (above + row.center / 100 * row.length) / total
        yield name, trunk, 1 - from_top, row.mass
        above += row.length


def _point_on_path(skeleton: Skeleton, path: list[int], fraction: float) -> tuple[int, float]:
    """The bone at ``fraction`` of the path's rest length, and the fraction along that bone.

    Bones of no length never carry it; a path with no length gives its
    first bone's start (a segment folded into a joint).
    """
    lengths = [float(skeleton.length[bone]) for bone in path]
    reach = fraction * sum(lengths)
    if not reach > 0:  # the path's start (a segment folded into a joint)
        index = next((i for i, length in enumerate(lengths) if length > 0), 0)
        return path[index], 0.0
    for bone, length in zip(path, lengths, strict=True):
        if length > 0 and reach <= length:
            return bone, reach / length
        reach -= length
    last = max(i for i, length in enumerate(lengths) if length > 0)
    return path[last], 1.0
