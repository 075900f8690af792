"""Full-body posing in the real window under Xvfb, with the mouse and keys (xdotool).

The viewer runs on the project's own skeleton and rest posture with no chain
set up, as a new user meets it; each check reads the trace (joints on
screen, pins and their drift, the centre of mass, the undo list) or the
window's screenshot (F12). Skips without Xvfb and xdotool.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from xwindow import PATIENCE, after_frames, chord, click, latest_when, launch_viewer, read_trace
from xwindow import xdotool as run

ASSETS = Path(__file__).resolve().parents[3] / "assets"
SKELETON_SIZE = 33.0  # the diagonal of the rest pose's bounding box, file units (about)
PIN_RGB = (245, 155, 42)  # viewer.ui.posing_overlay.PIN_COLOR
CENTER_RGB = (255, 224, 48)  # CENTER_COLOR


def start(display: str, tmp_path: Path, size: tuple[int, int], *args: str):
    """The viewer on the rest posture, paused, no chain; the process, trace and window id."""
    for name in ("skeleton.asf", "rest.amc"):
        shutil.copy(ASSETS / name, tmp_path / name)
    trace = tmp_path / "trace.jsonl"
    command = ["--screenshot", str(tmp_path / "shot.png"), "--size", f"{size[0]}x{size[1]}"]
    command += ["--paused", *args, str(tmp_path / "skeleton.asf"), str(tmp_path / "rest.amc")]
    process, window = launch_viewer(display, trace, command, tmp_path, settled)
    return process, trace, window


def settled(records: list[dict]) -> bool:
    """Three frames with the joints at the same places on screen."""
    if len(records) < 3 or records[-1]["posing"] is None:
        return False
    return all(
        r["posing"]["joints_screen"] == records[-1]["posing"]["joints_screen"] for r in records[-3:]
    )


def joint(record: dict, bone: str) -> np.ndarray:
    return np.array(record["posing"]["joints_screen"][bone])


def press_on(display: str, window: str, trace: Path, bone: str) -> tuple[int, int]:
    """Hover the joint of ``bone`` until the trace says so, then press the left button."""
    x, y = (round(v) for v in joint(read_trace(trace)[-1], bone))
    run(display, "mousemove", "--window", window, str(x), str(y))
    after_frames(trace, lambda r: r["posing"]["hovered"] == bone, f"{bone} hovered")
    run(display, "mousedown", "1")
    after_frames(trace, lambda r: r["posing"]["dragged"] == bone, f"{bone} dragged")
    return x, y


def drag_to(display, window, trace, bone, start, offset, steps=6) -> dict:
    """Move the pressed mouse by ``offset`` pixels in steps; the first record with it reached."""
    for step in range(1, steps + 1):
        x, y = (round(s + o * step / steps) for s, o in zip(start, offset, strict=True))
        run(display, "mousemove", "--window", window, str(x), str(y))
    cursor = np.add(start, offset)

    def reached(record):
        near = np.linalg.norm(joint(record, bone) - cursor) < 2.0
        return near and not record["ik"]["solving"]

    return after_frames(trace, reached, f"{bone} under the cursor")


def screenshot(display: str, trace: Path, path: Path) -> np.ndarray:
    """Press F12 and read the PNG the viewer saves, RGB (H, W, 3)."""
    path.unlink(missing_ok=True)
    run(display, "key", "F12")
    latest_when(trace, lambda r: r["message"] == f"saved {path}", "the screenshot")
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def share(image: np.ndarray, at, rgb, half: int = 3, tolerance: int = 12) -> float:
    """The share of the pixels of the square of side ``2 half + 1`` at ``at`` that are ``rgb``."""
    x, y = (round(v) for v in at)
    patch = image[y - half : y + half + 1, x - half : x + half + 1]
    return float((np.abs(patch - np.array(rgb)).max(axis=2) <= tolerance).mean())


def green(image: np.ndarray, at, half: int = 2) -> float:
    """The share of the pixels round ``at`` that are green (the support polygon's)."""
    x, y = (round(v) for v in at)
    patch = image[y - half : y + half + 1, x - half : x + half + 1]
    red, grn, blue = patch[..., 0], patch[..., 1], patch[..., 2]
    return float(((grn > red + 40) & (grn > blue + 60)).mean())


def quit_viewer(display: str, process) -> None:
    run(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


@pytest.mark.parametrize("size", [(1280, 720), (800, 600)])
def test_a_joint_dragged_without_a_chain_poses_the_body_and_the_feet_stay(
    display, tmp_path, viewer_process, size
):
    process, trace, window = start(display, tmp_path, size)
    viewer_process.append(process)
    before = read_trace(trace)[-1]
    assert before["targets"] == [] and before["posing"]["pins"] == []
    start_at = press_on(display, window, trace, "lhand")
    pressed = read_trace(trace)[-1]["posing"]
    assert [(p["bone"], p["feet"]) for p in pressed["pins"]] == [("lfoot", True), ("rfoot", True)]
    record = drag_to(display, window, trace, "lhand", start_at, (-60, -70))
    image = screenshot(display, trace, tmp_path / "shot.png")
    assert image.shape[:2] == (size[1], size[0])
    for held in record["posing"]["pins"]:
        assert held["distance"] < 1e-6 * SKELETON_SIZE and held["angle"] < 1e-3, held
        assert share(image, held["screen"], PIN_RGB, half=6) > 0.1, "the foot's pin is drawn"
    for bone in ("head", "rhand"):  # the spine bent
        assert np.linalg.norm(joint(record, bone) - joint(before, bone)) > 1.0, f"{bone} followed"
    held_at = [p["position"] for p in record["posing"]["pins"]]
    assert held_at == [p["position"] for p in pressed["pins"]], "the feet are held where they were"
    run(display, "mouseup", "1")
    released = after_frames(trace, lambda r: r["posing"]["dragged"] is None, "the release")
    assert released["edit"]["undo"] == ["Pose lhand"] and released["posing"]["pins"] == []
    assert np.linalg.norm(joint(released, "lhand") - joint(record, "lhand")) < 0.5, "it stays"
    chord(display, "ctrl", "z")
    undone = after_frames(trace, lambda r: r["edit"]["redo"] == ["Pose lhand"], "the undo")
    latest = latest_when(trace, lambda r: not r["ik"]["solving"], "the undone posture")
    assert undone["posing"]["posed"] == []
    np.testing.assert_allclose(joint(latest, "lhand"), joint(before, "lhand"), atol=0.05)
    quit_viewer(display, process)


def test_p_pins_the_joint_under_the_mouse_and_the_panel_lists_and_removes_pins(
    display, tmp_path, viewer_process
):
    process, trace, window = start(display, tmp_path, (1280, 720), "--pin", "lfoot")
    viewer_process.append(process)
    first = read_trace(trace)[-1]
    assert [p["bone"] for p in first["posing"]["pins"]] == ["lfoot"], "--pin"
    assert first["panels"]["right_open"], "the IK panel shows the pin"
    head = joint(first, "head")
    image = screenshot(display, trace, tmp_path / "shot.png")
    assert share(image, head, PIN_RGB) < 0.05, "no square before the pin"
    run(display, "mousemove", "--window", window, *(str(round(v)) for v in head))
    after_frames(trace, lambda r: r["posing"]["hovered"] == "head", "the head hovered")
    run(display, "key", "p")
    pinned = after_frames(trace, lambda r: len(r["posing"]["pins"]) == 2, "the head pinned")
    assert [p["bone"] for p in pinned["posing"]["pins"]] == ["lfoot", "head"]
    assert pinned["edit"]["undo"] == ["Pin head"] and pinned["messages"]["pins"] == "pinned head"
    run(display, "mousemove", "--window", window, "5", "5")  # the cursor's ring off the square
    image = screenshot(display, trace, tmp_path / "shot.png")
    assert share(image, pinned["posing"]["pins"][1]["screen"], PIN_RGB) > 0.5, "a square"
    chord(display, "ctrl", "z")
    undone = after_frames(trace, lambda r: r["edit"]["redo"] == ["Pin head"], "the undo")
    assert [p["bone"] for p in undone["posing"]["pins"]] == ["lfoot"]
    chord(display, "ctrl", "shift", "z")
    after_frames(trace, lambda r: len(r["posing"]["pins"]) == 2, "the redo")
    rect = latest_when(trace, lambda r: "remove_pin_0" in r["widgets"], "the pin rows")
    click(display, window, rect["widgets"]["remove_pin_0"])
    removed = after_frames(trace, lambda r: len(r["posing"]["pins"]) == 1, "the remove button")
    assert removed["posing"]["pins"][0]["bone"] == "head"
    assert removed["edit"]["undo"] == ["Pin head", "Unpin lfoot"]
    quit_viewer(display, process)


def test_balance_draws_the_centre_of_mass_and_holds_it_while_the_hips_crouch(
    display, tmp_path, viewer_process
):
    process, trace, window = start(display, tmp_path, (1024, 700))
    viewer_process.append(process)
    click(display, window, read_trace(trace)[-1]["widgets"]["right_title"])
    opened = latest_when(
        trace, lambda r: r["panels"]["right_open"] and "balance" in r["widgets"], "the IK panel"
    )
    click(display, window, opened["widgets"]["balance"])
    shown = latest_when(trace, lambda r: r["posing"]["balance_shape"] is not None, "Balance on")
    run(display, "mousemove", "--window", window, "5", "5")
    plain = screenshot(display, trace, tmp_path / "shot.png")  # the panel open, balance shown
    shape = latest_when(trace, lambda r: r["posing"]["balance"], "balance")["posing"]
    shape = shape["balance_shape"]
    assert share(plain, shape["screen"], CENTER_RGB, half=2) > 0.5, "the centre of mass"
    assert share(plain, shape["ground_screen"], CENTER_RGB, half=2) > 0.5, "its ground point"
    corners = np.array(shape["support_screen"])
    assert len(corners) >= 3
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        along = [green(plain, a + (b - a) * t) for t in (0.25, 0.5, 0.75)]
        assert max(along) > 0.2, "the support polygon's edge"
    start_at = press_on(display, window, trace, "root")
    record = drag_to(display, window, trace, "root", start_at, (0, 60), steps=5)
    center, started = record["posing"]["center_of_mass"], shown["posing"]["center_of_mass"]
    assert np.hypot(center[0] - started[0], center[2] - started[2]) < 1e-3 * SKELETON_SIZE
    assert started[1] - center[1] > 1.0, "the body crouched"
    for held in record["posing"]["pins"]:
        assert held["feet"] and held["distance"] < 1e-6 * SKELETON_SIZE, held
    run(display, "mouseup", "1")
    after_frames(trace, lambda r: r["edit"]["undo"] == ["Pose root"], "the crouch step")
    quit_viewer(display, process)
