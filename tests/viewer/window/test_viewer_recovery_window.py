"""Crash recovery in the real window under Xvfb: edit, kill -9, start again, recover or discard.

The viewers run with ``XDG_STATE_HOME`` in ``tmp_path``; every check reads
the per-frame trace (the ``prompt``, ``edit`` and ``targets`` records, widget
rectangles) and the autosave folder. Skips without Xvfb and xdotool.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from test_viewer_drag import ASSETS, CHAIN, SIZE, grab, latest, settled, steady_widget
from test_viewer_posing_window import PIN_RGB, screenshot, share
from xwindow import PATIENCE, after_frames, click, launch_viewer, wait_for, xdotool

AUTOSAVE_PATIENCE = 10.0
"""Seconds an edit may take to reach the autosave (2 s at most, and llvmpipe is slow)."""


def launch(display: str, folder: Path, run: str, ready=settled):
    """Start the viewer, paused with the chain, on ``folder``'s copies of the bundled files
    (F12 saves ``folder/RUN.png``)."""
    trace = folder / f"{run}.trace.jsonl"
    command = ["--paused", "--size", f"{SIZE[0]}x{SIZE[1]}", "--chain", CHAIN]
    command += ["--screenshot", str(folder / f"{run}.png")]
    command += [str(folder / "skeleton.asf"), str(folder / "walk.amc")]
    env = {"XDG_STATE_HOME": str(folder / "state")}
    process, window = launch_viewer(display, trace, command, folder, ready, env)
    return process, trace, window


def copies(tmp_path: Path) -> None:
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(ASSETS / name, tmp_path / name)


def autosave_with(tmp_path: Path, holds, what: str) -> Path:
    """The autosave's manifest once ``holds(manifest)`` (fails after a few seconds)."""

    def kept():
        for manifest in (tmp_path / "state" / "kinematics-viewer").glob("*/autosave.json"):
            try:
                if holds(json.loads(manifest.read_text())):
                    return manifest
            except (OSError, ValueError):
                continue
        return None

    deadline = time.monotonic() + AUTOSAVE_PATIENCE
    while time.monotonic() < deadline:
        if found := kept():
            return found
        time.sleep(0.1)
    pytest.fail(f"no autosave of {what} within {AUTOSAVE_PATIENCE} s")


def autosave_with_key(tmp_path: Path) -> Path:
    """The autosave's manifest once it holds the edited walk."""
    return autosave_with(
        tmp_path, lambda kept: kept["motions"] and kept["motions"][0].get("file"), "the key"
    )


def prompted(records: list[dict]) -> bool:
    return len(records) >= 2 and bool(records[-1]["prompt"])


def test_killed_viewer_offers_its_edits_back_and_recover_restores_them(
    display, tmp_path, viewer_process
):
    copies(tmp_path)
    process, trace, window = launch(display, tmp_path, "first")
    viewer_process.append(process)
    x, y = grab(display, window, trace)
    xdotool(display, "mousemove", "--window", window, str(x - 40), str(y - 60))
    after_frames(trace, lambda r: r["targets"][0]["converged"], "the drag to be solved")
    xdotool(display, "mouseup", "1")
    after_frames(trace, lambda r: not r["dragging"], "the drag to end")
    click(display, window, steady_widget(trace, "key_pose"))
    keyed = after_frames(trace, lambda r: r["edit"]["keys"] == [1], "a key at frame 1")
    assert keyed["edit"]["undo"] == ["Move target lhand", "Key frame 1"]
    manifest = autosave_with_key(tmp_path)
    process.kill()
    process.wait(timeout=PATIENCE)
    assert manifest.is_file(), "a killed viewer leaves its autosave"

    again, trace, window = launch(display, tmp_path, "second", prompted)
    viewer_process.append(again)
    offered = latest(trace)
    assert "walk.amc: 1 key" in offered["prompt"] and f"{CHAIN} (character)" in offered["prompt"]
    assert offered["edit"]["keys"] == [] and offered["unsaved"] == []
    click(display, window, steady_widget(trace, "recover"))
    back = after_frames(trace, lambda r: r["prompt"] is None, "the prompt answered")
    assert back["edit"]["keys"] == [1] and back["unsaved"] == ["walk.amc"]
    assert back["edit"]["undo"] == [], "the undo history starts from the recovered edits"
    assert [t["chain"] for t in back["targets"]] == [CHAIN]
    np.testing.assert_allclose(
        back["targets"][0]["target"], keyed["targets"][0]["target"], atol=2e-5
    )

    xdotool(display, "key", "Escape")
    after_frames(trace, lambda r: r["prompt"] == "quit", "the unsaved-changes prompt")
    click(display, window, steady_widget(trace, "prompt_discard"))
    assert again.wait(timeout=PATIENCE) == 0, again.stderr.read()
    assert not manifest.parent.exists(), "a clean quit leaves no autosave"


