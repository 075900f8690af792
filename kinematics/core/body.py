"""The body parts of a skeleton, found by the joint names common rigs use.

Acclaim (CMU ASF) bones (``lclavicle``, ``lhumerus``, ``lradius``, ``lfemur``,
``ltibia``, ``lfoot``, ``ltoes``...) and the BVH naming schemes of CMU's BVH
conversions and LAFAN1 (``LeftShoulder``, ``LeftArm``, ``LeftForeArm``,
``LeftHand``, ``LeftUpLeg``, ``LeftLeg``, ``LeftFoot``, ``LeftToeBase``),
Mixamo (the same with a ``mixamorig:`` prefix), SMPL (``L_Collar``,
``L_Shoulder``, ``L_Elbow``, ``L_Wrist``, ``L_Hip``, ``L_Knee``, ``L_Ankle``,
``L_Foot``), Blender and Rigify (``upperarm.L``, ``forearm.L``, ``thigh.L``,
``shin.L``, ``toe.L``) and the like are recognised. Names are compared
without case, without a namespace before the last ``:`` and without
punctuation, the side as a ``left``/``l`` (``right``/``r``) prefix or suffix
of the body part.

The trunk is found from the hierarchy instead, since its names vary most:
the chest is the lowest bone above both arms, the spine the bones from the
root up to it, the head the bone called ``head`` below it and the neck the
bones between. The IK chain presets of the viewer and retargeting
(:mod:`kinematics.edit.retarget_map`) both use these tables.
"""

from __future__ import annotations

import re

from .skeleton import Skeleton

PARTS = {
    "clavicle": ("clavicle", "collar", "shoulder"),
    "upper arm": ("humerus", "arm", "upperarm", "uparm", "shoulder"),
    "forearm": ("radius", "forearm", "lowerarm", "elbow"),
    "hand": ("hand", "wrist"),
    "fingers": ("fingers",),
    "thigh": ("femur", "upleg", "upperleg", "thigh", "hip"),
    "shin": ("tibia", "leg", "lowerleg", "shin", "knee", "calf"),
    "foot": ("foot", "ankle"),
    "toes": ("toes", "toebase", "toe", "ball"),
}
"""Body parts of one side by role, the names they go by (the first found wins)."""
SEGMENT_PARTS = PARTS | {
    "foot": ("ankle", "foot"),
    "toes": ("toes", "toebase", "toe", "ball", "foot"),
}
"""The parts as segments of the limbs: an ankle joint starts the foot, and then a joint called
foot is the toes (SMPL's ``L_Ankle`` and ``L_Foot``); otherwise as :data:`PARTS`."""
SPINE = ("lowerback", "spine", "spine0", "spine1", "abdomen", "torso")
"""Names of the lowest spine joint, the base of the spine-to-hand chain."""
SIDES = {"left": ("left", "l"), "right": ("right", "r")}
"""The prefixes and suffixes naming a side."""
LIMBS = {
    "arm": ("clavicle", "upper arm", "forearm", "hand"),
    "leg": ("thigh", "shin", "foot", "toes"),
}
"""The segments of each limb, from the trunk outwards."""


def compact(name: str) -> str:
    """``mixamorig:Left_Fore-Arm`` -> ``leftforearm``: no namespace, lower case, no punctuation."""
    return re.sub(r"[^a-z0-9]", "", name.rsplit(":", 1)[-1].lower())


def find_joints(skeleton: Skeleton, parts: dict[str, tuple[str, ...]] = PARTS) -> dict[str, int]:
    """The joints of the roles of ``parts`` on both sides, and the spine.

    Parameters
    ----------
    skeleton : Skeleton
    parts : dict of str to tuple of str
        The names of each role (:data:`PARTS` or :data:`SEGMENT_PARTS`).

    Returns
    -------
    found : dict of str to int
        Bone index by role, ``"left hand"``, ``"right thigh"``, ``"spine"``...;
        roles without a joint are left out. A joint fills one role only, in
        the order of ``parts`` (so that ``LeftShoulder`` is a clavicle beside
        ``LeftArm`` but SMPL's ``L_Shoulder`` an upper arm beside ``L_Collar``).
    """
    by_name: dict[str, int] = {}
    for bone in skeleton.visible_bones:
        by_name.setdefault(compact(skeleton.bone_names[bone]), bone)
    found, used = {}, set()
    for side, words in SIDES.items():
        for role, names in parts.items():
            spelled = [w + p for p in names for w in words] + [p + w for p in names for w in words]
            bones = [by_name[n] for n in spelled if n in by_name and by_name[n] not in used]
            if bones:
                found[f"{side} {role}"] = bones[0]
                used.add(bones[0])
    spine = [by_name[name] for name in SPINE if name in by_name]
    if spine:
        found["spine"] = spine[0]
    return found


def body_segments(skeleton: Skeleton) -> dict[str, tuple[int, ...]]:
    """The segments of the body a skeleton has, each as its bones from the trunk outwards.

    Parameters
    ----------
    skeleton : Skeleton

    Returns
    -------
    segments : dict of str to tuple of int
        Bone indices by segment: ``"hips"`` (the root), ``"spine"`` (the
        bones from above the root up to the chest, the lowest bone above
        both arms), ``"neck"`` (between the chest and the head), ``"head"``
        (the bone called head below the chest), and per side the limbs'
        :data:`SEGMENT_PARTS` (``"left upper arm"``, ``"right shin"``...).
        Segments the skeleton lacks are left out; helper bones are never
        part of one.
    """
    segments: dict[str, tuple[int, ...]] = {"hips": (0,)}
    joints = find_joints(skeleton, SEGMENT_PARTS)
    roots = []
    for side in SIDES:
        for role in LIMBS["arm"]:
            if f"{side} {role}" in joints:
                roots.append(joints[f"{side} {role}"])
                break
    chest = _common_ancestor(skeleton, roots) if len(roots) == 2 else None
    if chest is not None and chest != 0:
        path = [b for b in skeleton.ancestors(chest)[:-1] if not skeleton.helper[b]]
        segments["spine"] = tuple(reversed(path))
        heads = [
            b
            for b in skeleton.descendants(chest)
            if compact(skeleton.bone_names[b]) == "head" and b not in roots
        ]
        if heads:
            between = skeleton.ancestors(heads[0])[1 : skeleton.ancestors(heads[0]).index(chest)]
            neck = tuple(reversed([b for b in between if not skeleton.helper[b]]))
            if neck:
                segments["neck"] = neck
            segments["head"] = (heads[0],)
    for side in SIDES:
        for limb in LIMBS.values():
            for role in limb:
                if f"{side} {role}" in joints:
                    segments[f"{side} {role}"] = (joints[f"{side} {role}"],)
    return segments


def _common_ancestor(skeleton: Skeleton, bones: list[int]) -> int | None:
    """The lowest bone that is neither of ``bones`` but above both, helpers skipped."""
    above = [skeleton.ancestors(bone)[1:] for bone in bones]
    shared = [b for b in above[0] if b in above[1] and not skeleton.helper[b]]
    return shared[0] if shared else None
