"""Dragging IK targets in the real window under Xvfb, driven by xdotool, checked in the trace.

The viewer runs as a subprocess with ``--chain lhumerus:lhand --trace FILE`` on
the project's own skeleton and rest posture; every check reads the per-frame
trace (target screen position, effector, convergence, solver parameters,
widget rectangles). Skips without Xvfb and xdotool.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from xwindow import (
    PATIENCE,
    after_frames,
    chord,
    click,
    latest_when,
    launch_viewer,
    read_trace,
    run_script,
    wait_for,
    wait_idle,
    xdotool,
)

from kinematics import Chain, forward_kinematics, read_amc, read_asf
from viewer.model.camera import OrbitCamera
from viewer.model.figure import display_scale

ASSETS = Path(__file__).resolve().parents[3] / "assets"
SIZE = (1280, 800)
CHAIN = "lhumerus:lhand"
EPSILON = 1e-3
ROUNDING = 2e-5  # the trace rounds positions to 5 decimals
GIZMO_GRIP = 45  # pixels from the gizmo's centre along an axis: on its arrow, off the sphere


def start_viewer(
    display: str, tmp_path: Path, *args: str, motion: str = "rest.amc", chain: str = CHAIN
) -> tuple[subprocess.Popen, Path, str]:
    """Start the viewer with ``chain`` on ``motion`` (add ``--paused`` to ``args`` to hold it).

    Returns the process, the trace path and the window id once the panels
    are laid out and the target stays put on screen.
    """
    trace = tmp_path / "trace.jsonl"
    command = ["--screenshot", str(tmp_path / "drag.png"), "--size", f"{SIZE[0]}x{SIZE[1]}"]
    for name in ("skeleton.asf", motion):  # saves go next to the motion: keep them in tmp_path
        shutil.copy(ASSETS / name, tmp_path / name)
    command += ["--chain", chain, *args, str(tmp_path / "skeleton.asf"), str(tmp_path / motion)]
    process, window = launch_viewer(display, trace, command, tmp_path, settled)
    return process, trace, window


def settled(records: list[dict]) -> bool:
    """Whether the last frames show the first target solved at one place on screen."""
    if len(records) < 3 or records[-1]["targets"][0]["converged"] is None:
        return False
    places = [r["targets"][0]["target_screen"] for r in records[-3:]]
    return all(place == places[0] for place in places)


def latest(trace: Path) -> dict:
    return read_trace(trace)[-1]


def steady_drag(records: list[dict]) -> dict | None:
    """The last of three dragging records with the target solved at one posture, or None."""
    if len(records) < 3:
        return None
    last = records[-1]["targets"][0]
    for record in records:
        target = record["targets"][0]
        if not (record["dragging"] and target["converged"] and target["angles"] == last["angles"]):
            return None
    return records[-1]


def near(record: dict, cursor: tuple[float, float], tolerance: float = 1.5) -> bool:
    screen = np.array(record["targets"][0]["target_screen"])
    return bool(np.linalg.norm(screen - np.array(cursor)) <= tolerance)


def steady_widget(trace: Path, name: str) -> list[float]:
    """The rectangle of widget ``name`` once it stayed the same for three frames.

    A new popup is measured in its first frame and placed in a later one.
    """

    def steady():
        rects = [r["widgets"].get(name) for r in read_trace(trace)[-3:]]
        return rects[0] if rects[0] and rects.count(rects[0]) == 3 else None

    return wait_for(steady, f"the {name} widget to settle")


def rest_effector() -> np.ndarray:
    skeleton = read_asf(ASSETS / "skeleton.asf")
    posture = read_amc(ASSETS / "rest.amc", skeleton).posture(0)
    effector = Chain.parse(skeleton, CHAIN).effector_index
    return forward_kinematics(skeleton, posture).end[effector]


def grab(display: str, window: str, trace: Path) -> tuple[float, float]:
    """Put the cursor on the target, wait for the hover highlight, press the left button."""
    x, y = latest(trace)["targets"][0]["target_screen"]
    xdotool(display, "mousemove", "--window", window, str(round(x)), str(round(y)))
    after_frames(trace, lambda r: r["hovered"] == 0, "the target to be hovered")
    xdotool(display, "mousedown", "1")
    after_frames(trace, lambda r: r["dragging"], "the drag to start")
    return round(x), round(y)


def move(display: str, window: str, trace: Path, cursor: tuple[int, int], what: str) -> dict:
    xdotool(display, "mousemove", "--window", window, str(cursor[0]), str(cursor[1]))
    return after_frames(trace, lambda r: near(r, cursor), what)


def test_drag_moves_the_target_and_the_chain_follows(display, tmp_path, viewer_process):
    process, trace, window = start_viewer(display, tmp_path, "--paused")
    viewer_process.append(process)
    before = latest(trace)
    start = before["targets"][0]
    x, y = grab(display, window, trace)
    cursor = (x, y)
    for step in range(1, 7):
        cursor = (x - 8 * step, y - 10 * step)
        record = move(display, window, trace, cursor, f"the target to follow step {step}")
        assert record["dragging"] and record["camera"] == before["camera"], "the camera stays"
    xdotool(display, "key", "F12")
    shot = wait_for(lambda: "saved" in latest(trace)["message"], "the screenshot during the drag")
    assert shot
    reached = after_frames(
        trace, lambda r: near(r, cursor) and r["targets"][0]["converged"], "the effector to reach"
    )
    xdotool(display, "mouseup", "1")
    released = after_frames(trace, lambda r: not r["dragging"], "the drag to end")

    target = reached["targets"][0]
    assert target["chain"] == CHAIN
    assert target["error"] < EPSILON and target["solve_converged"]
    assert np.linalg.norm(np.subtract(target["effector"], target["target"])) < EPSILON + ROUNDING
    assert np.linalg.norm(np.subtract(target["target"], start["target"])) > 1.0, "target moved"
    assert not np.allclose(target["angles"], start["angles"]), "the posture changed"
    assert released["camera"] == before["camera"]
    assert released["targets"][0]["target"] == target["target"], "release leaves the target"
    image = np.asarray(Image.open(tmp_path / "drag.png").convert("RGB")).astype(int)
    assert image.shape[:2] == (SIZE[1], SIZE[0])
    px, py = (round(v) for v in target["target_screen"])
    patch = image[py - 6 : py + 7, px - 6 : px + 7]
    assert (patch[..., 2] > patch[..., 0] + 25).mean() > 0.3, "a blue sphere at the target"
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_unreachable_drag_reports_it_and_revert_keeps_the_posture(
    display, tmp_path, viewer_process
):
    process, trace, window = start_viewer(display, tmp_path, "--paused", "--on-failure", "revert")
    viewer_process.append(process)
    x, y = grab(display, window, trace)
    held = wait_for(lambda: steady_drag(read_trace(trace)[-3:]), "the grabbed target solved")
    start = held["targets"][0]  # grabbing may nudge the target by the cursor's rounding
    for offset in (300, 360):
        cursor = (x + offset, y)
        xdotool(display, "mousemove", "--window", window, str(cursor[0]), str(cursor[1]))
        record = after_frames(
            trace,
            lambda r, cursor=cursor: (
                near(r, cursor) and r["targets"][0]["iterations"] and not r["ik"]["solving"]
            ),
            f"a solve with the target {offset} px away",
        )
        target = record["targets"][0]
        assert target["converged"] is False and target["solve_converged"] is False
        assert target["error"] > 1.0
        assert target["iterations"] == record["ik"]["max_iterations"]
        assert target["restarts"] == record["ik"]["restarts"] == 4, "every restart was tried"
        assert target["angles"] == start["angles"], "revert leaves the posture as it was"
        np.testing.assert_allclose(target["effector"], start["effector"])
    xdotool(display, "mouseup", "1")
    after_frames(trace, lambda r: not r["dragging"], "the drag to end")
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_typing_into_the_epsilon_slider_changes_the_solver(display, tmp_path, viewer_process):
    target = rest_effector() + [1.0, 1.0, 0.0]
    process, trace, window = start_viewer(display, tmp_path, "--target", ",".join(map(str, target)))
    viewer_process.append(process)
    first = wait_for(
        lambda: (r := latest(trace))["targets"][0]["converged"] and r, "the first solve"
    )
    assert first["ik"]["epsilon"] == pytest.approx(EPSILON)
    x, y = (
        round(v)
        for v in np.add(
            first["widgets"]["epsilon"][:2], np.divide(first["widgets"]["epsilon"][2:], 2)
        )
    )
    xdotool(display, "mousemove", "--window", window, str(x), str(y))
    xdotool(display, "keydown", "ctrl", "click", "1", "keyup", "ctrl")
    xdotool(display, "key", "ctrl+a")
    xdotool(display, "type", "0.05")
    xdotool(display, "key", "Return")
    record = after_frames(
        trace,
        lambda r: (
            r["ik"]["epsilon"] == pytest.approx(0.05, rel=1e-6) and len(r["ik"]["errors"]) > 1
        ),
        "a solve with the typed epsilon",
    )
    errors = record["ik"]["errors"]
    assert errors[-1] < 0.05 <= errors[-2], "the solver stopped at the new epsilon"
    assert record["targets"][0]["converged"] and record["targets"][0]["error"] < 0.05
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


@pytest.mark.parametrize("slider, field", [("step", ("ik", "step")), ("speed", ("speed",))])
def test_nan_typed_into_a_slider_is_ignored(display, tmp_path, viewer_process, slider, field):
    """Found by the GUI monkey: Ctrl+click Step, type nan, Enter ended the viewer (ValueError)."""
    process, trace, window = start_viewer(display, tmp_path, "--paused", motion="walk.amc")
    viewer_process.append(process)
    first = latest(trace)

    def value(record):
        return record[field[0]] if len(field) == 1 else record[field[0]][field[1]]

    rect = first["widgets"][slider]
    x, y = (round(v) for v in np.add(rect[:2], np.divide(rect[2:], 2)))
    xdotool(display, "mousemove", "--window", window, str(x), str(y))
    xdotool(display, "keydown", "ctrl", "click", "1", "keyup", "ctrl")
    xdotool(display, "key", "ctrl+a")
    xdotool(display, "type", "nan")
    xdotool(display, "key", "Return")
    xdotool(display, "mousemove", "--window", window, str(x + 200), str(y))
    xdotool(display, "key", "space")  # play: a speed of nan would move to frame nan
    time.sleep(1.5)
    assert process.poll() is None, process.stderr.read()
    assert value(latest(trace)) == value(first)
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_bake_save_reload_and_the_unsaved_prompt(display, tmp_path, viewer_process):
    goal = rest_effector() + [0.5, 1.5, 0.5]
    process, trace, window = start_viewer(
        display, tmp_path, "--paused", "--target", ",".join(map(str, goal))
    )
    viewer_process.append(process)
    solved = wait_for(lambda: (r := latest(trace))["targets"][0]["converged"] and r, "the solve")
    click(display, window, solved["widgets"]["bake"])
    baked = after_frames(trace, lambda r: r["unsaved"] == ["rest.amc"], "the bake")
    assert baked["message"].startswith("baked IK into frames 1-1")
    click(display, window, baked["widgets"]["save"])
    saved = after_frames(trace, lambda r: r["message"].startswith("saved"), "the save")
    path = tmp_path / "rest-ik.amc"
    assert saved["message"] == f"saved {path}" and saved["unsaved"] == []

    skeleton = read_asf(ASSETS / "skeleton.asf")
    original = read_amc(ASSETS / "rest.amc", skeleton)
    again = read_amc(path, skeleton)
    assert again.num_frames == original.num_frames == 1
    chain = Chain.parse(skeleton, CHAIN)
    np.testing.assert_allclose(
        again.angles[0, chain.dof_bone, chain.dof_axis], solved["targets"][0]["angles"], atol=1e-9
    )
    effector = forward_kinematics(skeleton, again.posture(0)).end[chain.effector_index]
    assert np.linalg.norm(effector - goal) < EPSILON
    others = np.ones(skeleton.num_bones, bool)
    others[chain.bones] = False
    np.testing.assert_array_equal(again.angles[0, others], original.angles[0, others])

    click(display, window, saved["widgets"]["bake"])
    after_frames(trace, lambda r: r["unsaved"] == ["rest.amc"], "the second bake")
    xdotool(display, "key", "Escape")
    after_frames(trace, lambda r: r["prompt"] == "quit", "the unsaved-changes prompt")
    click(display, window, steady_widget(trace, "prompt_cancel"))
    after_frames(trace, lambda r: r["prompt"] is None, "cancel to close the prompt")
    assert process.poll() is None, "cancel keeps the viewer open"
    xdotool(display, "key", "Escape")
    after_frames(trace, lambda r: r["prompt"] == "quit", "the prompt again")
    click(display, window, steady_widget(trace, "prompt_discard"))
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()
    assert read_amc(path, skeleton).angles.tolist() == again.angles.tolist(), (
        "discard wrote nothing"
    )


def test_opening_files_with_unsaved_changes_asks_first(display, tmp_path):
    files = [ASSETS / "skeleton.asf", ASSETS / "rest.amc", ASSETS / "wave.amc"]
    asked, answered = run_script(display, "open-over-unsaved", *files, cwd=tmp_path)
    assert asked["prompt"] == "open" and asked["motions"] == ["rest.amc"], "nothing opened yet"
    assert answered["prompt"] is None and answered["unsaved"] == []
    assert answered["motions"] == ["rest.amc", "wave.amc"]


def screen_axis(record: dict, axis: int) -> np.ndarray:
    """Unit screen direction of world axis ``axis`` at the first target, from the trace's camera."""
    camera = OrbitCamera(**{k: np.asarray(v) for k, v in record["camera"].items()})
    point = np.asarray(record["targets"][0]["target"]) * display_scale(0.45)
    step = np.eye(3)[axis] * 0.01
    ends = camera.project(np.array([point, point + step]), SIZE)
    direction = ends[1] - ends[0]
    return direction / np.linalg.norm(direction)