def test_discard_removes_the_autosave(display, tmp_path, viewer_process):
    copies(tmp_path)
    process, trace, window = launch(display, tmp_path, "first")
    viewer_process.append(process)
    click(display, window, steady_widget(trace, "key_pose"))
    after_frames(trace, lambda r: r["edit"]["keys"] == [1], "a key at frame 1")
    manifest = autosave_with_key(tmp_path)
    process.kill()
    process.wait(timeout=PATIENCE)

    again, trace, window = launch(display, tmp_path, "second", prompted)
    viewer_process.append(again)
    click(display, window, steady_widget(trace, "discard_recovery"))
    gone = after_frames(trace, lambda r: r["prompt"] is None, "the prompt answered")
    assert gone["edit"]["keys"] == [] and gone["unsaved"] == []
    wait_for(lambda: not manifest.parent.exists(), "the autosave to be removed")
    xdotool(display, "key", "Escape")
    assert again.wait(timeout=PATIENCE) == 0, again.stderr.read()
    assert not manifest.parent.exists()


def test_a_killed_viewer_gives_its_pins_back(display, tmp_path, viewer_process):
    copies(tmp_path)
    process, trace, window = launch(display, tmp_path, "first")
    viewer_process.append(process)
    head = latest(trace)["posing"]["joints_screen"]["head"]
    xdotool(display, "mousemove", "--window", window, *(str(round(v)) for v in head))
    after_frames(trace, lambda r: r["posing"]["hovered"] == "head", "the head hovered")
    xdotool(display, "key", "p")
    pinned = after_frames(trace, lambda r: len(r["posing"]["pins"]) == 1, "the head pinned")
    manifest = autosave_with(tmp_path, lambda kept: kept.get("pins"), "the pin")
    assert [pin["bone"] for pin in json.loads(manifest.read_text())["pins"]] == ["head"]
    process.kill()
    process.wait(timeout=PATIENCE)

    again, trace, window = launch(display, tmp_path, "second", prompted)
    viewer_process.append(again)
    offered = latest(trace)
    assert "pins: head" in offered["prompt"] and offered["posing"]["pins"] == []
    click(display, window, steady_widget(trace, "recover"))
    back = after_frames(trace, lambda r: r["prompt"] is None, "the prompt answered")
    assert [pin["bone"] for pin in back["posing"]["pins"]] == ["head"]
    assert back["posing"]["pins"][0]["position"] == pinned["posing"]["pins"][0]["position"]
    assert back["edit"]["undo"] == [] and back["unsaved"] == []
    xdotool(display, "mousemove", "--window", window, "5", "5")  # the cursor's ring off it
    image = screenshot(display, trace, tmp_path / "second.png")
    assert share(image, back["posing"]["pins"][0]["screen"], PIN_RGB) > 0.5, "its square drawn"
    xdotool(display, "key", "Escape")
    assert again.wait(timeout=PATIENCE) == 0, again.stderr.read()
    assert not manifest.parent.exists(), "a clean quit leaves no autosave"
