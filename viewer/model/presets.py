"""IK chain presets of a skeleton, found by the joint names common rigs use.

Acclaim (CMU ASF) bones (``lclavicle``, ``lhumerus``, ``lfemur``...) and the
BVH naming schemes of CMU's BVH conversions and LAFAN1 (``LeftShoulder``,
``LeftArm``, ``LeftForeArm``, ``LeftHand``, ``LeftUpLeg``, ``LeftLeg``,
``LeftFoot``), Mixamo (the same with a ``mixamorig:`` prefix), SMPL
(``L_Collar``, ``L_Shoulder``, ``L_Elbow``, ``L_Wrist``), Blender
(``upperarm.L``, ``forearm.L``, ``thigh.L``, ``shin.L``) and the like are
recognised. Names are compared without case, without a namespace before the
last ``:`` and without punctuation, the side as a ``left``/``l`` (``right``/``r``)
prefix or suffix of the body part.
"""

from __future__ import annotations

import re
from functools import lru_cache

from kinematics import Chain, Skeleton

PARTS = {
    "clavicle": ("clavicle", "collar", "shoulder"),
    "upper arm": ("humerus", "arm", "upperarm", "uparm", "shoulder"),
    "forearm": ("radius", "forearm", "lowerarm", "elbow"),
    "hand": ("hand", "wrist"),
    "fingers": ("fingers",),
    "thigh": ("femur", "upleg", "upperleg", "thigh", "hip"),
    "foot": ("foot", "ankle"),
}
"""Body parts of one side by role, the names they go by (the first found wins)."""
SPINE = ("lowerback", "spine", "spine0", "spine1", "abdomen", "torso")
"""Names of the lowest spine joint, the base of the spine-to-hand chain."""
SIDES = {"left": ("left", "l"), "right": ("right", "r")}
"""The prefixes and suffixes naming a side."""


def compact(name: str) -> str:
    """``mixamorig:Left_Fore-Arm`` -> ``leftforearm``: no namespace, lower case, no punctuation."""
    return re.sub(r"[^a-z0-9]", "", name.rsplit(":", 1)[-1].lower())


def find_joints(skeleton: Skeleton) -> dict[str, int]:
    """The joints of the roles of :data:`PARTS` on both sides, and the spine.

    Returns
    -------
    found : dict of str to int
        Bone index by role, ``"left hand"``, ``"right thigh"``, ``"spine"``...;
        roles without a joint are left out. A joint fills one role only
        (so that ``LeftShoulder`` is a clavicle beside ``LeftArm`` but SMPL's
        ``L_Shoulder`` an upper arm beside ``L_Collar``).
    """
    by_name: dict[str, int] = {}
    for bone in skeleton.visible_bones:
        by_name.setdefault(compact(skeleton.bone_names[bone]), bone)
    found, used = {}, set()
    for side, words in SIDES.items():
        for role, parts in PARTS.items():
            names = [w + p for p in parts for w in words] + [p + w for p in parts for w in words]
            bones = [by_name[n] for n in names if n in by_name and by_name[n] not in used]
            if bones:
                found[f"{side} {role}"] = bones[0]
                used.add(bones[0])
    spine = [by_name[name] for name in SPINE if name in by_name]
    if spine:
        found["spine"] = spine[0]
    return found


def presets(skeleton: Skeleton) -> dict[str, str]:
    """The IK chain presets ``skeleton`` has, by name, as ``BASE:EFFECTOR@REFERENCE``.

    Arms from the clavicle (the upper arm without one) and from the
    shoulder (upper arm) to the hand,
    legs from the thigh to the foot, and the spine to the right fingers (or
    hand); hands move with the character, feet stay in the world. Only the
    chains whose joints are found, and whose base is above the effector, are
    given. On the CMU skeleton they are ``lclavicle:lhand``,
    ``lhumerus:lhand``, ``rclavicle:rhand``, ``rhumerus:rhand``,
    ``lfemur:lfoot``, ``rfemur:rfoot`` and ``lowerback:rfingers``.

    Returns
    -------
    presets : dict of str to str
        In the order above; empty when no chain is recognised (the custom
        chain of the panel still takes any pair).
    """
    return dict(_presets(skeleton))


@lru_cache(maxsize=8)
def _presets(skeleton: Skeleton) -> tuple[tuple[str, str], ...]:
    """:func:`presets` as pairs, found once per skeleton (the panel asks every frame)."""
    joints = find_joints(skeleton)
    wanted = []
    for side in SIDES:
        clavicle = f"{side} clavicle" if f"{side} clavicle" in joints else f"{side} upper arm"
        wanted.append((f"{side} arm", clavicle, f"{side} hand", "character"))
        upper, hand = f"{side} upper arm", f"{side} hand"
        wanted.append((f"{side} arm from shoulder", upper, hand, "character"))
    for side in SIDES:
        wanted.append((f"{side} leg", f"{side} thigh", f"{side} foot", "world"))
    end = "right fingers" if "right fingers" in joints else "right hand"
    wanted.append((f"spine to {end}", "spine", end, "character"))
    found: dict[str, str] = {}
    for label, base, effector, reference in wanted:
        if base not in joints or effector not in joints:
            continue
        names = skeleton.bone_names[joints[base]], skeleton.bone_names[joints[effector]]
        try:
            Chain(skeleton, *names)
        except ValueError:
            continue
        text = f"{names[0]}:{names[1]}@{reference}"
        if text not in found.values():
            found[label] = text
    return tuple(found.items())


def default_custom_chain(skeleton: Skeleton) -> list[int]:
    """The base and effector bones the IK panel's custom chain shows first.

    The preset arm from the shoulder when the skeleton has one, else the
    second bone that can start a chain and the end of its limb.
    """
    arm = presets(skeleton).get("left arm from shoulder")
    if arm is not None:
        chain = Chain.parse(skeleton, arm.partition("@")[0])
        return [skeleton.bone_index(chain.base), chain.effector_index]
    bases = skeleton.chain_bases
    base = bases[min(1, len(bases) - 1)]
    return [base, skeleton.limb_end(base)]