def test_gizmo_moves_the_target_along_one_axis(display, tmp_path, viewer_process):
    process, trace, window = start_viewer(display, tmp_path, "--paused")
    viewer_process.append(process)
    before = latest(trace)
    start = np.array(before["targets"][0]["target_screen"])
    direction = screen_axis(before, 0)
    press = np.round(start + GIZMO_GRIP * direction).astype(int)
    xdotool(display, "mousemove", "--window", window, str(press[0]), str(press[1]))
    after_frames(trace, lambda r: r["hovered"] is None, "the cursor off the sphere")
    xdotool(display, "mousedown", "1")
    for step in range(1, 5):
        cursor = np.round(press + 8 * step * direction).astype(int)
        xdotool(display, "mousemove", "--window", window, str(cursor[0]), str(cursor[1]))
        after_frames(trace, lambda r: True, "a frame")
    xdotool(display, "mouseup", "1")
    moved = after_frames(
        trace,
        lambda r: r["targets"][0]["target"][0] > before["targets"][0]["target"][0] + 0.5,
        "the gizmo to move the target along x",
    )
    assert not moved["dragging"], "the gizmo, not the sphere drag, moved it"
    np.testing.assert_allclose(
        moved["targets"][0]["target"][1:], before["targets"][0]["target"][1:]
    )
    assert moved["camera"] == before["camera"]
    latest_when(trace, lambda r: r["edit"]["undo"] == ["Move target lhand"], "one step")
    xdotool(display, "mousemove", "--window", window, "700", "700")
    chord(display, "ctrl", "z")
    after_frames(
        trace, lambda r: r["targets"][0]["target"] == before["targets"][0]["target"], "undone"
    )
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_ik_over_playback_holds_the_hand_while_the_motion_waves_it(
    display, tmp_path, viewer_process
):
    """The wave motion swings the right hand; with IK on, it stays on its target."""
    process, trace, _ = start_viewer(
        display, tmp_path, motion="wave.amc", chain="rclavicle:rhand@world"
    )
    viewer_process.append(process)
    first = latest(trace)
    records = wait_for(
        lambda: [r for r in read_trace(trace) if r["frame"] >= first["frame"] + 60], "playback"
    )
    records = [r for r in read_trace(trace) if r["rendered"] >= first["rendered"]]
    assert all(r["playing"] for r in records)
    assert {tuple(r["targets"][0]["target"]) for r in records} == {
        tuple(first["targets"][0]["target"])
    }, "the target stays fixed in the world"
    held = [r for r in records if r["targets"][0]["converged"]]
    assert len(held) >= 0.9 * len(records)
    skeleton = read_asf(ASSETS / "skeleton.asf")
    wave = read_amc(ASSETS / "wave.amc", skeleton)
    hand = Chain.parse(skeleton, "rclavicle:rhand").effector_index
    swing = [
        np.linalg.norm(
            forward_kinematics(skeleton, wave.posture(r["frame"] - wave.first_frame)).end[hand]
            - np.array(r["targets"][0]["target"])
        )
        for r in held
    ]
    assert max(swing) > 2.0, "without IK the hand would have left the target"
    for record in held:
        target = record["targets"][0]
        assert target["error"] < EPSILON
        assert (
            np.linalg.norm(np.subtract(target["effector"], target["target"])) < EPSILON + ROUNDING
        )
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_rotate_gizmo_sets_the_orientation_and_the_solver_follows(
    display, tmp_path, viewer_process
):
    """E switches the gizmo to rotate; dragging its ring turns the target, the hand follows."""
    process, trace, window = start_viewer(display, tmp_path, "--paused")
    viewer_process.append(process)
    before = latest(trace)
    assert before["targets"][0]["orientation"] == "free" and before["gizmo"]["mode"] == "translate"
    xdotool(display, "key", "e")
    after_frames(trace, lambda r: r["gizmo"]["mode"] == "rotate", "E to switch to rotate")
    start = np.array(before["targets"][0]["target_screen"])
    found = None
    for offset in range(40, 200, 4):  # find the rotation rings along a line from the centre
        cursor = np.round(start + [offset, offset * 0.15]).astype(int)
        xdotool(display, "mousemove", "--window", window, str(cursor[0]), str(cursor[1]))
        wait_idle(trace, quiet=0.3)  # the frames of this cursor place are all drawn
        record = latest(trace)
        if record["gizmo"]["busy"] and record["hovered"] is None:
            found = cursor
            break
    assert found is not None, "the cursor met a rotation ring"
    xdotool(display, "mousedown", "1")
    for step in range(1, 6):
        cursor = found + [0, 10 * step]
        xdotool(display, "mousemove", "--window", window, str(cursor[0]), str(cursor[1]))
        after_frames(trace, lambda r: True, "a frame")
    xdotool(display, "mouseup", "1")
    turned = after_frames(
        trace,
        lambda r: (
            r["targets"][0]["orientation"] == "set"
            and r["targets"][0]["orientation_error"] is not None
            and not r["ik"]["solving"]
        ),
        "the target's orientation set and solved",
    )
    rotation = np.array(turned["targets"][0]["rotation"])
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-4)
    assert not np.allclose(rotation, np.eye(3), atol=1e-3), "the target turned"
    assert np.allclose(turned["targets"][0]["target"], before["targets"][0]["target"], atol=1e-4)
    assert not turned["dragging"] and turned["camera"] == before["camera"]
    latest_when(trace, lambda r: r["edit"]["undo"] == ["Rotate target lhand"], "one step")
    xdotool(display, "mousemove", "--window", window, "700", "700")
    chord(display, "ctrl", "z")
    after_frames(trace, lambda r: r["targets"][0]["orientation"] == "free", "the turn undone")
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()
