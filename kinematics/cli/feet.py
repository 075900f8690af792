"""The ``feet`` subcommand: find foot contacts and lock the feet on them."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ..edit.contacts import UP_AXES, detect_contacts
from ..edit.edits import Edits
from ..edit.feet import lock_feet, plan_locks
from ..edit.sidecar import sidecar_path, write_sidecar
from ..formats.atomic import check_writable
from ..formats.dispatch import holds_skeleton, write_motion
from .convert import motion_output, read_motion
from .options import add_frame_rate


def register(subparsers) -> None:
    """Add the ``feet`` subcommand to an argparse subparsers object."""
    feet = subparsers.add_parser(
        "feet",
        help="find foot contacts and lock the feet on them (no foot skate)",
        description="Find the frames where each foot point (the end of a foot or toe bone) is "
        "near the ground and slow, pin it there with IK on the leg, blend in and out, write the "
        "motion and print a JSON summary: contacts per foot point (the file's frame numbers), "
        "foot skate before and after (mean horizontal speed of the pinned points, file units "
        "per second), frames not reached, seconds. Exit status 0 when every pinned frame is "
        "reached, 1 when some are not.",
    )
    feet.add_argument("skeleton", type=Path, help="ASF skeleton, or a BVH or glTF file")
    feet.add_argument("motion", type=Path, nargs="?", help="AMC motion (with an ASF)")
    feet.add_argument(
        "-o",
        "--output",
        required=True,
        type=motion_output,
        help="file to write: .amc, .bvh, .glb or .gltf",
    )
    feet.add_argument(
        "--feet",
        action="append",
        metavar="BONE[,BONE...]",
        help="the bones of one foot whose ends touch the ground, e.g. lfoot,ltoes; once per "
        "foot (default: lfoot,ltoes and rfoot,rtoes, or the BVH names LeftFoot,LeftToeBase, ...)",
    )
    feet.add_argument(
        "--ground", type=float, help="ground height (y), file units (default: from the motion)"
    )
    feet.add_argument(
        "--height",
        type=float,
        help="a contact begins below ground + HEIGHT, file units "
        "(default: 5%% of the skeleton's standing height)",
    )
    feet.add_argument(
        "--speed",
        type=float,
        help="... and slower than SPEED, file units per second "
        "(default: 25%% of the standing height per second)",
    )
    feet.add_argument(
        "--min-frames",
        type=int,
        help="shortest contact kept, and longest gap closed, in frames (default: 0.05 s)",
    )
    feet.add_argument(
        "--blend",
        type=int,
        help="frames over which a leg eases into and out of its lock (default: 0.1 s)",
    )
    feet.add_argument(
        "--up",
        choices=tuple(UP_AXES),
        default="y",
        help="the motion's vertical axis (default y; z for Z-up exports)",
    )
    feet.add_argument(
        "--sidecar",
        action="store_true",
        help="also write the locks to OUT.edits.json beside the output",
    )
    add_frame_rate(feet)
    feet.set_defaults(run=run_feet)


def run_feet(args: argparse.Namespace) -> int:
    """The ``feet`` subcommand; returns 0 when every pinned frame was reached, 1 when not."""
    started = time.perf_counter()
    check_writable(args.output)
    if args.blend is not None and args.blend < 0:
        raise ValueError(f"--blend must be a number of frames, 0 or more; got {args.blend}")
    skeleton, motion = read_motion(args.skeleton, args.motion, args.command, args.frame_rate)
    feet = None
    if args.feet:
        feet = [
            tuple(bone.strip() for bone in text.split(",") if bone.strip()) for text in args.feet
        ]
    contacts = detect_contacts(
        skeleton, motion, feet, args.ground, args.height, args.speed, args.min_frames, up=args.up
    )
    locks = plan_locks(skeleton, motion, contacts)
    result = lock_feet(skeleton, motion, locks, args.blend, up=args.up)
    write_motion(args.output, skeleton, result.motion, holds_skeleton(args.skeleton))
    if args.sidecar:
        write_sidecar(sidecar_path(args.output), Edits(locks=locks), skeleton, result.motion)
    number = motion.first_frame
    settings = contacts.settings
    summary = {
        "frames": [number, number + motion.num_frames - 1],
        "ground": settings.ground,
        "height": settings.height,
        "speed": settings.speed,
        "min_frames": settings.min_frames,
        "contacts": {
            bone: (intervals + number).tolist() for bone, intervals in contacts.intervals.items()
        },
        "legs": result.legs,
        "skate_before": result.skate_before,
        "skate_after": result.skate_after,
        "unreached": {
            bone: (frames + number).tolist() for bone, frames in result.unreached.items()
        },
        "seconds": time.perf_counter() - started,
    }
    print(json.dumps(summary, allow_nan=False))
    return 1 if any(len(frames) for frames in result.unreached.values()) else 0
