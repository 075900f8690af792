"""Driving the real viewer window: a private Xvfb server, xdotool, the trace, screen images.

Used by the window tests (the ``display`` fixture in conftest.py starts the
server). Every external program used here (Xvfb, xdotool) is installed by
``.ci/run``; screen images are read with Pillow's X11 grab, so nothing else
is needed.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageGrab

REPO = Path(__file__).resolve().parents[2]
TITLE = "Kinematics viewer"
PATIENCE = 60.0  # seconds to wait for the viewer to react before failing (llvmpipe is slow)
SCRIPTS = Path(__file__).with_name("window_scripts.py")
LAST_ACTION = {"clock": 0.0}
"""When the last xdotool action started (the system's monotonic clock, as the trace's ``clock``)."""


def wait_for(condition, what: str):
    """Poll ``condition()`` until it returns something truthy; fail after PATIENCE."""
    deadline = time.monotonic() + PATIENCE
    while time.monotonic() < deadline:
        value = condition()
        if (
            value is not None
            and value is not False
            and (not hasattr(value, "__len__") or len(value))
        ):
            return value
        time.sleep(0.05)
    pytest.fail(f"timed out waiting for {what}")


@contextmanager
def xvfb(size: str = "1280x800x24"):
    """A private Xvfb server on a free display; yields its DISPLAY string (skips without one)."""
    if not shutil.which("Xvfb") or not shutil.which("xdotool"):
        pytest.skip("Xvfb and xdotool are needed for the window tests (.ci/run installs them)")
    free = [n for n in range(99, 600) if not Path(f"/tmp/.X{n}-lock").exists()]
    number = random.choice(free)
    server = subprocess.Popen(
        ["Xvfb", f":{number}", "-screen", "0", size, "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    socket = Path(f"/tmp/.X11-unix/X{number}")
    wait_for(lambda: socket.exists() or server.poll() is not None, "Xvfb to start")
    if server.poll() is not None:
        pytest.skip(f"Xvfb could not start on :{number}")
    try:
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def environment(display: str) -> dict:
    """The environment of a viewer process on ``display`` that imports this checkout."""
    return {**os.environ, "DISPLAY": display, "PYTHONPATH": str(REPO)}


def launch_viewer(
    display: str, trace: Path, args: list[str], cwd: Path, ready=None, env: dict | None = None
) -> tuple[subprocess.Popen, str]:
    """Start ``python -m viewer --trace TRACE ARGS`` on ``display``; the process and its window.

    Waits until ``ready(records)`` holds for the trace so far (by default: two
    frames drawn) and fails with the viewer's error output if it stopped.
    """
    ready = ready or (lambda records: len(records) >= 2)
    process = subprocess.Popen(
        [sys.executable, "-m", "viewer", "--trace", str(trace), *args],
        cwd=cwd,
        env={**environment(display), **(env or {})},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for(lambda: process.poll() is not None or ready(read_trace(trace)), "the viewer")
    assert process.poll() is None, process.stderr.read()
    return process, find_window(display)


def chord(display: str, *keys: str) -> None:
    """Hold the modifiers, press the last key, let go: as a hand does, not all in one instant."""
    *held, key = keys
    args = [word for name in held for word in ("keydown", name, "sleep", "0.2")]
    args += ["key", key, "sleep", "0.2"] + [word for name in held for word in ("keyup", name)]
    xdotool(display, *args)


def xdotool(display: str, *args: str) -> str:
    """Run ``xdotool ARGS`` on ``display``; its standard output, stripped.

    Remembers when it started, so that :func:`after_frames` looks only at the
    frames drawn since (the viewer may draw all it has to before this returns).
    """
    LAST_ACTION["clock"] = time.monotonic()
    result = subprocess.run(
        ["xdotool", *args],
        env={**os.environ, "DISPLAY": display},
        capture_output=True,
        text=True,
        timeout=PATIENCE,
    )
    return result.stdout.strip()


def find_window(display: str) -> str:
    """The id of the viewer's window, focused."""
    window = wait_for(lambda: xdotool(display, "search", "--name", TITLE), "the window").split()[0]
    xdotool(display, "windowfocus", "--sync", window)
    return window


def read_trace(path: Path) -> list[dict]:
    """The complete records of a ``--trace`` file so far."""
    if not path.exists():
        return []
    lines = path.read_text().splitlines()
    return [json.loads(line) for line in lines if line.endswith("}")]


def after_frames(path: Path, condition, what: str) -> dict:
    """The first record since the last xdotool action that satisfies ``condition``."""
    since = LAST_ACTION["clock"]

    def found():
        return next((r for r in read_trace(path) if r["clock"] >= since and condition(r)), None)

    return wait_for(found, what)


def latest_when(path: Path, condition, what: str) -> dict:
    """The latest record, once it satisfies ``condition`` (the viewer may be idle by then)."""

    def found():
        records = read_trace(path)
        return records[-1] if records and condition(records[-1]) else None

    return wait_for(found, what)


def click(display: str, window: str, rect: list[float]) -> None:
    """Move the mouse to the centre of ``rect`` ``[x, y, width, height]`` and click."""
    x, y = round(rect[0] + rect[2] / 2), round(rect[1] + rect[3] / 2)
    xdotool(display, "mousemove", "--window", window, str(x), str(y))
    xdotool(display, "click", "1")


def wait_idle(path: Path, quiet: float = 1.0) -> int:
    """Wait until the viewer draws nothing for ``quiet`` seconds; the trace's record count then."""
    deadline = time.monotonic() + PATIENCE
    count, since = len(read_trace(path)), time.monotonic()
    while time.monotonic() < deadline:
        time.sleep(0.05)
        now = len(read_trace(path))
        if now != count:
            count, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet:
            return count
    pytest.fail("the viewer kept drawing while nothing moved")


def image_when_complete(path: Path) -> np.ndarray | None:
    """The PNG at ``path`` as RGB, shape (H, W, 3), or None while it is still being written."""
    try:
        return np.asarray(Image.open(path).convert("RGB"))
    except (OSError, SyntaxError):
        return None


def screen_image(display: str) -> np.ndarray:
    """What the X server shows on ``display``, RGB, shape (H, W, 3)."""
    return np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"))


def run_script(display: str, name: str, *args, cwd: Path = REPO) -> list:
    """Run ``window_scripts.py NAME ARGS`` on ``display``; the JSON it prints last."""
    result = subprocess.run(
        [sys.executable, str(SCRIPTS), name, *map(str, args)],
        cwd=cwd,
        env=environment(display),
        capture_output=True,
        text=True,
        timeout=PATIENCE,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.splitlines()[-1])
