"""IK chain presets of a skeleton, found by the joint names common rigs use.

The body parts are found by :func:`kinematics.core.body.find_joints`: CMU's
ASF bones, the BVH names of CMU's conversions, LAFAN1, Mixamo, SMPL, Blender
and the like (see :mod:`kinematics.core.body`).
"""

from __future__ import annotations

from functools import lru_cache

from kinematics import Chain, Skeleton
from kinematics.core.body import SIDES, find_joints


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
