"""The ``kinematics`` command line: inspect files, export forward kinematics, solve IK.

Every command exits 0 on success and 2 on bad input or arguments, printing
``FILE:LINE: message`` (or the message) on stderr and never a traceback.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from pathlib import Path

import numpy as np

from ..core.fk import forward_kinematics
from ..core.frame_range import FrameRange
from ..core.joints import joint_positions
from ..core.skeleton import Skeleton
from ..formats.atomic import atomic_write, check_writable
from ..formats.dispatch import holds_skeleton, read_named_motions
from ..formats.errors import FormatError
from .convert import read_motion
from .convert import register as register_convert
from .feet import register as register_feet
from .ik import register as register_ik
from .options import (
    ArgumentParser,
    add_frame_rate,
    add_version,
    frame_range,
    plural,
    target_arguments,
)
from .retarget import register as register_retarget


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default ``sys.argv[1:]``) and return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(target_arguments(sys.argv[1:] if argv is None else argv))
    except SystemExit as stop:
        return int(stop.code or 0)
    try:
        return args.run(args)
    except BrokenPipeError:
        # The reader went away (``kinematics study ... | head``): stop quietly, as the
        # Python documentation advises (signal module, "Note on SIGPIPE").
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except FormatError as error:
        print(error, file=sys.stderr)
    except (ValueError, KeyError) as error:
        message = error.args[0] if error.args else str(error)
        print(f"kinematics {args.command}: error: {message}", file=sys.stderr)
    except OSError as error:
        print(f"kinematics {args.command}: error: {error}", file=sys.stderr)
    return 2


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = ArgumentParser(
        prog="kinematics", description="Acclaim ASF/AMC motion capture: inspect, FK, IK."
    )
    add_version(parser)
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    info = commands.add_parser("info", help="summarise a skeleton and optionally a motion")
    info.add_argument("skeleton", type=Path, help="ASF, BVH or glTF (.glb, .gltf) file")
    info.add_argument("motion", type=Path, nargs="?", help="AMC file (with an ASF)")
    add_frame_rate(info)
    info.set_defaults(run=run_info)

    fk = commands.add_parser("fk", help="write bone start/end positions of a motion")
    fk.add_argument("skeleton", type=Path, help="ASF, BVH or glTF (.glb, .gltf) file")
    fk.add_argument("motion", type=Path, nargs="?", help="AMC file (with an ASF)")
    fk.add_argument("-o", "--output", type=Path, required=True, help="output .npz (or .csv)")
    fk.add_argument(
        "--frames",
        type=frame_range,
        default=FrameRange(),
        metavar="FIRST:LAST[:STEP]",
        help="frame numbers as in the file (an AMC's own, a BVH's from 1), LAST included: "
        "1:100, 50 (one frame), "
        "1:2751:10 (every tenth); FIRST or LAST left out: the motion's first or last "
        "(default: all)",
    )
    fk.add_argument("--csv", action="store_true", help="write CSV instead of npz")
    add_frame_rate(fk)
    fk.set_defaults(run=run_fk)

    register_ik(commands)
    register_convert(commands)
    register_feet(commands)
    register_retarget(commands)
    return parser


def run_info(args: argparse.Namespace) -> int:
    """Print bones, dofs, limits and (with motions) their frames, rate and duration."""
    skeleton, motions = read_named_motions(args.skeleton, args.motion, args.frame_rate)
    print(describe_skeleton(args.skeleton, skeleton))
    for name, motion in motions.items():
        unit = "degrees" if motion.degrees else "radians"
        last = motion.first_frame + motion.num_frames - 1
        where = args.motion or args.skeleton
        label = f"{where} [{name}]" if len(motions) > 1 or name != Path(where).name else where
        print(
            f"\nmotion {label}: {plural(motion.num_frames, 'frame')} "
            f"({motion.first_frame}..{last}) at {motion.frame_rate:g} Hz, "
            f"{motion.duration:.3f} s, angles in {unit}"
        )
    return 0


def describe_skeleton(path: Path, skeleton: Skeleton) -> str:
    """A human-readable table of a skeleton's bones."""
    unit = "deg" if skeleton.degrees else "rad"
    lines = [
        f"skeleton {path}: {skeleton.name or '(unnamed)'}, "
        f"{plural(len(skeleton.visible_bones), 'bone')}, "
        f"{plural(skeleton.num_rotation_dofs, 'rotational dof')}, "
        f"length unit {skeleton.length_unit:g}, angles in {unit}",
        f"{'bone':<12} {'parent':<12} {'length':>9}  {'dofs':<18} limits",
    ]
    limited = 0
    for b in skeleton.visible_bones:
        name = skeleton.bone_names[b]
        parent = skeleton.bone_names[skeleton.visible_parent(b)] if b else "-"
        limits = " ".join(f"({low:g} {high:g})" for low, high in skeleton.dof_limits[b])
        limited += bool(skeleton.dof_limits[b])
        dofs = " ".join(skeleton.dofs[b]) or "-"
        lines.append(
            f"{name:<12} {parent:<12} {skeleton.length[b]:>9.4f}  {dofs:<18} {limits or '-'}"
        )
    others = len(skeleton.visible_bones) - 1
    verb = "has" if limited == 1 else "have"
    lines.append(f"{limited} of {plural(others, 'bone')} {verb} limits")
    return "\n".join(lines)


