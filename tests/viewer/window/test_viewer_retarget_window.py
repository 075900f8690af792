""" "Retarget onto..." in the real window under Xvfb: the skeleton chosen in the in-window file
browser (no native dialog on the PATH), the result drawn beside the character, undone with Ctrl+Z.

Every check reads the per-frame trace, and the screen for the figure drawn. Skips without Xvfb
and xdotool.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from rigs import mixamo_rig
from xwindow import (
    PATIENCE,
    after_frames,
    chord,
    click,
    latest_when,
    launch_viewer,
    screen_image,
    wait_idle,
    xdotool,
)

ASSETS = Path(__file__).resolve().parents[3] / "assets"


def bones_box(image: np.ndarray, left: int) -> tuple[int, int]:
    """Width and height in pixels of the bones' orange right of ``left`` (the side panel)."""
    view = image[:, left:].astype(int)
    orange = (view[..., 0] > 150) & (view[..., 0] - view[..., 2] > 80)
    rows, columns = np.flatnonzero(orange.any(axis=1)), np.flatnonzero(orange.any(axis=0))
    assert len(rows) and len(columns), "bones drawn"
    return columns[-1] - columns[0], rows[-1] - rows[0]


def test_retarget_onto_a_rig_picked_in_the_browser_shows_it_beside(
    display, tmp_path, viewer_process
):
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(ASSETS / name, tmp_path / name)
    rig = mixamo_rig(tmp_path)
    trace = tmp_path / "trace.jsonl"
    command = [
        "--paused",
        "--size",
        "1280x800",
        str(tmp_path / "skeleton.asf"),
        str(tmp_path / "walk.amc"),
    ]
    no_dialog = {"PATH": "/nonexistent"}  # no zenity or kdialog: the in-window browser
    process, window = launch_viewer(display, trace, command, tmp_path, env=no_dialog)
    viewer_process.append(process)
    record = latest_when(trace, lambda r: "retarget" in r["widgets"], "the Files panel")
    assert record["beside"] == []
    panel = record["widgets"]["left_title"]
    left = round(panel[0] + panel[2]) + 5
    wait_idle(trace)
    alone = bones_box(screen_image(display), left)

    click(display, window, record["widgets"]["retarget"])
    shown = after_frames(trace, lambda r: "browser_path" in r["widgets"], "the browser")
    assert shown["panels"]["browser"] is not None
    click(display, window, shown["widgets"]["browser_path"])
    chord(display, "ctrl", "a")  # the folder's path selected, to type over it
    xdotool(display, "type", "--delay", "8", str(rig))
    xdotool(display, "key", "Return")
    done = after_frames(trace, lambda r: r["beside"], "the retarget")
    assert done["beside"] == ["walk.amc on mixamo.bvh"] and done["panels"]["browser"] is None
    assert done["messages"]["files"] == "retargeted walk.amc onto mixamo.bvh, shown beside it"
    assert done["edit"]["undo"][-1] == "Retarget onto mixamo.bvh"
    assert done["motion"] == "walk.amc" and done["frame"] == record["frame"], "the motion stays"

    wait_idle(trace)
    width, height = bones_box(screen_image(display), left)
    assert width / height > 1.5 * alone[0] / alone[1], "two figures side by side"

    xdotool(display, "mousemove", "--window", window, "900", "700")  # off the panels
    xdotool(display, "key", "ctrl+z")
    undone = after_frames(trace, lambda r: not r["beside"], "the undo")
    assert undone["edit"]["redo"] == ["Retarget onto mixamo.bvh"]
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_retarget_onto_a_motion_file_says_why_not(display, tmp_path, viewer_process):
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(ASSETS / name, tmp_path / name)
    trace = tmp_path / "trace.jsonl"
    command = ["--paused", str(tmp_path / "skeleton.asf"), str(tmp_path / "walk.amc")]
    process, window = launch_viewer(display, trace, command, tmp_path, env={"PATH": "/nonexistent"})
    viewer_process.append(process)
    record = latest_when(trace, lambda r: "retarget" in r["widgets"], "the Files panel")
    click(display, window, record["widgets"]["retarget"])
    shown = after_frames(trace, lambda r: "browser_entry:walk.amc" in r["widgets"], "the browser")
    click(display, window, shown["widgets"]["browser_entry:walk.amc"])
    picked = after_frames(trace, lambda r: "browser_open" in r["widgets"], "the Open button")
    click(display, window, picked["widgets"]["browser_open"])
    said = after_frames(
        trace, lambda r: "AMC holds a motion" in r["messages"].get("files", ""), "why"
    )
    assert said["beside"] == [] and said["edit"]["undo"] == []
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()
