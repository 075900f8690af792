"""Input sent faster than a hand: quick chords and quick typing are taken at once.

``xdotool key ctrl+z`` sends the four key events about 12 ms apart, as remote
desktops and macro tools do; typing with ``--delay 8`` sends a character
every 8 ms. Nothing else (no mouse movement) follows, so the window must take
it all from the events it has. Skips without Xvfb and xdotool.
"""

from __future__ import annotations

import shutil
import time

from test_viewer_drag import ASSETS, grab, latest, start_viewer
from xwindow import (
    PATIENCE,
    after_frames,
    chord,
    click,
    latest_when,
    launch_viewer,
    read_trace,
    xdotool,
)

QUICK = 5.0
"""Seconds within which quick input must have been taken (the viewer reacts in frames)."""


def taken(trace, condition, what: str) -> dict:
    """The first record since now that satisfies ``condition``, within :data:`QUICK` seconds."""
    seen = len(read_trace(trace))
    deadline = time.monotonic() + QUICK
    while time.monotonic() < deadline:
        for record in read_trace(trace)[seen:]:
            if condition(record):
                return record
        time.sleep(0.05)
    raise AssertionError(f"{what}: not taken within {QUICK} s without more input")


def test_quick_chords_undo_and_redo_every_time(display, tmp_path, viewer_process):
    process, trace, window = start_viewer(display, tmp_path, "--paused")
    viewer_process.append(process)
    x, y = grab(display, window, trace)
    xdotool(display, "mousemove", "--window", window, str(x - 40), str(y - 40))
    after_frames(trace, lambda r: r["targets"][0]["converged"], "the drag to be solved")
    xdotool(display, "mouseup", "1")
    after_frames(trace, lambda r: r["edit"]["undo"] == ["Move target lhand"], "the step")
    xdotool(display, "mousemove", "--window", window, "700", "700")  # off the panels
    for round_ in range(3):
        xdotool(display, "key", "ctrl+z")
        taken(trace, lambda r: r["edit"]["redo"] == ["Move target lhand"], f"undo {round_}")
        redo = "ctrl+shift+z" if round_ % 2 == 0 else "ctrl+y"
        xdotool(display, "key", redo)
        taken(trace, lambda r: r["edit"]["undo"] == ["Move target lhand"], f"{redo} {round_}")
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_quick_typing_into_the_path_field_is_taken_without_moving_the_mouse(
    display, tmp_path, viewer_process
):
    for name in ("skeleton.asf", "rest.amc", "wave.amc"):
        shutil.copy(ASSETS / name, tmp_path / name)
    trace = tmp_path / "trace.jsonl"
    files = [str(tmp_path / "skeleton.asf"), str(tmp_path / "rest.amc")]
    no_dialog = {"PATH": "/nonexistent"}  # no zenity or kdialog: the in-window browser
    process, window = launch_viewer(display, trace, ["--paused", *files], tmp_path, env=no_dialog)
    viewer_process.append(process)
    record = latest_when(trace, lambda r: "open_files" in r["widgets"], "the Files panel")
    click(display, window, record["widgets"]["open_files"])
    shown = after_frames(trace, lambda r: "browser_path" in r["widgets"], "the browser")
    click(display, window, shown["widgets"]["browser_path"])
    chord(display, "ctrl", "a")  # select the folder's path, to type over it
    typed = str(tmp_path / "wave.amc")
    assert len(typed) >= 43
    xdotool(display, "type", "--delay", "8", typed)
    xdotool(display, "key", "Return")
    opened = taken(trace, lambda r: r["motion"] == "wave.amc", "the typed path")
    assert opened["panels"]["browser"] is None
    assert latest(trace)["motion"] == "wave.amc"
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()
