"""What a new user meets in the first hour: layout at any size, opening files without a native
dialog, one frame convention, targets that follow the character, messages where they belong,
the keys window, a strict trace. Unit checks first, then the real window under Xvfb."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from xwindow import (
    after_frames,
    click,
    environment,
    latest_when,
    launch_viewer,
    read_trace,
    wait_idle,
    xdotool,
)

from viewer.app import main
from viewer.edit.commands import add_target, switch_scene
from viewer.model.file_browser import FileBrowser
from viewer.model.layout import MIN_WINDOW, dock
from viewer.model.presets import default_custom_chain
from viewer.model.scene import load_files
from viewer.model.state import Playback, ViewerState
from viewer.trace import TraceWriter, finite

ASSETS = Path(__file__).resolve().parents[3] / "assets"


# -- layout, without a window -------------------------------------------------


@pytest.mark.parametrize("size", [MIN_WINDOW, (900, 560), (1280, 720), (2560, 1440)])
def test_docked_panels_stay_inside_the_window_and_leave_room(size):
    for scale in (1.0, 1.25):
        left = dock("left", size, True, 30, scale)
        right = dock("right", size, True, 30, scale)
        assert left.x == 0 and right.x + right.width == pytest.approx(size[0])
        assert left.height == size[1] and right.height == size[1]
        assert left.width + right.width < size[0], "the 3D view keeps a part of the window"
        closed = dock("right", size, False, 30, scale)
        assert closed.height == 30 and closed.x + closed.width == pytest.approx(size[0])


# -- the file browser ---------------------------------------------------------


def test_file_browser_lists_filters_navigates_and_picks(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / ".hidden").mkdir()
    for name in ("b.amc", "a.ASF", "notes.txt"):
        (tmp_path / name).write_text("x")
    browser = FileBrowser(tmp_path)
    assert browser.entries() == (["sub"], ["a.ASF", "b.amc"])
    browser.filter = "All files"
    assert browser.entries()[1] == ["a.ASF", "b.amc", "notes.txt"]
    browser.pick("b.amc")
    browser.pick("a.ASF", add=True)
    assert browser.chosen() == [tmp_path / "a.ASF", tmp_path / "b.amc"], "skeleton first"
    assert browser.go("sub") and browser.folder == (tmp_path / "sub").resolve()
    assert browser.selected == [] and browser.recent[:2] == [browser.folder, tmp_path]
    browser.up()
    assert browser.folder == tmp_path.resolve()
    assert not browser.go(tmp_path / "missing") and "not a folder" in browser.error
    browser.path_text = str(tmp_path / "b.amc")
    assert browser.submit_path() == [tmp_path / "b.amc"]
    browser.path_text = "sub"
    assert browser.submit_path() == [] and browser.folder.name == "sub"


# -- playback, chains, messages, trace ---------------------------------------


def test_play_at_the_last_frame_without_loop_starts_again():
    playback = Playback(playing=False, loop=False)
    playback.seek(99, 100)
    playback.toggle(100)
    assert playback.playing and playback.frame == 0
    playback.toggle(100)
    assert not playback.playing and playback.frame == 0


def test_custom_chains_offer_only_bones_below_the_base(assets):
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf"], None), "opened")
    skeleton = state.scene.skeleton
    names = skeleton.bone_names
    base, effector = default_custom_chain(skeleton)
    assert (names[base], names[effector]) == ("lhumerus", "lhand")
    for bone in skeleton.chain_bases:
        below = skeleton.descendants(bone)
        assert below and bone not in below
        assert all(bone in skeleton.ancestors(other) for other in below)
    leaves = [b for b in range(skeleton.num_bones) if not skeleton.children(b)]
    assert not set(leaves) & set(skeleton.chain_bases), "a leaf cannot start a chain"


def test_messages_stay_at_their_place_until_resolved(assets):
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "rest.amc"], None), "opened")
    state.report("IK switched off: target must be finite", error=True, place="ik")
    state.report("added chain lhumerus:lhand", place="chains")
    assert state.messages["ik"].error and state.message == "added chain lhumerus:lhand"
    assert state.messages["files"].text == "opened"
    state.resolve("ik")
    state.resolve("chains")  # not an error: stays
    assert "ik" not in state.messages and "chains" in state.messages


def test_the_convergence_record_follows_a_new_chain(assets):
    from viewer.render.frame import update_ik

    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "rest.amc"], None), "opened")
    state.playback.playing = False
    target = add_target(state, "lhumerus:lhand")
    target.position = target.position + [0.3, 0.3, 0.0]
    update_ik(state)
    assert state.ik.last_chains == ("lhumerus:lhand",) and state.ik.last.iterations > 0
    add_target(state, "rhumerus:rhand")
    update_ik(state)
    assert state.ik.last_chains == ("lhumerus:lhand", "rhumerus:rhand")
    assert state.ik.last.effectors.shape == (2, 3)


def test_trace_is_strict_json(tmp_path):
    path = tmp_path / "trace.jsonl"
    writer = TraceWriter(path)
    writer.write({"fps": math.inf, "error": float("nan"), "nested": [1.5, {"x": -math.inf}]})
    writer.close()
    record = json.loads(path.read_text(), parse_constant=lambda name: pytest.fail(name))
    assert record == {"fps": None, "error": None, "nested": [1.5, {"x": None}]}
    assert finite((1.0, 2)) == [1.0, 2]


def test_headless_frame_numbers_and_trace(tmp_path):
    shot, trace = tmp_path / "shot.png", tmp_path / "trace.jsonl"
    files = [str(ASSETS / "skeleton.asf"), str(ASSETS / "walk.amc")]
    args = ["--headless", "--screenshot", str(shot), "--size", "320x240", "--trace", str(trace)]
    assert main([*args, "--frame", "360", "--chain", "lclavicle:lhand", *files]) == 0
    (record,) = read_trace(trace)
    assert record["frame"] == 360 and record["fps"] == 0.0 and record["rendered"] == 1
    assert record["targets"][0]["reference"] == "character"
    for frame in ("0", "361"):
        assert main([*args, "--frame", frame, *files]) == 2


def test_frame_out_of_range_is_one_line_and_exit_2(tmp_path):
    out = tmp_path / "x.png"
    command = [sys.executable, "-m", "viewer", "--headless", "--screenshot", str(out)]
    result = subprocess.run(
        [*command, "--frame", "0", str(ASSETS / "skeleton.asf"), str(ASSETS / "rest.amc")],
        capture_output=True,
        text=True,
        env=environment(":0"),
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == "kinematics-viewer: --frame 0 is not in rest.amc (frames 1-1)"


# -- the real window ----------------------------------------------------------


@pytest.fixture
def session(display, tmp_path):
    """Start the viewer on copies of the bundled files; yields a function that starts it."""
    started = []

    def start(*args: str, size=(1280, 800), env_extra=None, motion="walk.amc"):
        for name in ("skeleton.asf", motion, "wave.amc"):
            shutil.copy(ASSETS / name, tmp_path / name)
        trace = tmp_path / f"trace{len(started)}.jsonl"
        command = ["--screenshot", str(tmp_path / f"shot{len(started)}.png")]
        command += ["--size", f"{size[0]}x{size[1]}", *args]
        command += [str(tmp_path / "skeleton.asf"), str(tmp_path / motion)]
        process, window = launch_viewer(display, trace, command, tmp_path, env=env_extra)
        started.append(process)
        return process, trace, window

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
            process.wait()


def inside(rect: list[float], size: tuple[int, int]) -> bool:
    x, y, width, height = rect
    return x >= 0 and y >= 0 and x + width <= size[0] + 0.5 and y + height <= size[1] + 0.5


@pytest.mark.parametrize("size", [(900, 560), MIN_WINDOW])
def test_panels_fit_small_windows_and_a_click_on_a_title_closes_and_opens(session, display, size):
    process, trace, window = session("--chain", "lhumerus:lhand", "--paused", size=size)
    record = latest_when(trace, lambda r: "right_title" in r["widgets"], "the panels")
    for name in ("left_title", "right_title", "open_files", "enabled", "add_preset"):
        assert inside(record["widgets"][name], size), (name, record["widgets"][name])
    assert record["panels"]["right_open"] and record["camera"]["center_shift"] != 0
    click(display, window, record["widgets"]["right_title"])
    closed = after_frames(trace, lambda r: not r["panels"]["right_open"], "the IK panel to close")
    assert "enabled" not in closed["widgets"]
    click(display, window, closed["widgets"]["right_title"])
    after_frames(
        trace, lambda r: r["panels"]["right_open"] and "enabled" in r["widgets"], "reopening"
    )
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0


def test_panels_reflow_when_the_window_is_resized(session, display):
    process, trace, window = session("--chain", "lhumerus:lhand", "--paused")
    before = latest_when(trace, lambda r: "right_title" in r["widgets"], "the panels")["widgets"]
    xdotool(display, "windowsize", window, "820", "520")
    after = after_frames(
        trace,
        lambda r: r["widgets"].get("right_title", [0])[0] < before["right_title"][0],
        "reflow",
    )["widgets"]
    x, _, width, _ = after["right_title"]
    assert 800 < x + width <= 820 and inside(after["left_title"], (820, 520))
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0


def test_keys_window_lists_the_shortcuts(session, display, tmp_path):
    process, trace, window = session("--paused")
    xdotool(display, "key", "F1")
    shown = latest_when(trace, lambda r: r["panels"]["help_open"], "the keys window")
    assert inside(shown["widgets"]["help_window"], (1280, 800))
    xdotool(display, "key", "F12")
    path = Path(
        after_frames(trace, lambda r: r["messages"].get("view", "").startswith("saved"), "F12")[
            "messages"
        ]["view"][len("saved ") :]
    )
    assert path.parent == tmp_path, "screenshots go next to the opened motion"
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    x, y, width, height = (round(v) for v in shown["widgets"]["help_window"])
    box = image[y + 30 : y + height - 5, x + 5 : x + width - 5]
    assert box.mean() < 80 and (box.max(axis=2) > 180).mean() > 0.02, "a dark window with text"
    xdotool(display, "key", "F1")
    after_frames(trace, lambda r: not r["panels"]["help_open"], "F1 to close it")
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0


def test_open_files_without_a_native_dialog_uses_the_in_window_browser(session, display):
    process, trace, window = session("--paused", env_extra={"PATH": "/nonexistent"})
    record = latest_when(trace, lambda r: "open_files" in r["widgets"], "the Files panel")
    click(display, window, record["widgets"]["open_files"])
    shown = after_frames(trace, lambda r: "browser_entry:wave.amc" in r["widgets"], "the browser")
    assert shown["panels"]["browser"] is not None
    click(display, window, shown["widgets"]["browser_entry:wave.amc"])
    picked = after_frames(trace, lambda r: "browser_open" in r["widgets"], "the Open button")
    click(display, window, picked["widgets"]["browser_open"])
    opened = after_frames(trace, lambda r: r["motion"] == "wave.amc", "wave.amc to open")
    assert opened["panels"]["browser"] is None and not opened["messages"]["files"].startswith("no")
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0


def test_space_at_the_end_restarts_and_save_before_bake_says_so(session, display):
    process, trace, window = session("--chain", "lhumerus:lhand", "--paused")
    record = latest_when(
        trace, lambda r: "loop" in r["widgets"] and "save" in r["widgets"], "panels"
    )
    click(display, window, record["widgets"]["loop"])
    after_frames(trace, lambda r: not r["loop"], "Loop off")
    xdotool(display, "mousemove", "--window", window, "640", "700")
    xdotool(display, "key", "End")
    end = after_frames(trace, lambda r: r["frame"] == 360, "End")
    assert not end["playing"]
    xdotool(display, "key", "space")
    again = after_frames(trace, lambda r: r["playing"], "Space to play")
    assert again["frame"] < 100, "played from the first frame again"
    xdotool(display, "key", "space")
    click(display, window, again["widgets"]["save"])
    said = after_frames(trace, lambda r: "bake" in r["messages"], "the save message")
    assert "nothing to save" in said["messages"]["bake"] and said["unsaved"] == []
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0


def test_custom_chain_adds_the_default_pair_and_the_reference_switches(session, display):
    process, trace, window = session("--paused")
    record = latest_when(trace, lambda r: "right_title" in r["widgets"], "the panels")
    click(display, window, record["widgets"]["right_title"])
    shown = after_frames(trace, lambda r: "add_custom" in r["widgets"], "the IK panel")
    click(display, window, shown["widgets"]["add_custom"])
    added = after_frames(trace, lambda r: r["targets"], "the custom chain")
    assert added["targets"][0]["chain"] == "lhumerus:lhand"
    assert added["targets"][0]["reference"] == "character"
    assert added["messages"]["chains"].startswith("added chain lhumerus:lhand")
    click(display, window, added["widgets"]["reference_0"])
    after_frames(trace, lambda r: "reference_0_world" in r["widgets"], "the reference list")
    wait_idle(trace)  # a popup is measured in its first frame and placed in the next
    click(display, window, read_trace(trace)[-1]["widgets"]["reference_0_world"])
    after_frames(trace, lambda r: r["targets"][0]["reference"] == "world", "the switch to world")
    assert read_trace(trace)[0]["fps"] == 0.0, "the first frame has no frame rate yet"
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0


def test_saves_of_the_bundled_walk_go_to_the_current_folder(tmp_path, monkeypatch):
    from viewer.app import initial_state
    from viewer.edit.bake_save import output_folder, save_path

    monkeypatch.chdir(tmp_path)
    state = initial_state([])
    assert state.motion().name == "walk.amc"
    assert save_path(state, state.motion()) == tmp_path / "walk-ik.amc"
    assert output_folder(state) == tmp_path
