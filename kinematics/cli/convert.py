"""The ``convert`` subcommand, and the motion files the commands are given and write.

Formats are chosen by extension (:mod:`kinematics.formats.dispatch`):
``IN.bvh``, ``IN.glb``, ``IN.gltf`` or ``IN.asf [IN.amc]`` in, ``OUT.bvh``,
``OUT.amc`` (also writing ``OUT.asf`` beside it), ``OUT.glb``, ``OUT.gltf``
or ``OUT.asf`` (the skeleton only) out. A glTF input's first animation is
the motion written to BVH or AMC; glTF out takes all of them.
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
    holds_skeleton,
    is_gltf,
    read_motion_files,
    read_named_motions,
    write_motion,
)
from ..formats.gltf import GLB_SUFFIX, GLTF_SUFFIX
from .options import add_frame_rate, plural


def register(subparsers) -> None:
    """Add the ``convert`` subcommand to an argparse subparsers object."""
    convert = subparsers.add_parser(
        "convert",
        help="convert between BVH, glTF and ASF/AMC (formats by extension)",
        description="Convert IN.bvh, IN.glb, IN.gltf or IN.asf IN.amc to OUT.bvh, OUT.amc "
        "(writing OUT.asf beside it), OUT.glb, OUT.gltf or OUT.asf. Forward kinematics of the "
        "output equals the input's; glTF is in metres with y up (the input scaled from its "
        "unit and turned upright).",
    )
    convert.add_argument(
        "files", nargs="+", type=Path, help="IN.bvh | IN.glb | IN.gltf | IN.asf [IN.amc], then OUT"
    )
    add_frame_rate(convert)
    gltf = convert.add_argument_group("glTF output")
    gltf.add_argument(
        "--mesh", action="store_true", help="add a capsule round every bone, skinned to the joints"
    )
    gltf.add_argument(
        "--metres-per-unit",
        type=float,
        metavar="M",
        help="metres per file length unit (default: the ASF's units, 0.0254 / length; for BVH "
        "the unit of m, cm, mm or inch that makes the figure nearest 1.7 m tall)",
    )
    gltf.add_argument(
        "--up",
        choices=("y", "z"),
        help="the input's vertical axis, turned to glTF's y (default: found from the skeleton)",
    )
    convert.set_defaults(run=run_convert)


def motion_output(text: str) -> Path:
    """An argparse type for a motion file to write: a path ending in .bvh, .amc, .glb or .gltf."""
    path = Path(text)
    if path.suffix.lower() not in MOTION_SUFFIXES:
        raise argparse.ArgumentTypeError(
            f"{text}: the motion is written as BVH (.bvh), AMC (.amc) or glTF (.glb, .gltf); "
            "give a file name ending in one of them"
        )
    return path


def read_motion(
    skeleton_path: Path, motion_path: Path | None, command: str, frame_rate: float = CMU_FRAME_RATE
) -> tuple[Skeleton, Motion]:
    """The skeleton and motion a command works on: a BVH or glTF file, or an ASF and its AMC."""
    if motion_path is None and not holds_skeleton(skeleton_path):
        raise ValueError(f"{command} needs the AMC motion after the ASF skeleton")
    skeleton, motion = read_motion_files(skeleton_path, motion_path, frame_rate)
    if motion is None:
        raise ValueError(f"{skeleton_path} has no animation for {command} to work on")
    return skeleton, motion


def run_convert(args: argparse.Namespace) -> int:
    """Read the inputs and write the output the extension asks for."""
    *inputs, output = args.files
    if not inputs or len(inputs) > 2:
        raise ValueError("expected IN.bvh OUT, IN.glb OUT or IN.asf [IN.amc] OUT")
    kind = output.suffix.lower()
    if kind in (GLB_SUFFIX, GLTF_SUFFIX):
        return _write_gltf(args, inputs, output)
    if args.mesh or args.metres_per_unit is not None or args.up is not None:
        raise ValueError("--mesh, --metres-per-unit and --up are for glTF output (.glb, .gltf)")
    skeleton, motion = read_motion_files(
        inputs[0], inputs[1] if len(inputs) > 1 else None, args.frame_rate
    )
    if kind in MOTION_SUFFIXES and motion is None:
        needs = "an animation" if is_gltf(inputs[0]) else "a motion: give the AMC after the ASF"
        raise ValueError(f"{output.name} needs {needs}")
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
            f"unknown output format {output.suffix or output.name!r} "
            "(expected .bvh, .amc, .asf, .glb or .gltf)"
        )
    return 0


def _write_gltf(args: argparse.Namespace, inputs: list[Path], output: Path) -> int:
    """``convert ... OUT.glb``: every motion of the input, as animations."""
    from ..formats.gltf.write import write_gltf  # pygltflib only when a glTF file is written

    skeleton, motions = read_named_motions(
        inputs[0], inputs[1] if len(inputs) > 1 else None, args.frame_rate
    )
    named = {Path(name).stem if not is_gltf(inputs[0]) else name: m for name, m in motions.items()}
    conversion = write_gltf(
        output, skeleton, named, metres_per_unit=args.metres_per_unit, up=args.up, mesh=args.mesh
    )
    frames = ", ".join(
        f"{plural(m.num_frames, 'frame')} at {m.frame_rate:g} Hz" for m in named.values()
    )
    what = f"{plural(len(named), 'animation')} ({frames})" if named else "no animation"
    turned = ", z up turned to y" if conversion.up == "z" else ""
    print(
        f"wrote {plural(len(skeleton.joint_names), 'joint')} and {what} to {output} "
        f"(metres, {conversion.metres_per_unit:.6g} per file unit{turned}"
        f"{', with capsules' if args.mesh else ''})"
    )
    return 0


def exact_text(value: float) -> str:
    """The shortest text of ``value`` that reads back equal (``120``, ``30.000030000029998``)."""
    short = f"{value:g}"
    return short if float(short) == value else repr(value)
