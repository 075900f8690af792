"""Character rigs to retarget onto, written as BVH by formula: no captured data.

- :func:`mixamo_rig`: Mixamo's joint names (``mixamorig:Hips``, a spine of
  three, one neck bone, fingers, ``HeadTop_End`` and ``LeftToe_End``
  joints), centimetres, y up, facing +z, in an **A-pose** (the arms 45
  degrees down at rest) and proportions of its own (long legs, short neck).
- :func:`smpl_rig`: SMPL's joint names (``Pelvis``, ``L_Hip``, ``L_Knee``,
  ``L_Ankle``, ``L_Foot``, ``Spine1..3``, ``L_Collar``, ``L_Shoulder``,
  ``L_Elbow``, ``L_Wrist``, ``L_Hand``), metres, **z up** (as Blender
  exports it: facing -y), a T-pose and a stockier build.

Both have one frame, the rest pose: a retarget takes the skeleton and
ignores the motion. :func:`limb_segments` gives the segments whose
directions a retarget carries over, by the body parts' joints.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from kinematics.core.body import body_segments


def _arm(side: float, drop: float) -> list[tuple[str, str, tuple[float, float, float]]]:
    """Mixamo's arm of one side (x sign ``side``), hanging ``drop`` degrees below level."""
    name = "Left" if side > 0 else "Right"
    along = np.array([side * math.cos(math.radians(drop)), -math.sin(math.radians(drop)), 0.0])

    def out(length: float, forward: float = 0.0, down: float = 0.0):
        vector = along * length + np.array([0.0, -down, forward])
        return tuple(float(v) for v in vector)

    joints = [
        (f"{name}Shoulder", "Spine2", (side * 6.5, 10.0, 0.5)),
        (f"{name}Arm", f"{name}Shoulder", (side * 11.0, 0.0, 0.0)),
        (f"{name}ForeArm", f"{name}Arm", out(29.0)),
        (f"{name}Hand", f"{name}ForeArm", out(26.0)),
    ]
    for finger, forward in (("Thumb", 3.0), ("Index", 2.0), ("Middle", 0.0), ("Ring", -2.0)):
        parent = f"{name}Hand"
        for number, length in enumerate((3.5, 3.0, 2.5, 2.0), start=1):
            joint = f"{name}Hand{finger}{number}"
            offset = out(length + (4.0 if number == 1 else 0.0), forward if number == 1 else 0.0)
            joints.append((joint, parent, offset))
            parent = joint
    return joints


def _leg(side: float) -> list[tuple[str, str, tuple[float, float, float]]]:
    name = "Left" if side > 0 else "Right"
    return [
        (f"{name}UpLeg", "Hips", (side * 9.0, -6.5, 0.0)),
        (f"{name}Leg", f"{name}UpLeg", (0.0, -46.0, 0.5)),
        (f"{name}Foot", f"{name}Leg", (0.0, -44.0, -1.5)),
        (f"{name}ToeBase", f"{name}Foot", (0.0, -8.0, 12.5)),
        (f"{name}Toe_End", f"{name}ToeBase", (0.0, 0.0, 8.0)),
    ]


def mixamo_joints(drop: float = 45.0) -> list[tuple[str, str | None, tuple[float, float, float]]]:
    """The Mixamo rig's joints: (name without prefix, parent, offset in cm, y up)."""
    joints: list = [
        ("Hips", None, (0.0, 106.0, 0.0)),
        ("Spine", "Hips", (0.0, 9.0, -1.0)),
        ("Spine1", "Spine", (0.0, 11.0, 0.0)),
        ("Spine2", "Spine1", (0.0, 12.5, 0.0)),
        ("Neck", "Spine2", (0.0, 15.0, 1.0)),
        ("Head", "Neck", (0.0, 8.5, 2.5)),
        ("HeadTop_End", "Head", (0.0, 19.0, 5.0)),
    ]
    for side in (1.0, -1.0):
        joints += _arm(side, drop)
    for side in (1.0, -1.0):
        joints += _leg(side)
    return joints


