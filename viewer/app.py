"""Command line entry point ``kinematics-viewer``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from kinematics.cli.options import (
    ArgumentParser,
    add_posing_options,
    add_solver_options,
    add_target_option,
    add_version,
    frame_range,
    parse_point,
    solver_options,
    target_arguments,
)
from kinematics.cli.posing import target_priorities
from kinematics.formats.atomic import check_writable

from .edit.commands import add_target, switch_scene
from .edit.recovery import start_autosave
from .export.overlay import Overlays
from .model.figure import UP_AXES
from .model.paths import default_files
from .model.scene import load_files
from .model.state import ViewerState

DEFAULT_SIZE = (1280, 720)
MAX_SIZE = 16384
"""The largest image or window width and height, pixels (OpenGL's usual texture limit)."""

MSAA_SAMPLES = (0, 2, 4, 8, 16)
"""The multisampling sample counts ``--msaa`` takes (0: off)."""


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``WIDTHxHEIGHT`` such as ``1280x720``, each 1 to :data:`MAX_SIZE`."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, got {text!r}") from None
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    if width > MAX_SIZE or height > MAX_SIZE:
        raise argparse.ArgumentTypeError(f"the largest size is {MAX_SIZE}x{MAX_SIZE}, got {text!r}")
    return width, height


def parse_samples(text: str) -> int:
    """Parse a multisampling sample count, one of :data:`MSAA_SAMPLES`."""
    counts = ", ".join(map(str, MSAA_SAMPLES))
    try:
        samples = int(text)
    except ValueError:
        samples = None
    if samples not in MSAA_SAMPLES:
        raise argparse.ArgumentTypeError(
            f"the sample counts that work are {counts} (0: off); got {text!r}"
        )
    return samples


def build_parser() -> argparse.ArgumentParser:
    """The command line interface."""
    parser = ArgumentParser(
        prog="kinematics-viewer",
        description=(
            "Play Acclaim ASF/AMC and BVH motion capture with forward kinematics and bend chains "
            "with inverse kinematics by dragging their targets."
        ),
    )
    parser.add_argument(
        "files",
        nargs="*",
        type=Path,
        help="a skeleton (.asf) and motions (.amc), or BVH files (.bvh) of one skeleton, and "
        "optionally joint limits (.json, .toml); default: the bundled skeleton and walk",
    )
    parser.add_argument(
        "--joint-limits",
        type=Path,
        action="append",
        default=[],
        metavar="FILE",
        help="joint limits per joint, degrees, JSON or TOML (as kinematics ik --joint-limits)",
    )
    add_version(parser)
    parser.add_argument("--headless", action="store_true", help="render offscreen and exit")
    parser.add_argument(
        "--screenshot", type=Path, help="PNG to write (--headless); F12 target otherwise"
    )
    parser.add_argument(
        "--frame", type=int, help="frame to show, the motion file's frame number (default: first)"
    )
    parser.add_argument(
        "--size",
        type=parse_size,
        default=DEFAULT_SIZE,
        help=f"WIDTHxHEIGHT, at most {MAX_SIZE}x{MAX_SIZE} (default 1280x720)",
    )
    parser.add_argument(
        "--msaa",
        type=parse_samples,
        help=f"MSAA samples per pixel: {', '.join(map(str, MSAA_SAMPLES))} "
        "(default: 4 on a GPU, 0 on a software renderer)",
    )
    parser.add_argument(
        "--up",
        choices=UP_AXES,
        help="the files' vertical axis, shown upright (default: found from the skeleton's "
        "rest pose, z when it is taller along z than along y)",
    )
    parser.add_argument("--trace", type=Path, help="write one JSON line per rendered frame")
    add_video_options(parser)
    ik = parser.add_argument_group("inverse kinematics")
    ik.add_argument(
        "--chain",
        action="append",
        default=[],
        metavar="BASE:EFFECTOR",
        help="start with an IK chain, its target on the effector (repeatable)",
    )
    add_target_option(ik, "initial target of the n-th --chain, file length units (repeatable)")
    add_posing_options(ik)
    add_solver_options(ik)
    ik.add_argument("--paused", action="store_true", help="start with playback paused")
    return parser


def add_video_options(parser: argparse.ArgumentParser) -> None:
    """``--video`` and the options that go with it (``--headless`` export)."""
    video = parser.add_argument_group("video export (with --headless)")
    video.add_argument(
        "--video",
        type=Path,
        metavar="OUT.mp4|OUT.gif|OUT_%%04d.png",
        help="export the motion as H.264 video, an animated GIF, numbered PNG files or glTF "
        "(OUT.glb: the motion itself, with a skinned capsule mesh)",
    )
    video.add_argument(
        "--frames",
        type=frame_range,
        metavar="FIRST:LAST[:STEP]",
        help="frame numbers as in the file, LAST included (default: all); "
        "a STEP sets the rate to the motion's divided by it",
    )
    video.add_argument(
        "--fps",
        type=float,
        help="frames per second, at most the motion's: the motion is sampled in time, "
        "each frame the nearest (default: the motion's; a GIF's at most 25)",
    )
    video.add_argument(
        "--overlay",
        type=parse_overlays,
        default=Overlays(),
        metavar="frame,error,plot",
        help="draw the frame number and time, the IK error, the convergence plot (default none)",
    )
    video.add_argument(
        "--target-to",
        type=parse_point,
        action="append",
        default=[],
        metavar="X,Y,Z",
        help="drag the n-th --chain's target in a line from its --target to here over "
        "the video (repeatable)",
    )


