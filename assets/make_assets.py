"""Author the project's default skeleton and motions (run: ``make assets``).

The skeleton is a 31-bone human with the CMU bone names, topology and dof
layout, but its own proportions: segment lengths are fractions of body height
from Winter, "Biomechanics and Motor Control of Human Movement" (4th ed.,
2009, fig. 4.1), for a 1.72 m person, in the CMU length convention
(``length 0.45``: one unit is 2.54 / 0.45 cm). It stands in a T-pose at rest,
faces +z with y up. Limits are ordinary ranges of motion.

Motions are written by formula: ``walk.amc`` (a 1 s gait cycle repeated
three times), ``wave.amc`` (standing, waving the right hand) and
``rest.amc`` (one relaxed posture, arms down and elbows bent, for IK).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from kinematics import Motion, forward_kinematics, read_asf, write_amc  # noqa: E402
from kinematics.core.rotations import axis_rotation, matrix_to_euler  # noqa: E402
from kinematics.formats.atomic import atomic_write_text  # noqa: E402

HEIGHT_CM = 172.0
UNIT_CM = 2.54 / 0.45
FRAME_RATE = 120.0

# name, parent, direction, length (fraction of height), axis, dofs, limits (degrees)
SPINE = ((-30, 45), (-30, 30), (-30, 30))
BONES = [
    ("lhipjoint", "root", (1.0, -1.1, 0.2), 0.07, (0, 0, 0), "", ()),
    (
        "lfemur",
        "lhipjoint",
        (0, -1, 0),
        0.245,
        (0, 0, 0),
        "rx ry rz",
        ((-150, 30), (-60, 60), (-30, 60)),
    ),
    ("ltibia", "lfemur", (0, -1, 0), 0.246, (0, 0, 0), "rx", ((-5, 160),)),
    ("lfoot", "ltibia", (0, -0.29, 0.96), 0.104, (-90, 0, 0), "rx rz", ((-50, 40), (-30, 30))),
    ("ltoes", "lfoot", (0, -0.1, 1), 0.035, (-90, 0, 0), "rx", ((-40, 60),)),
    ("rhipjoint", "root", (-1.0, -1.1, 0.2), 0.07, (0, 0, 0), "", ()),
    (
        "rfemur",
        "rhipjoint",
        (0, -1, 0),
        0.245,
        (0, 0, 0),
        "rx ry rz",
        ((-150, 30), (-60, 60), (-60, 30)),
    ),
    ("rtibia", "rfemur", (0, -1, 0), 0.246, (0, 0, 0), "rx", ((-5, 160),)),
    ("rfoot", "rtibia", (0, -0.29, 0.96), 0.104, (-90, 0, 0), "rx rz", ((-50, 40), (-30, 30))),
    ("rtoes", "rfoot", (0, -0.1, 1), 0.035, (-90, 0, 0), "rx", ((-40, 60),)),
    ("lowerback", "root", (0, 1, -0.06), 0.068, (0, 0, 0), "rx ry rz", SPINE),
    ("upperback", "lowerback", (0, 1, 0.0), 0.068, (0, 0, 0), "rx ry rz", SPINE),
    ("thorax", "upperback", (0, 1, 0.03), 0.068, (0, 0, 0), "rx ry rz", SPINE),
    ("lowerneck", "thorax", (0, 1, 0.08), 0.05, (0, 0, 0), "rx ry rz", ((-40, 40),) * 3),
    ("upperneck", "lowerneck", (0, 1, -0.02), 0.05, (0, 0, 0), "rx ry rz", ((-40, 40),) * 3),
    ("head", "upperneck", (0, 1, 0), 0.06, (0, 0, 0), "rx ry rz", ((-40, 40),) * 3),
    ("lclavicle", "thorax", (0.95, 0.2, -0.05), 0.1, (0, 0, 0), "ry rz", ((-20, 20), (-15, 30))),
    (
        "lhumerus",
        "lclavicle",
        (1, 0, 0),
        0.186,
        (0, 0, -90),
        "rx ry rz",
        ((-60, 150), (-90, 90), (-100, 100)),
    ),
    ("lradius", "lhumerus", (1, 0, 0), 0.146, (0, 0, -90), "rx", ((-5, 150),)),
    ("lwrist", "lradius", (1, 0, 0), 0.03, (0, 0, -90), "ry", ((-90, 90),)),
    ("lhand", "lwrist", (1, 0, 0), 0.045, (0, 0, -90), "rx rz", ((-60, 60), (-80, 80))),
    ("lfingers", "lhand", (1, 0, 0), 0.04, (0, 0, -90), "rx", ((0, 90),)),
    ("lthumb", "lwrist", (0.7, 0, 0.7), 0.03, (0, 0, -90), "rx rz", ((-45, 45), (-45, 45))),
    ("rclavicle", "thorax", (-0.95, 0.2, -0.05), 0.1, (0, 0, 0), "ry rz", ((-20, 20), (-30, 15))),
    (
        "rhumerus",
        "rclavicle",
        (-1, 0, 0),
        0.186,
        (0, 0, 90),
        "rx ry rz",
        ((-60, 150), (-90, 90), (-100, 100)),
    ),
    ("rradius", "rhumerus", (-1, 0, 0), 0.146, (0, 0, 90), "rx", ((-5, 150),)),
    ("rwrist", "rradius", (-1, 0, 0), 0.03, (0, 0, 90), "ry", ((-90, 90),)),
    ("rhand", "rwrist", (-1, 0, 0), 0.045, (0, 0, 90), "rx rz", ((-60, 60), (-80, 80))),
    ("rfingers", "rhand", (-1, 0, 0), 0.04, (0, 0, 90), "rx", ((0, 90),)),
    ("rthumb", "rwrist", (-0.7, 0, 0.7), 0.03, (0, 0, 90), "rx rz", ((-45, 45), (-45, 45))),
]


def skeleton_text() -> str:
    """The ASF text of the default skeleton."""
    out = [
        "# Default skeleton of the kinematics project, written by assets/make_assets.py.",
        ":version 1.10",
        ":name kinematics-default",
        ":units",
        "  mass 1.0",
        "  length 0.45",
        "  angle deg",
        ":documentation",
        f"  A {HEIGHT_CM / 100:.2f} m human, CMU bone names and topology, T-pose at rest.",
        ":root",
        "  order TX TY TZ RX RY RZ",
        "  axis XYZ",
        "  position 0 0 0",
        "  orientation 0 0 0",
        ":bonedata",
    ]
    for index, (name, _, direction, fraction, axis, dofs, limits) in enumerate(BONES, start=1):
        unit = np.array(direction, dtype=float) / np.linalg.norm(direction)
        length = fraction * HEIGHT_CM / UNIT_CM
        out += [
            "  begin",
            f"    id {index}",
            f"    name {name}",
            "    direction " + " ".join(f"{v:.6f}" for v in unit),
            f"    length {length:.5f}",
            "    axis " + " ".join(f"{a:g}" for a in axis) + " XYZ",
        ]
        if dofs:
            out.append(f"    dof {dofs}")
            pairs = [f"({low:.1f} {high:.1f})" for low, high in limits]
            out.append("    limits " + pairs[0])
            out += ["           " + pair for pair in pairs[1:]]
        out.append("  end")
    children: dict[str, list[str]] = {}
    for name, parent, *_ in BONES:
        children.setdefault(parent, []).append(name)
    out += [":hierarchy", "  begin"]
    out += [f"    {parent} {' '.join(kids)}" for parent, kids in children.items()]
    out += ["  end"]
    return "\n".join(out) + "\n"


def empty_motion(skeleton, frames: int) -> Motion:
    """A motion of ``frames`` zero frames, in degrees."""
    count = skeleton.num_bones
    return Motion(
        np.zeros((frames, count, 3)),
        np.zeros((frames, count, 3)),
        np.zeros((frames, count)),
        True,
        FRAME_RATE,
    )


def set_angles(skeleton, motion: Motion, bone: str, **angles) -> None:
    """Set angles (degrees, arrays over frames) of one bone by axis name rx/ry/rz."""
    b = skeleton.bone_index(bone)
    for dof, value in angles.items():
        motion.angles[:, b, "xyz".index(dof[1])] = value


def relaxed_arms(skeleton, motion: Motion, swing=0.0, elbow=20.0) -> None:
    """Arms hanging by the sides, swinging ``swing`` degrees (left forward when > 0).

    Each upper arm is lowered 75 degrees from the T-pose about the body's
    front axis, then swung about the sideways axis; the humerus dofs that
    give that world rotation G are the Euler angles of ``C^T G C``.
    """
    swing = np.broadcast_to(np.radians(swing), (motion.num_frames,))
    for side, sign in (("l", 1.0), ("r", -1.0)):
        bone = skeleton.bone_index(f"{side}humerus")
        lowered = axis_rotation(2, sign * np.radians(-75.0))
        world = axis_rotation(0, -sign * swing) @ lowered
        frame = skeleton.axis[bone]
        angles = matrix_to_euler(frame.T @ world @ frame, tuple(skeleton.rotation_order[bone]))
        motion.angles[:, bone] = np.degrees(angles)
    set_angles(skeleton, motion, "lradius", rx=elbow + np.maximum(swing, 0) * 0.8)
    set_angles(skeleton, motion, "rradius", rx=elbow + np.maximum(-swing, 0) * 0.8)


def standing_height(skeleton, motion: Motion) -> float:
    """Root height putting the lowest bone end of frame 0 on the floor (y = 0)."""
    pose = forward_kinematics(skeleton, motion.posture(0))
    return -float(pose.end[:, 1].min())


def walk(skeleton) -> Motion:
    """Three 1 s gait cycles walking along +z at about 1.3 m/s."""
    frames = 3 * int(FRAME_RATE)
    phase = 2 * np.pi * np.arange(frames) / FRAME_RATE
    motion = empty_motion(skeleton, frames)
    for side, shift in (("l", 0.0), ("r", np.pi)):
        p = phase + shift
        set_angles(skeleton, motion, f"{side}femur", rx=-22 * np.sin(p) - 5)
        set_angles(
            skeleton, motion, f"{side}tibia", rx=30 + 28 * np.sin(p + 1.2) + 8 * np.sin(2 * p)
        )
        set_angles(skeleton, motion, f"{side}foot", rx=-8 * np.sin(p + 0.6))
        set_angles(skeleton, motion, f"{side}toes", rx=10 * np.maximum(np.sin(p - 1.0), 0))
    relaxed_arms(skeleton, motion, swing=18 * np.sin(phase + np.pi), elbow=15.0)
    set_angles(skeleton, motion, "lowerback", rx=4.0, ry=-3 * np.sin(phase))
    set_angles(skeleton, motion, "thorax", ry=4 * np.sin(phase))
    set_angles(skeleton, motion, "head", rx=-4.0)
    root = skeleton.bone_index("root")
    motion.angles[:, root, 1] = 4 * np.sin(phase)
    # Each frame's lowest point touches the floor: the body rises and falls with the legs.
    lowest = forward_kinematics(skeleton, motion).end[..., 1].min(axis=1)
    speed = 130.0 / UNIT_CM
    motion.translation[:, root, 1] = -lowest
    motion.translation[:, root, 2] = speed * np.arange(frames) / FRAME_RATE
    return motion


def wave(skeleton) -> Motion:
    """Two seconds standing and waving the right hand above the shoulder."""
    frames = 2 * int(FRAME_RATE)
    t = np.arange(frames) / FRAME_RATE
    raise_arm = np.clip(t / 0.4, 0, 1)
    motion = empty_motion(skeleton, frames)
    relaxed_arms(skeleton, motion)
    # Raise the arm to the side, twist it so the elbow bends upwards, wave the forearm.
    set_angles(
        skeleton, motion, "rhumerus", rx=10 * raise_arm, ry=90 * raise_arm, rz=75 - 85 * raise_arm
    )
    wave_angle = 70 + 20 * np.sin(2 * np.pi * 1.5 * t)
    set_angles(skeleton, motion, "rradius", rx=20 + raise_arm * wave_angle)
    set_angles(skeleton, motion, "rhand", rz=raise_arm * 15 * np.sin(2 * np.pi * 1.5 * t + 0.5))
    set_angles(skeleton, motion, "head", ry=-12 * raise_arm, rx=-5.0)
    set_angles(skeleton, motion, "lowerback", rz=3 * raise_arm)
    set_angles(skeleton, motion, "lfemur", rx=-3.0)
    set_angles(skeleton, motion, "rfemur", rx=-3.0)
    set_angles(skeleton, motion, "ltibia", rx=6.0)
    set_angles(skeleton, motion, "rtibia", rx=6.0)
    root = skeleton.bone_index("root")
    motion.translation[:, root, 1] = standing_height(skeleton, motion)
    return motion


def rest(skeleton) -> Motion:
    """One relaxed posture (arms down, elbows and knees slightly bent) for IK."""
    motion = empty_motion(skeleton, 1)
    relaxed_arms(skeleton, motion, elbow=35.0)
    set_angles(skeleton, motion, "lhumerus", rx=15.0, rz=-65.0)
    set_angles(skeleton, motion, "rhumerus", rx=15.0, rz=65.0)
    for side in "lr":
        set_angles(skeleton, motion, f"{side}femur", rx=-8.0)
        set_angles(skeleton, motion, f"{side}tibia", rx=12.0)
        set_angles(skeleton, motion, f"{side}foot", rx=-4.0)
        set_angles(skeleton, motion, f"{side}fingers", rx=20.0)
    root = skeleton.bone_index("root")
    motion.translation[:, root, 1] = standing_height(skeleton, motion)
    return motion


def main(folder: Path = HERE) -> None:
    """Write skeleton.asf, walk.amc, wave.amc and rest.amc into ``folder``."""
    atomic_write_text(folder / "skeleton.asf", skeleton_text())
    skeleton = read_asf(folder / "skeleton.asf")
    for name, make in (("walk", walk), ("wave", wave), ("rest", rest)):
        motion = make(skeleton)
        limits = np.degrees(skeleton.limits)
        outside = (motion.angles < limits[..., 0] - 1e-9) | (motion.angles > limits[..., 1] + 1e-9)
        if outside.any():
            frame, bone, axis = np.argwhere(outside)[0]
            raise SystemExit(f"{name}: {skeleton.bone_names[bone]} r{'xyz'[axis]} outside limits")
        write_amc(folder / f"{name}.amc", motion, skeleton)
        print(f"wrote {name}.amc: {motion.num_frames} frames")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
