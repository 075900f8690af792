"""A BVH in the real window under Xvfb: drag a target on a z-up figure, add a preset, switch up.

The viewer runs as a subprocess on a Mixamo-like z-up BVH in centimetres
with ``--up z`` and an arm chain; every check reads the per-frame trace.
Skips without Xvfb and xdotool.
"""

from __future__ import annotations

import numpy as np
from bvh_humanoid import write_humanoid
from xwindow import (
    PATIENCE,
    after_frames,
    click,
    latest_when,
    launch_viewer,
    read_trace,
    wait_idle,
    xdotool,
)

ARM = "mixamorig:LeftArm:mixamorig:LeftHand"
SIZE = (1280, 800)


def settled(records: list[dict]) -> bool:
    """Whether the last frames show the first target solved at one place on screen."""
    if len(records) < 3 or records[-1]["targets"][0]["converged"] is None:
        return False
    places = [r["targets"][0]["target_screen"] for r in records[-3:]]
    return all(place == places[0] for place in places)


def near(record: dict, cursor: tuple[int, int], tolerance: float = 1.5) -> bool:
    screen = np.array(record["targets"][0]["target_screen"])
    return bool(np.linalg.norm(screen - np.array(cursor)) <= tolerance)


def test_drag_a_target_on_a_z_up_bvh_add_a_preset_and_switch_up(display, tmp_path):
    path = write_humanoid(tmp_path, "run.bvh", up="z", frames=4)  # frame 2: arms down
    trace = tmp_path / "trace.jsonl"
    command = ["--paused", "--up", "z", "--size", f"{SIZE[0]}x{SIZE[1]}", "--frame", "2"]
    command += ["--chain", ARM, str(path)]
    process, window = launch_viewer(display, trace, command, tmp_path, settled)
    try:
        before = read_trace(trace)[-1]
        assert before["up"] == "z" and before["motion"] == "run.bvh"
        start = before["targets"][0]
        assert start["chain"] == ARM and start["converged"]

        x, y = (round(v) for v in start["target_screen"])
        xdotool(display, "mousemove", "--window", window, str(x), str(y))
        after_frames(trace, lambda r: r["hovered"] == 0, "the target to be hovered")
        xdotool(display, "mousedown", "1")
        after_frames(trace, lambda r: r["dragging"], "the drag to start")
        cursor = (x, y)
        for step in range(1, 6):
            cursor = (x, y - 12 * step)
            xdotool(display, "mousemove", "--window", window, str(cursor[0]), str(cursor[1]))
            after_frames(trace, lambda r, c=cursor: near(r, c), f"the target to follow step {step}")
        reached = after_frames(
            trace, lambda r: near(r, cursor) and r["targets"][0]["converged"], "the hand to reach"
        )
        xdotool(display, "mouseup", "1")
        after_frames(trace, lambda r: not r["dragging"], "the drag to end")
        moved = np.subtract(reached["targets"][0]["target"], start["target"])
        assert moved[2] > 5.0, "dragging up the screen raises the target along the file's z"
        assert abs(moved[2]) > 3 * abs(moved[1]), "mostly along z"
        assert reached["targets"][0]["error"] < reached["ik"]["epsilon"]

        click(display, window, reached["widgets"]["add_preset"])
        added = after_frames(trace, lambda r: len(r["targets"]) == 2, "the preset chain")
        assert added["targets"][1]["chain"] == "mixamorig:LeftShoulder:mixamorig:LeftHand"
        assert "added chain mixamorig:LeftShoulder:mixamorig:LeftHand" in added["message"]

        wait_idle(trace)  # the Edit section lists the new step a frame later: below it moves
        click(display, window, read_trace(trace)[-1]["widgets"]["up_y"])
        turned = latest_when(
            trace, lambda r: r["up"] == "y" and not r["dragging"], "the up axis switch"
        )
        assert turned["targets"][0]["target"] == added["targets"][0]["target"], "data unturned"
        assert turned["targets"][0]["target_screen"] != added["targets"][0]["target_screen"]
        xdotool(display, "key", "Escape")
        assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
