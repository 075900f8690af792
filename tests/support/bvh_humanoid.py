"""Hand-made humanoid BVH files for the viewer tests: naming schemes, units and up axes.

One 1.72 m T-pose skeleton (hips, a three-joint spine, neck and head, arms
from the clavicle, legs to the toes) written under the joint names of
Mixamo, CMU's BVH conversions or LAFAN1, in metres or centimetres, with y
or z up. The z-up file is the y-up one turned: a position ``(x, y, z)``
becomes ``(x, -z, y)``, rotation channels ``Z X Y`` with values ``(a, b, c)``
become ``Y X Z`` with ``(-a, b, c)``, so both show the same pose once turned
upright.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

# (role, parent role, offset in metres, y up); roles are named per scheme below.
BODY = (
    ("hips", None, (0.0, 1.0, 0.0)),
    ("spine", "hips", (0.0, 0.1, 0.0)),
    ("chest", "spine", (0.0, 0.15, 0.0)),
    ("neck", "chest", (0.0, 0.25, 0.0)),
    ("head", "neck", (0.0, 0.1, 0.0)),
    ("lclavicle", "chest", (0.05, 0.2, 0.0)),
    ("larm", "lclavicle", (0.12, 0.0, 0.0)),
    ("lforearm", "larm", (0.28, 0.0, 0.0)),
    ("lhand", "lforearm", (0.25, 0.0, 0.0)),
    ("rclavicle", "chest", (-0.05, 0.2, 0.0)),
    ("rarm", "rclavicle", (-0.12, 0.0, 0.0)),
    ("rforearm", "rarm", (-0.28, 0.0, 0.0)),
    ("rhand", "rforearm", (-0.25, 0.0, 0.0)),
    ("lthigh", "hips", (0.1, -0.05, 0.0)),
    ("lshin", "lthigh", (0.0, -0.45, 0.0)),
    ("lfoot", "lshin", (0.0, -0.42, 0.0)),
    ("ltoe", "lfoot", (0.0, -0.05, 0.12)),
    ("rthigh", "hips", (-0.1, -0.05, 0.0)),
    ("rshin", "rthigh", (0.0, -0.45, 0.0)),
    ("rfoot", "rshin", (0.0, -0.42, 0.0)),
    ("rtoe", "rfoot", (0.0, -0.05, 0.12)),
)
END_SITES = {
    "head": (0.0, 0.15, 0.0),
    "lhand": (0.1, 0.0, 0.0),
    "rhand": (-0.1, 0.0, 0.0),
    "ltoe": (0.0, 0.0, 0.05),
    "rtoe": (0.0, 0.0, 0.05),
}
SIDE_NAMES = {
    "clavicle": "Shoulder",
    "arm": "Arm",
    "forearm": "ForeArm",
    "hand": "Hand",
    "thigh": "UpLeg",
    "shin": "Leg",
    "foot": "Foot",
}
SCHEMES = {
    "mixamo": {"prefix": "mixamorig:", "spine": "Spine", "chest": "Spine1", "toe": "ToeBase"},
    "cmu": {"prefix": "", "spine": "LowerBack", "chest": "Spine", "toe": "ToeBase"},
    "lafan": {"prefix": "", "spine": "Spine", "chest": "Spine1", "toe": "Toe"},
}
"""Joint naming schemes: Mixamo's ``mixamorig:`` names, CMU's BVH conversions, LAFAN1."""
ARMS_DOWN = {"larm": (-80.0, 0.0, 0.0), "rarm": (80.0, 0.0, 0.0)}
"""Rotation channel values (Z, X, Y, degrees) of the second frame: arms hanging."""
HEIGHT = 1.72  # metres, head top over the toes at rest


def joint_name(role: str, scheme: str) -> str:
    """The name of joint ``role`` (``"larm"``, ``"spine"``...) in ``scheme``."""
    names = SCHEMES[scheme]
    prefix = names["prefix"]
    if role in ("spine", "chest"):
        return prefix + names[role]
    if role in ("hips", "neck", "head"):
        return prefix + role.capitalize()
    side = "Left" if role[0] == "l" else "Right"
    part = role[1:]
    return prefix + side + (names["toe"] if part == "toe" else SIDE_NAMES[part])


def file_vector(vector, up: str) -> tuple[float, float, float]:
    """A y-up vector as a file with ``up`` writes it."""
    x, y, z = vector
    return (x, y, z) if up == "y" else (x, -z, y)


def humanoid_bvh(
    scheme: str = "mixamo",
    unit: float = 0.01,
    up: str = "y",
    frames: int = 3,
    frame_time: str = "0.0333333",
    positions: bool = False,
) -> str:
    """The BVH text of the humanoid.

    Parameters
    ----------
    scheme : {"mixamo", "cmu", "lafan"}
    unit : float
        Metres per file unit (0.01: centimetres).
    up : {"y", "z"}
    frames : int
        Frame 0 is the T-pose, frame 1 has the arms down, later frames walk
        forward (+z when y is up) by 10 cm a frame with the arms down.
    frame_time : str
        Written as is.
    positions : bool
        Every joint has position channels, holding its offset, and ``OFFSET
        0 0 0`` (as Truebones and MakeHuman export); by default only the root.
    """
    rotation = "Zrotation Xrotation Yrotation" if up == "y" else "Yrotation Xrotation Zrotation"
    children: dict[str | None, list] = {}
    for role, parent, offset in BODY:
        children.setdefault(parent, []).append((role, offset))
    lines = ["HIERARCHY"]

    def joint(role: str, offset, depth: int) -> None:
        pad = "  " * depth
        keyword = "ROOT" if depth == 0 else "JOINT"
        lines.append(f"{pad}{keyword} {joint_name(role, scheme)}")
        lines.append(f"{pad}{{")
        vector = np.array(offset) / unit * (0.0 if positions else 1.0)
        lines.append(f"{pad}  OFFSET {' '.join(f'{v:g}' for v in file_vector(vector, up))}")
        moves = depth == 0 or positions
        position = "Xposition Yposition Zposition " if moves else ""
        lines.append(f"{pad}  CHANNELS {6 if moves else 3} {position}{rotation}")
        for kid, kid_offset in children.get(role, []):
            joint(kid, kid_offset, depth + 1)
        if role in END_SITES:
            end = np.array(END_SITES[role]) / unit
            lines.append(f"{pad}  End Site")
            lines.append(f"{pad}  {{")
            lines.append(f"{pad}    OFFSET {' '.join(f'{v:g}' for v in file_vector(end, up))}")
            lines.append(f"{pad}  }}")
        lines.append(f"{pad}}}")

    joint("hips", BODY[0][2], 0)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {frame_time}"]
    for frame in range(frames):
        root = np.array([0.0, 1.0, 0.1 * max(frame - 1, 0)]) / unit
        values = [*file_vector(root, up)]
        for role, parent, offset in BODY:
            if positions and parent is not None:
                values += [*file_vector(np.array(offset) / unit, up)]
            a, b, c = ARMS_DOWN.get(role, (0.0, 0.0, 0.0)) if frame else (0.0, 0.0, 0.0)
            values += [a, b, c] if up == "y" else [-a, b, c]
        lines.append(" ".join(f"{v:g}" for v in values))
    return "\n".join(lines) + "\n"


def write_humanoid(folder: Path, name: str, **options) -> Path:
    """Write :func:`humanoid_bvh` with ``options`` as ``folder / name``; its path."""
    path = folder / name
    path.write_text(humanoid_bvh(**options))
    return path
