"""The ``retarget`` subcommand: a motion played by another skeleton, written in its files."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..edit.retarget import retarget_motion
from ..edit.retarget_map import read_retarget_map
from ..edit.retarget_plan import RetargetPlan
from ..formats.atomic import check_writable
from ..formats.dispatch import ASF_SUFFIX, read_motion_files, write_motion
from .convert import motion_output, read_motion
from .options import add_frame_rate, plural

SHOW_MAP = True
"""What ``--map`` without a file leaves in ``args.map``: print the map found."""


def register(subparsers) -> None:
    """Add the ``retarget`` subcommand to an argparse subparsers object."""
    command = subparsers.add_parser(
        "retarget",
        help="play a motion on another skeleton (other proportions, rest pose, names)",
        description="Retarget SRC's motion onto the skeleton of TARGET (its motion, if any, is "
        "ignored) and write it as OUT.amc (with OUT.asf beside it unless TARGET is an ASF), "
        "OUT.bvh or OUT.glb. Bones are paired by their names (CMU ASF and BVH, Mixamo, LAFAN1, "
        "SMPL, Blender); each target segment points the source's way from its own rest pose, "
        "the root moves scaled by the ratio of leg lengths, and the source's foot contacts are "
        "locked on the target's feet.",
    )
    command.add_argument("source", type=Path, help="SRC.asf (then SRC.amc), SRC.bvh or SRC.glb")
    command.add_argument("motion", type=Path, nargs="?", help="SRC.amc (with an ASF)")
    command.add_argument(
        "--to",
        required=True,
        type=Path,
        metavar="TARGET",
        help="TARGET.asf, TARGET.bvh or TARGET.glb",
    )
    command.add_argument(
        "-o",
        "--output",
        type=motion_output,
        metavar="OUT",
        help="OUT.amc, OUT.bvh or OUT.glb to write",
    )
    command.add_argument(
        "--map",
        nargs="?",
        const=SHOW_MAP,
        type=Path,
        metavar="MAP.json",
        help="read which source bones drive which target bones from MAP.json; without a file, "
        "print the map found by the names (JSON, to edit and give back) and write nothing",
    )
    command.add_argument(
        "--no-feet",
        dest="feet",
        action="store_false",
        help="do not lock the source's foot contacts on the target's feet",
    )
    command.add_argument(
        "--hands",
        action="store_true",
        help="keep the wrists where the source's are relative to the root, scaled (IK on the arms)",
    )
    add_frame_rate(command)
    command.set_defaults(run=run_retarget)


def run_retarget(args: argparse.Namespace) -> int:
    """The ``retarget`` subcommand; returns 0 once the output (or the map) is written."""
    showing = args.map is SHOW_MAP
    if showing and args.output is not None:
        raise ValueError("--map without a file prints the map only: leave out -o, or give MAP.json")
    if not showing and args.output is None:
        raise ValueError(
            "give the file to write, -o OUT.amc, OUT.bvh or OUT.glb (or --map to see the map)"
        )
    if args.output is not None:
        check_writable(args.output)
    source, motion = read_motion(args.source, args.motion, args.command, args.frame_rate)
    target, _ = read_motion_files(args.to, None)
    mapping = None if showing or args.map is None else read_retarget_map(args.map, source, target)
    plan = RetargetPlan(source, target, mapping)
    if showing:
        sys.stdout.write(plan.mapping.to_json())
        return 0
    result = retarget_motion(plan, motion, args.feet, args.hands)
    asf = write_motion(args.output, target, result, args.to.suffix.lower() != ASF_SUFFIX)
    print(
        f"wrote {plural(result.num_frames, 'frame')} of {args.motion or args.source} on "
        f"{args.to.name} ({plural(len(plan.mapping.groups), 'group')} of bones, scale "
        f"{plan.scale:.4g}, feet {'locked' if args.feet else 'not locked'}) to {args.output}"
        + (f" and its skeleton to {asf}" if asf else "")
    )
    return 0
