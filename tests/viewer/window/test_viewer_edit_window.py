"""Editing in the real window under Xvfb with xdotool: drag, key, scrub, undo, redo, save, reopen.

Checked in the per-frame trace (its ``edit`` record and widget rectangles).
Skips without Xvfb and xdotool.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from test_viewer_drag import ASSETS, CHAIN, SIZE, grab, latest, settled, steady_widget
from xwindow import (
    PATIENCE,
    after_frames,
    chord,
    click,
    latest_when,
    launch_viewer,
    wait_idle,
    xdotool,
)

from kinematics import read_amc, read_asf
from kinematics.edit.sidecar import sidecar_path


def launch(
    display: str, folder: Path, motion: str, *args: str
) -> tuple[subprocess.Popen, Path, str]:
    """Start the viewer, paused with the chain, on ``folder``'s skeleton and ``motion``."""
    trace = folder / f"{motion}.trace.jsonl"
    command = ["--paused", "--size", f"{SIZE[0]}x{SIZE[1]}", "--chain", CHAIN, *args]
    command += [str(folder / "skeleton.asf"), str(folder / motion)]
    process, window = launch_viewer(display, trace, command, folder, settled)
    return process, trace, window


@pytest.fixture
def processes():
    """Kills the viewers a test started if they are still running at the end."""
    started: list[subprocess.Popen] = []
    yield started
    for process in started:
        if process.poll() is not None and process.returncode:
            print(process.stderr.read()[-3000:])
        if process.poll() is None:
            process.kill()
            process.wait()


def inside(rect: list[float], size: tuple[int, int]) -> bool:
    x, y, width, height = rect
    return x >= 0 and y >= 0 and x + width <= size[0] and y + height <= size[1]


def test_drag_key_scrub_undo_redo_save_and_reopen(display, tmp_path, processes):
    for name in ("skeleton.asf", "walk.amc"):  # saves go next to the motion
        shutil.copy(ASSETS / name, tmp_path / name)
    frames = read_amc(tmp_path / "walk.amc", read_asf(tmp_path / "skeleton.asf")).num_frames
    process, trace, window = launch(display, tmp_path, "walk.amc")
    processes.append(process)
    x, y = grab(display, window, trace)
    xdotool(display, "mousemove", "--window", window, str(x - 40), str(y - 60))
    after_frames(trace, lambda r: r["targets"][0]["converged"], "the drag to be solved")
    xdotool(display, "mouseup", "1")
    after_frames(trace, lambda r: not r["dragging"], "the drag to end")

    key_button = steady_widget(trace, "key_pose")
    assert inside(key_button, (1280, 800)) and inside(
        latest(trace)["widgets"]["timeline"], (1280, 800)
    )
    click(display, window, key_button)
    keyed = after_frames(trace, lambda r: r["edit"]["keys"] == [1], "a key at frame 1")
    assert keyed["edit"]["undo"] == ["Move target lhand", "Key frame 1"]
    assert keyed["unsaved"] == ["walk.amc"]

    left, top, width, height = latest(trace)["widgets"]["timeline_ruler"]
    row = str(round(top + height / 2))
    xdotool(display, "mousemove", "--window", window, str(round(left + width / 2)), row)
    xdotool(display, "mousedown", "1")
    xdotool(display, "mousemove", "--window", window, str(round(left + width)), row)
    scrubbed = after_frames(trace, lambda r: r["frame"] >= 0.9 * frames, "scrub to the end")
    xdotool(display, "mouseup", "1")
    assert scrubbed["edit"]["keys"] == [1]

    xdotool(display, "mousemove", "--window", window, "700", "700")  # off the panels
    chord(display, "ctrl", "z")
    undone = after_frames(trace, lambda r: r["edit"]["keys"] == [], "the key undone")
    assert undone["edit"]["redo"] == ["Key frame 1"]
    chord(display, "ctrl", "y")
    redone = after_frames(trace, lambda r: r["edit"]["keys"] == [1], "the key redone")
    assert redone["edit"]["undo"] == ["Move target lhand", "Key frame 1"]

    click(display, window, steady_widget(trace, "detect_contacts"))
    after_frames(trace, lambda r: r["edit"]["contacts"], "contacts detected")
    click(display, window, steady_widget(trace, "lock_feet"))
    locked = after_frames(trace, lambda r: r["edit"]["locks"], "the feet locked")
    assert locked["edit"]["undo"][-2:] == ["Key frame 1", "Lock feet"]
    assert locked["edit"]["busy"] is None

    header = steady_widget(trace, "curves_header")
    while not inside(header, (1280, 800)):  # below the side panel's fold: scroll it
        xdotool(display, "mousemove", "--window", window, "100", "400")
        xdotool(display, "click", "5")
        header = steady_widget(trace, "curves_header")
    click(display, window, header)
    after_frames(trace, lambda r: "curve_bone" in r["widgets"], "the Curves section open")
    for _ in range(10):  # scroll the side panel until the plot is in view
        plot = latest(trace)["widgets"].get("curves")
        if plot and inside(plot, (1280, 800)):
            break
        xdotool(display, "mousemove", "--window", window, "100", "400")
        xdotool(display, "click", "5")
        wait_idle(trace)
    assert plot and inside(plot, (1280, 800)) and plot[2] > 100

    click(display, window, steady_widget(trace, "save"))
    latest_when(trace, lambda r: r["unsaved"] == [], "the save")
    saved = tmp_path / "walk-ik.amc"
    assert saved.is_file() and sidecar_path(saved).is_file()
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()

    again, trace, window = launch(display, tmp_path, saved.name)
    processes.append(again)
    reopened = latest(trace)
    assert reopened["motion"] == "walk-ik.amc" and reopened["edit"]["keys"] == [1]
    assert reopened["edit"]["locks"] == locked["edit"]["locks"]
    xdotool(display, "key", "Escape")
    assert again.wait(timeout=PATIENCE) == 0, again.stderr.read()