def run_fk(args: argparse.Namespace) -> int:
    """Write ``bones``, ``frames``, ``start``, ``end`` (ASF), or ``joints``, ``positions``."""
    check_writable(args.output)
    skeleton, motion = read_motion(args.skeleton, args.motion, "fk", args.frame_rate)
    indices = args.frames.indices(motion, str(args.motion or args.skeleton))
    pose = forward_kinematics(skeleton, motion)
    frames = motion.first_frame + indices
    if holds_skeleton(args.skeleton):
        return write_joint_positions(
            args, skeleton, frames, joint_positions(skeleton, pose)[indices]
        )
    start, end = pose.start[indices], pose.end[indices]
    if args.csv or args.output.suffix.lower() == ".csv":
        with atomic_write(args.output) as stream:
            stream.write(fk_csv(skeleton.bone_names, frames, start, end))
    else:
        buffer = io.BytesIO()
        np.savez(buffer, bones=np.array(skeleton.bone_names), frames=frames, start=start, end=end)
        with atomic_write(args.output, binary=True) as stream:
            stream.write(buffer.getvalue())
    print(
        f"wrote {plural(len(frames), 'frame')} x {plural(skeleton.num_bones, 'bone')} "
        f"to {args.output}"
    )
    return 0


def write_joint_positions(
    args: argparse.Namespace, skeleton: Skeleton, frames: np.ndarray, positions: np.ndarray
) -> int:
    """Write ``joints``, ``frames`` and ``positions`` (F x J x 3) as npz, or CSV rows."""
    joints = skeleton.joint_names
    if args.csv or args.output.suffix.lower() == ".csv":
        rows = ["frame,joint,x,y,z"]
        for f, frame in enumerate(frames):
            for j, joint in enumerate(joints):
                rows.append(f"{frame},{joint},{','.join(map(repr, positions[f, j].tolist()))}")
        with atomic_write(args.output) as stream:
            stream.write("\n".join(rows) + "\n")
    else:
        buffer = io.BytesIO()
        np.savez(buffer, joints=np.array(joints), frames=frames, positions=positions)
        with atomic_write(args.output, binary=True) as stream:
            stream.write(buffer.getvalue())
    print(f"wrote {plural(len(frames), 'frame')} x {plural(len(joints), 'joint')} to {args.output}")
    return 0


def fk_csv(bones, frames: np.ndarray, start: np.ndarray, end: np.ndarray) -> str:
    """CSV text with one row per frame and bone.

    Parameters
    ----------
    bones : sequence of str, length B
    frames : ndarray of int, shape (F,)
    start, end : ndarray, shape (F, B, 3)
    """
    rows = ["frame,bone,start_x,start_y,start_z,end_x,end_y,end_z"]
    for f, frame in enumerate(frames):
        for b, bone in enumerate(bones):
            values = ",".join(map(repr, [*start[f, b].tolist(), *end[f, b].tolist()]))
            rows.append(f"{frame},{bone},{values}")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    sys.exit(main())
