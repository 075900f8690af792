"""Command line entry point ``kinematics-viewer``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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


def build_parser() -> argparse.ArgumentParser:
    """The command line interface."""
    parser = argparse.ArgumentParser(
        prog="kinematics-viewer",
        description="Play Acclaim ASF/AMC motion capture with forward kinematics.",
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
    parser.add_argument("--frame", type=int, default=0, help="frame to show (0-based)")
    parser.add_argument("--size", type=parse_size, default=DEFAULT_SIZE, help="WIDTHxHEIGHT")
    parser.add_argument(
        "--msaa", type=int, help="MSAA samples (default: 4 on a GPU, 0 on a software renderer)"
    )
    parser.add_argument("--trace", type=Path, help="write one JSON line per rendered frame")
    return parser


def initial_state(files: list[Path], frame: int) -> ViewerState:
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
        state.playback.seek(frame, state.num_frames())
    else:
        state.report("no default assets found; open an ASF skeleton", error=True)
    return state


def main(argv: list[str] | None = None) -> int:
    """Run the viewer (or render one image with ``--headless``); return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.headless and args.screenshot is None:
        parser.error("--headless needs --screenshot OUT.png")
    try:
        state = initial_state(args.files, args.frame)
    except (OSError, ValueError) as error:  # FormatError is a ValueError
        print(f"kinematics-viewer: {error}", file=sys.stderr)
        return 2
    if args.headless:
        from .headless import screenshot

        state.playback.playing = False
        screenshot(state, args.size, args.screenshot, args.msaa)
        return 0
    from .window import ViewerWindow

    try:
        window = ViewerWindow(state, args.size, args.trace, args.screenshot, args.msaa)
    except RuntimeError as error:  # no display or no OpenGL 3.3
        print(f"kinematics-viewer: {error}; try --headless --screenshot OUT.png", file=sys.stderr)
        return 1
    return window.run()
