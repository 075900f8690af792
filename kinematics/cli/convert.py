"""The ``convert`` subcommand, and the motion files the commands are given and write.

Formats are chosen by extension (:mod:`kinematics.formats.dispatch`):
``IN.bvh`` or ``IN.asf [IN.amc]`` in, ``OUT.bvh``, ``OUT.amc`` (also writing
``OUT.asf`` beside it) or ``OUT.asf`` (the skeleton only) out.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.motion import CMU_FRAME_RATE, Motion
from ..core.skeleton import Skeleton
from ..formats.asf_write import write_asf
from ..formats.dispatch import (
    AMC_SUFFIX,
    ASF_SUFFIX,
    BVH_SUFFIX,
    MOTION_SUFFIXES,
    is_bvh,
    read_motion_files,
    write_motion,
)
from .options import add_frame_rate, plural


def register(subparsers) -> None:
    """Add the ``convert`` subcommand to an argparse subparsers object."""
    convert = subparsers.add_parser(
        "convert",
        help="convert between BVH and ASF/AMC (formats by extension)",
        description="Convert IN.bvh or IN.asf IN.amc to OUT.bvh, OUT.amc (writing OUT.asf "
        "beside it) or OUT.asf. Forward kinematics of the output equals the input's.",
    )
    convert.add_argument("files", nargs="+", type=Path, help="IN.bvh | IN.asf [IN.amc], then OUT")
    add_frame_rate(convert)
    convert.set_defaults(run=run_convert)


def motion_output(text: str) -> Path:
    """An argparse type for a motion file to write: a path ending in .bvh or .amc."""
    path = Path(text)
    if path.suffix.lower() not in MOTION_SUFFIXES:
        raise argparse.ArgumentTypeError(
            f"{text}: the motion is written as BVH (.bvh) or AMC (.amc); "
            "give a file name ending in one of them"
        )
    return path


def read_motion(
    skeleton_path: Path, motion_path: Path | None, command: str, frame_rate: float = CMU_FRAME_RATE
) -> tuple[Skeleton, Motion]:
    """The skeleton and motion a command works on: a BVH file, or an ASF and its AMC."""
    if motion_path is None and not is_bvh(skeleton_path):
        raise ValueError(f"{command} needs the AMC motion after the ASF skeleton")
    return read_motion_files(skeleton_path, motion_path, frame_rate)


def run_convert(args: argparse.Namespace) -> int:
    """Read the inputs and write the output the extension asks for."""
    *inputs, output = args.files
    if not inputs or len(inputs) > 2:
        raise ValueError("expected IN.bvh OUT or IN.asf [IN.amc] OUT")
    skeleton, motion = read_motion_files(
        inputs[0], inputs[1] if len(inputs) > 1 else None, args.frame_rate
    )
    kind = output.suffix.lower()
    if kind in MOTION_SUFFIXES and motion is None:
        raise ValueError(f"{output.name} needs a motion: give the AMC after the ASF")
    if kind in MOTION_SUFFIXES:
        asf = write_motion(output, skeleton, motion, asf_beside=True)
    if kind == BVH_SUFFIX:
        print(
            f"wrote {plural(motion.num_frames, 'frame')} of "
            f"{plural(len(skeleton.visible_bones), 'joint')} "
            f"at {motion.frame_rate:g} Hz to {output}"
        )
    elif kind == AMC_SUFFIX:
        print(
            f"wrote {asf} ({plural(skeleton.num_bones, 'bone')}) and {output} "
            f"({plural(motion.num_frames, 'frame')}; AMC keeps no frame rate: read it with "
            f"--frame-rate {exact_text(motion.frame_rate)})"
        )
    elif kind == ASF_SUFFIX:
        write_asf(output, skeleton)
        print(f"wrote {output} ({plural(skeleton.num_bones, 'bone')})")
    else:
        raise ValueError(
            f"unknown output format {output.suffix or output.name!r} (expected .bvh, .amc or .asf)"
        )
    return 0


def exact_text(value: float) -> str:
    """The shortest text of ``value`` that reads back equal (``120``, ``30.000030000029998``)."""
    short = f"{value:g}"
    return short if float(short) == value else repr(value)
