"""Command line entry point ``kinematics-viewer``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from kinematics.cli_options import add_solver_options, solver_options

from .paths import default_files
from .scene import load_files
from .state import ViewerState

DEFAULT_SIZE = (1280, 720)


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``WIDTHxHEIGHT`` such as ``1280x720``."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, got {text!r}") from None
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return width, height


def parse_point(text: str) -> list[float]:
    """Parse ``X,Y,Z`` such as ``7.1,15.4,6.4``."""
    try:
        point = [float(v) for v in text.split(",")]
    except ValueError:
        point = []
    if len(point) != 3:
        raise argparse.ArgumentTypeError(f"a point is written X,Y,Z, got {text!r}")
    return point


def build_parser() -> argparse.ArgumentParser:
    """The command line interface."""
    parser = argparse.ArgumentParser(
        prog="kinematics-viewer",
        description=(
            "Play Acclaim ASF/AMC motion capture with forward kinematics and bend chains "
            "with inverse kinematics by dragging their targets."
        ),
    )
    parser.add_argument(
        "files",
        nargs="*",
        type=Path,
        help="a skeleton (.asf) and motions (.amc); default: the bundled skeleton and walk",
    )
    parser.add_argument("--headless", action="store_true", help="render offscreen and exit")
    parser.add_argument(
        "--screenshot", type=Path, help="PNG to write (--headless); F12 target otherwise"
    )
    parser.add_argument(
        "--frame", type=int, help="frame to show, the motion file's frame number (default: first)"
    )
    parser.add_argument("--size", type=parse_size, default=DEFAULT_SIZE, help="WIDTHxHEIGHT")
    parser.add_argument(
        "--msaa", type=int, help="MSAA samples (default: 4 on a GPU, 0 on a software renderer)"
    )
    parser.add_argument("--trace", type=Path, help="write one JSON line per rendered frame")
    ik = parser.add_argument_group("inverse kinematics")
    ik.add_argument(
        "--chain",
        action="append",
        default=[],
        metavar="BASE:EFFECTOR",
        help="start with an IK chain, its target on the effector (repeatable)",
    )
    ik.add_argument(
        "--target",
        type=parse_point,
        action="append",
        default=[],
        metavar="X,Y,Z",
        help="initial target of the n-th --chain, file length units (repeatable)",
    )
    add_solver_options(ik)
    ik.add_argument("--paused", action="store_true", help="start with playback paused")
    return parser


def add_chains(state: ViewerState, args: argparse.Namespace) -> None:
    """Set up the IK session from ``--chain``, ``--target`` and the solver options.

    Raises
    ------
    ValueError
        For a bad chain, more targets than chains or a parameter out of range.
    """
    if len(args.target) > len(args.chain):
        raise ValueError(f"{len(args.target)} --target for {len(args.chain)} --chain")
    state.ik.options = solver_options(args)
    for index, text in enumerate(args.chain):
        target = state.add_target(text)
        if index < len(args.target):
            target.position = np.array(args.target[index], dtype=float)


def initial_state(files: list[Path], frame: int | None = None) -> ViewerState:
    """A state with ``files`` (or the defaults) opened and frame ``frame`` shown.

    Raises
    ------
    kinematics.FormatError, OSError
        When the given files cannot be opened.
    """
    state = ViewerState()
    paths = files or default_files()
    if paths:
        state.open(load_files(paths, None), "opened " + ", ".join(p.name for p in paths))
        state.select(0)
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
    args = parser.parse_args(argv)
    if args.headless and args.screenshot is None:
        parser.error("--headless needs --screenshot OUT.png")
    try:
        state = initial_state(args.files, args.frame)
        add_chains(state, args)
    except (OSError, ValueError) as error:  # FormatError is a ValueError
        print(f"kinematics-viewer: {error}", file=sys.stderr)
        return 2
    state.playback.playing = state.playback.playing and not args.paused
    state.panels.right_open = bool(state.ik.targets)
    if args.headless:
        from .headless import screenshot

        state.playback.playing = False
        screenshot(state, args.size, args.screenshot, args.msaa)
        if args.trace:
            write_headless_trace(state, args.size, args.trace)
        return 0
    from .window import ViewerWindow

    try:
        window = ViewerWindow(state, args.size, args.trace, args.screenshot, args.msaa)
    except RuntimeError as error:  # no display or no OpenGL 3.3
        print(f"kinematics-viewer: {error}; try --headless --screenshot OUT.png", file=sys.stderr)
        return 1
    return window.run()