def test_a_target_drag_is_undone_and_redone_with_the_keys(display, tmp_path, processes):
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(ASSETS / name, tmp_path / name)
    shot = tmp_path / "edit.png"
    process, trace, window = launch(display, tmp_path, "walk.amc", "--screenshot", str(shot))
    processes.append(process)
    start = latest(trace)["targets"][0]
    x, y = grab(display, window, trace)
    for step in range(1, 4):  # several moves, one step
        xdotool(display, "mousemove", "--window", window, str(x - 15 * step), str(y - 20 * step))
        after_frames(trace, lambda r: r["dragging"], f"the drag to go on, move {step}")
    after_frames(trace, lambda r: r["targets"][0]["converged"], "the drag to be solved")
    xdotool(display, "mouseup", "1")
    released = after_frames(trace, lambda r: not r["dragging"], "the drag to end")
    moved = released["targets"][0]
    assert moved["target"] != start["target"]
    assert released["edit"]["undo"] == ["Move target lhand"] and released["edit"]["redo"] == []

    xdotool(display, "mousemove", "--window", window, "700", "700")  # off the panels
    chord(display, "ctrl", "z")
    undone = after_frames(
        trace, lambda r: r["targets"][0]["target"] == start["target"], "the target back"
    )
    assert undone["edit"]["undo"] == [] and undone["edit"]["redo"] == ["Move target lhand"]
    back = latest_when(trace, lambda r: r["targets"][0]["converged"] is not None, "solved")
    assert back["targets"][0]["angles"] == start["angles"], "the posture from before the drag"

    chord(display, "ctrl", "y")
    redone = after_frames(
        trace, lambda r: r["targets"][0]["target"] == moved["target"], "the target moved again"
    )
    assert redone["edit"]["undo"] == ["Move target lhand"] and redone["edit"]["redo"] == []
    chord(display, "ctrl", "shift", "z")  # the other redo chord: nothing left to redo
    latest_when(trace, lambda r: "nothing to redo" in str(r["messages"]), "nothing to redo")

    click(display, window, steady_widget(trace, "add_preset"))
    added = after_frames(trace, lambda r: len(r["targets"]) == 2, "a second chain")
    chain = added["targets"][1]["chain"]
    assert added["edit"]["undo"] == ["Move target lhand", f"Add chain {chain}"]
    click(display, window, steady_widget(trace, "key_pose"))
    after_frames(trace, lambda r: r["edit"]["keys"] == [1], "a key at frame 1")
    xdotool(display, "key", "F12")  # the Edit section with its steps, looked at by eye
    latest_when(trace, lambda r: "saved" in r["message"], "the screenshot")
    assert shot.is_file()
    xdotool(display, "mousemove", "--window", window, "700", "700")
    chord(display, "ctrl", "z")
    after_frames(trace, lambda r: r["edit"]["keys"] == [], "the key undone")
    chord(display, "ctrl", "z")
    removed = after_frames(trace, lambda r: len(r["targets"]) == 1, "the chain taken out")
    assert removed["edit"]["redo"] == ["Key frame 1", f"Add chain {chain}"]
    assert removed["targets"][0]["target"] == moved["target"]
    assert removed["unsaved"] == [], "the key undone: the motion is as it was opened"

    click(display, window, steady_widget(trace, "history_2"))  # "(undone) Key frame 1"
    again = after_frames(trace, lambda r: r["edit"]["keys"] == [1], "redone up to the key")
    assert again["edit"]["redo"] == [] and len(again["targets"]) == 2
    click(display, window, steady_widget(trace, "history_0"))  # "Move target lhand"
    back = after_frames(trace, lambda r: len(r["targets"]) == 1, "undone down to the move")
    assert back["edit"]["undo"] == ["Move target lhand"] and back["edit"]["keys"] == []
    assert back["unsaved"] == []

    # The menu bar's Edit menu: its Undo names the step and does it, then Redo.
    for item, expected in (("menu_undo", []), ("menu_redo", ["Move target lhand"])):
        click(display, window, steady_widget(trace, "menu_edit"))
        latest_when(trace, lambda r, item=item: item in r["widgets"], "the Edit menu open")
        click(display, window, steady_widget(trace, item))
        done = after_frames(
            trace, lambda r, expected=expected: r["edit"]["undo"] == expected, f"{item} done"
        )
        assert (
            "menu_undo"
            not in latest_when(trace, lambda r: "menu_undo" not in r["widgets"], "the menu closed")[
                "widgets"
            ]
        )
        assert done["targets"][0]["target"] == (start if not expected else moved)["target"]
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()