def join_points(argv: list[str], option: str) -> list[str]:
    """``argv`` with ``option X Y Z`` or ``option X,Y,Z`` as one ``option=X,Y,Z``.

    As :func:`kinematics.cli.options.target_arguments` does for ``--target``,
    so that negative coordinates are not taken for options.
    """
    words, result = list(argv), []
    while words:
        word = words.pop(0)
        numbers = 0
        while numbers < min(3, len(words)) and is_number(words[numbers]):
            numbers += 1
        if word == option and numbers == 3:
            result.append(f"{option}={','.join(words[:3])}")
            del words[:3]
        elif word == option and words and "," in words[0]:
            result.append(f"{option}={words.pop(0)}")
        else:
            result.append(word)
    return result


def is_number(word: str) -> bool:
    """Whether ``word`` reads as a float."""
    try:
        float(word)
    except ValueError:
        return False
    return True


def parse_overlays(text: str) -> Overlays:
    """``--overlay``: overlay names, comma-separated."""
    try:
        return Overlays.parse(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def check_video_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse option mixes that cannot work, with the parser's one-line error."""
    if args.headless and args.screenshot is None and args.video is None:
        parser.error("--headless needs --screenshot OUT.png or --video OUT.mp4")
    if args.video is not None and not args.headless:
        parser.error("--video needs --headless (in the window: Files, Export video...)")
    if args.video is not None and args.screenshot is not None:
        parser.error("--headless takes --screenshot or --video, not both")
    if args.video is not None and args.frame is not None:
        parser.error("--frame N goes with --screenshot; a video takes --frames FIRST:LAST")
    video_only = {
        "--frames": args.frames is not None,
        "--fps": args.fps is not None,
        "--overlay": args.overlay.any(),
        "--target-to": bool(args.target_to),
    }
    given = [name for name, used in video_only.items() if used]
    if given and args.video is None:
        parser.error(f"{given[0]} goes with --headless --video OUT.mp4")


def add_chains(state: ViewerState, args: argparse.Namespace) -> None:
    """Set up the IK session from ``--chain``, ``--target``, the posing and solver options.

    ``--pin`` pins its bones where the shown frame has them.

    Raises
    ------
    ValueError
        For a bad chain or bone, more targets or priorities than chains or a
        parameter out of range.
    """
    if len(args.target) > len(args.chain):
        raise ValueError(f"{len(args.target)} --target for {len(args.chain)} --chain")
    priorities = target_priorities(len(args.chain), args)
    state.ik.options = solver_options(args)
    posing = state.ik.posing
    posing.translate_root, posing.balance = args.translate_root, args.balance
    for index, text in enumerate(args.chain):
        target = add_target(state, text)
        # a target without --priority keeps the default, after the pins and balance of the moment
        target.priority = priorities[index] if index < len(args.priority) else None
        if index < len(args.target):
            target.position = np.array(args.target[index], dtype=float)
    if args.pin and state.scene is None:
        raise ValueError(f"--pin {args.pin[0]}: no skeleton is open")
    for bone in args.pin:
        try:
            posing.add_pin(state.scene.skeleton, state.posture(), bone)
        except ValueError as error:
            raise ValueError(f"--pin {bone}: {error}") from None
    state.history.clear()  # editing starts from what the command line set up


def initial_state(
    files: list[Path], frame: int | None = None, up: str | None = None
) -> ViewerState:
    """A state with ``files`` (or the defaults) opened, ``up`` upright, frame ``frame`` shown.

    Without ``up`` the up axis is found from the skeleton, and the Files
    message says when a file was found to be Z up (``Scene.up_note``).

    Raises
    ------
    kinematics.FormatError, OSError
        When the given files cannot be opened.
    """
    state = ViewerState()
    paths = files or default_files()
    if paths:
        scene = load_files(paths, None, up)
        opened = "opened " + ", ".join(p.name for p in paths)
        switch_scene(state, scene, f"{opened}; {scene.up_note}" if scene.up_note else opened)
        state.select(0)
        if not files:  # the bundled examples: saves go to the current folder, not among them
            for loaded in state.scene.motions:
                loaded.path = None
        if frame is not None:
            check_frame_number(state, frame)
            state.seek_number(frame)
    else:
        state.report("no default assets found; open an ASF skeleton", error=True)
    return state


def check_frame_number(state: ViewerState, number: int) -> None:
    """``ValueError`` unless ``number`` is a frame of the selected motion (the file's numbers)."""
    loaded = state.motion()
    if loaded is None:
        raise ValueError(f"--frame {number}: no motion is open")
    first, last = state.first_frame(), state.last_frame()
    if not first <= number <= last:
        raise ValueError(f"--frame {number} is not in {loaded.name} (frames {first}-{last})")


def write_headless_trace(state: ViewerState, size: tuple[int, int], path: Path) -> None:
    """``--trace`` with ``--headless``: the one frame rendered, as one record."""
    from .trace import TraceWriter, frame_record

    state.rendered_frames += 1
    writer = TraceWriter(path)
    writer.write(frame_record(state, size))
    writer.close()


def main(argv: list[str] | None = None) -> int:
    """Run the viewer (or render one image with ``--headless``); return the exit code."""
    parser = build_parser()
    words = sys.argv[1:] if argv is None else argv
    args = parser.parse_args(target_arguments(join_points(words, "--target-to")))
    check_video_arguments(parser, args)
    try:
        for output in (args.screenshot, args.trace):
            if output is not None:
                check_writable(output)
        if args.video is not None:
            from .export.job import check_output

            check_output(args.video, args.size)
        if args.headless and args.msaa:
            check_samples(args.msaa, offscreen_max_samples())
    except (OSError, ValueError) as error:
        print(f"kinematics-viewer: error: {error}", file=sys.stderr)
        return 2
    try:
        state = initial_state(args.files + args.joint_limits, args.frame, args.up)
        add_chains(state, args)
    except (OSError, ValueError) as error:  # FormatError is a ValueError
        print(f"kinematics-viewer: {error}", file=sys.stderr)
        return 2
    if args.headless and state.scene is not None and state.scene.up_note:
        print(f"kinematics-viewer: {state.scene.up_note}", file=sys.stderr)
    state.playback.playing = state.playback.playing and not args.paused
    state.panels.right_open = bool(state.ik.targets or state.ik.posing.pins)
    if args.video is not None:
        return export_headless(state, args)
    if args.headless:
        from .render.headless import screenshot

        state.playback.playing = False
        screenshot(state, args.size, args.screenshot, args.msaa)
        if args.trace:
            write_headless_trace(state, args.size, args.trace)
        return 0
    from .window import ViewerWindow

    start_autosave(state, args.files + args.joint_limits or default_files())
    try:
        window = ViewerWindow(state, args.size, args.trace, args.screenshot, args.msaa)
    except RuntimeError as error:  # no display or no OpenGL 3.3
        print(f"kinematics-viewer: {error}; try --headless --screenshot OUT.png", file=sys.stderr)
        return 1
    if args.msaa and window.renderer.samples < args.msaa:
        window.close()
        print(
            f"kinematics-viewer: error: {samples_error(args.msaa, window.renderer.samples)}",
            file=sys.stderr,
        )
        return 2
    return window.run()


def export_headless(state: ViewerState, args: argparse.Namespace) -> int:
    """``--headless --video``: check the export against the motion, then render and encode it."""
    from .export.job import run_export, settings_for, write_gltf_range

    state.playback.playing = False
    try:
        settings = settings_for(
            state, args.video, args.size, args.frames, args.fps, args.overlay, args.target_to
        )
    except (OSError, ValueError) as error:
        print(f"kinematics-viewer: error: {error}", file=sys.stderr)
        return 2
    if settings.format == "glb":
        print(write_gltf_range(state, settings))
        return 0
    try:
        count = run_export(state, settings, args.msaa)
    except OSError as error:
        print(f"kinematics-viewer: error: {error}", file=sys.stderr)
        return 1
    width, height = settings.size
    print(
        f"wrote {count} frames ({settings.first} to {settings.last}, {settings.fps:g} fps, "
        f"{width}x{height}) to {settings.path}"
    )
    if args.trace:
        write_headless_trace(state, args.size, args.trace)
    return 0


def offscreen_max_samples() -> int:
    """The most MSAA samples per pixel the offscreen (EGL) renderer supports."""
    from .render.headless import create_offscreen_context

    ctx = create_offscreen_context()
    try:
        return ctx.max_samples
    finally:
        ctx.release()


def check_samples(samples: int, most: int) -> None:
    """``ValueError`` when ``samples`` (``--msaa``) is more than the renderer's ``most``."""
    if samples > most:
        raise ValueError(samples_error(samples, most))


def samples_error(samples: int, most: int) -> str:
    """The message for ``--msaa samples`` on a renderer supporting at most ``most``."""
    counts = ", ".join(str(n) for n in MSAA_SAMPLES if n <= most)
    return f"--msaa {samples}: this renderer supports at most {most} samples per pixel ({counts})"