def smpl_joints() -> list[tuple[str, str | None, tuple[float, float, float]]]:
    """The SMPL rig's joints: (name, parent, offset in metres, y up, facing +z)."""
    joints: list = [
        ("Pelvis", None, (0.0, 0.92, 0.0)),
        ("Spine1", "Pelvis", (0.0, 0.11, -0.02)),
        ("Spine2", "Spine1", (0.0, 0.13, 0.01)),
        ("Spine3", "Spine2", (0.0, 0.06, 0.0)),
        ("Neck", "Spine3", (0.0, 0.22, -0.03)),
        ("Head", "Neck", (0.0, 0.07, 0.05)),
    ]
    for side, letter in ((1.0, "L"), (-1.0, "R")):
        joints += [
            (f"{letter}_Collar", "Spine3", (side * 0.08, 0.12, -0.01)),
            (f"{letter}_Shoulder", f"{letter}_Collar", (side * 0.12, 0.04, -0.01)),
            (f"{letter}_Elbow", f"{letter}_Shoulder", (side * 0.27, 0.0, 0.0)),
            (f"{letter}_Wrist", f"{letter}_Elbow", (side * 0.25, 0.0, 0.0)),
            (f"{letter}_Hand", f"{letter}_Wrist", (side * 0.09, 0.0, 0.0)),
        ]
    for side, letter in ((1.0, "L"), (-1.0, "R")):
        joints += [
            (f"{letter}_Hip", "Pelvis", (side * 0.07, -0.09, 0.0)),
            (f"{letter}_Knee", f"{letter}_Hip", (0.0, -0.38, 0.0)),
            (f"{letter}_Ankle", f"{letter}_Knee", (0.0, -0.40, -0.01)),
            (f"{letter}_Foot", f"{letter}_Ankle", (0.0, -0.05, 0.12)),
        ]
    return joints


def rig_bvh(joints, prefix: str = "", up: str = "y", tips: dict | None = None) -> str:
    """The BVH text of ``joints`` (name, parent, y-up offset) with one frame, the rest pose.

    ``up="z"`` writes every vector ``(x, y, z)`` as ``(x, -z, y)``; the
    leaves get an ``End Site`` at ``tips[name]`` (a tenth of the last
    offset by default).
    """
    children: dict = {}
    for name, parent, offset in joints:
        children.setdefault(parent, []).append((name, offset))
    tips = tips or {}
    lines, channels = ["HIERARCHY"], 0

    def vector(values) -> str:
        x, y, z = values
        turned = (x, y, z) if up == "y" else (x, -z, y)
        return " ".join(f"{v + 0.0:.6g}" for v in turned)

    def joint(name, offset, depth) -> None:
        nonlocal channels
        pad = "\t" * depth
        lines.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {prefix}{name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {vector(offset)}")
        moves = "Xposition Yposition Zposition " if depth == 0 else ""
        lines.append(
            f"{pad}\tCHANNELS {6 if depth == 0 else 3} {moves}Zrotation Xrotation Yrotation"
        )
        channels += 6 if depth == 0 else 3
        kids = children.get(name, [])
        for kid, kid_offset in kids:
            joint(kid, kid_offset, depth + 1)
        if not kids:
            tip = tips.get(name, tuple(0.1 * v for v in offset))
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {vector(tip)}"])
            lines.append(f"{pad}\t}}")
        lines.append(f"{pad}}}")

    root, offset = children[None][0]
    joint(root, offset, 0)
    rest = vector(offset) + " 0" * (channels - 3)  # the root where its OFFSET puts it, no turn
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.0333333", rest]
    return "\n".join(lines) + "\n"


def mixamo_rig(folder: Path, drop: float = 45.0) -> Path:
    """Write the Mixamo-named A-pose rig (arms ``drop`` degrees down) as ``folder/mixamo.bvh``."""
    path = folder / "mixamo.bvh"
    path.write_text(rig_bvh(mixamo_joints(drop), prefix="mixamorig:"))
    return path


def smpl_rig(folder: Path) -> Path:
    """Write the SMPL-named z-up T-pose rig as ``folder/smpl.bvh``."""
    path = folder / "smpl.bvh"
    path.write_text(rig_bvh(smpl_joints(), up="z", tips={"Head": (0.0, 0.2, 0.0)}))
    return path


def limb_segments(skeleton, pose) -> dict[str, np.ndarray]:
    """Each limb segment's vector (F, 3) and the trunk's, from the body parts' joints.

    A segment runs from its bone's start to its end, or to the next part's
    start for a bone of no length; the trunk from the root to the neck.
    """
    parts = body_segments(skeleton)

    def end(part: str, following: str) -> np.ndarray:
        bone = parts[part][0]
        return (
            pose.end[:, bone] if skeleton.length[bone] > 0 else pose.start[:, parts[following][0]]
        )

    found = {}
    for side in ("left", "right"):
        for part, following in (
            ("upper arm", "forearm"),
            ("forearm", "hand"),
            ("thigh", "shin"),
            ("shin", "foot"),
        ):
            name = f"{side} {part}"
            found[name] = end(name, f"{side} {following}") - pose.start[:, parts[name][0]]
    top = parts.get("neck", parts.get("head"))[0]
    found["trunk"] = pose.start[:, top] - pose.start[:, 0]
    return found


def angles_between(one: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Angles in degrees between vectors (..., 3)."""
    cosine = np.sum(one * other, axis=-1)
    cosine /= np.linalg.norm(one, axis=-1) * np.linalg.norm(other, axis=-1)
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
