"""The interactive viewer: playback and camera logic, and the real window under Xvfb.

The window tests start their own Xvfb server on a free display, run the viewer
as a subprocess and drive it with xdotool. They skip when Xvfb, xdotool or the
CMU sample data (``KINEMATICS_SAMPLE_DATA`` or ``../shared/mocap``) are missing.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import sample_file
from PIL import Image
from xwindow import (
    PATIENCE,
    environment,
    find_window,
    image_when_complete,
    read_trace,
    run_script,
    screen_image,
    wait_for,
    wait_idle,
    xdotool,
)

from viewer.model.camera import OrbitCamera
from viewer.model.state import Playback

# -- playback clock and camera (no display needed) ---------------------------


def test_playback_advances_at_the_motion_rate_and_loops():
    playback = Playback()
    playback.advance(0.5, 120.0, 100)
    assert playback.frame == 60
    playback.advance(0.5, 120.0, 100)
    assert playback.frame == 20 and playback.playing


def test_playback_speed_and_stop_at_end():
    playback = Playback(speed=0.5, loop=False)
    playback.advance(1.0, 120.0, 100)
    assert playback.frame == 60
    playback.advance(1.0, 120.0, 100)
    assert playback.frame == 99 and not playback.playing


def test_playback_paused_does_not_move_and_steps():
    playback = Playback(playing=False)
    playback.advance(1.0, 120.0, 100)
    assert playback.frame == 0
    playback.step(-1, 100)
    assert playback.frame == 99
    playback.step(1, 100)
    assert playback.frame == 0


@pytest.mark.parametrize("shift", [0.0, 0.4])
def test_zoom_keeps_the_point_under_the_cursor(shift):
    camera = OrbitCamera(target=np.array([0.0, 1.0, 0.0]), distance=5.0, center_shift=shift)
    size, cursor = (800, 600), (600.0, 200.0)
    view = camera.view_matrix()
    half_h = np.tan(camera.fov_y / 2) * camera.distance
    ndc = np.array([2 * cursor[0] / size[0] - 1 - shift, 1 - 2 * cursor[1] / size[1]])
    point = (
        camera.target + view[0, :3] * ndc[0] * half_h * 800 / 600 + view[1, :3] * ndc[1] * half_h
    )
    np.testing.assert_allclose(camera.project(point[None], size)[0], cursor, atol=1e-6)
    camera.zoom(3, cursor, size)
    assert camera.distance < 5.0
    np.testing.assert_allclose(camera.project(point[None], size)[0], cursor, atol=1e-6)


def test_center_shift_moves_the_target_on_screen():
    camera = OrbitCamera(center_shift=0.5)
    x, y = camera.project(camera.target[None], (800, 600))[0]
    assert x == pytest.approx(600.0) and y == pytest.approx(300.0)


def test_frame_puts_points_in_view():
    camera = OrbitCamera()
    points = np.random.default_rng(1).uniform(-1, 1, (50, 3)) + [10.0, 1.0, -4.0]
    camera.frame(points)
    pixels = camera.project(points, (640, 480))
    assert (pixels >= 0).all() and (pixels[:, 0] <= 640).all() and (pixels[:, 1] <= 480).all()


# -- the real window under Xvfb ----------------------------------------------


def warm_fraction(image: np.ndarray) -> float:
    pixels = image.astype(int)
    return float((pixels[..., 0] - pixels[..., 2] > 30).mean())


@pytest.fixture
def viewer(display, tmp_path):
    """The viewer running on ``display``; yields (process, trace path, screenshot path)."""
    trace, shot = tmp_path / "trace.jsonl", tmp_path / "window.png"
    args = ["--trace", str(trace), "--screenshot", str(shot), "--size", "960x600"]
    args += [str(sample_file("skeleton.asf")), str(sample_file("walk.amc"))]
    process = subprocess.Popen(
        [sys.executable, "-m", "viewer", *args],
        cwd=tmp_path,
        env=environment(display),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    yield process, trace, shot
    if process.poll() is None:
        process.kill()
        process.wait()


def test_window_plays_responds_to_keys_and_closes(display, viewer, tmp_path):
    process, trace, shot = viewer
    wait_for(lambda: len(read_trace(trace)) >= 5 or process.poll() is not None, "frames")
    assert process.poll() is None, process.stderr.read()
    window = find_window(display)

    records = read_trace(trace)
    assert all({"frame", "fps", "playing"} <= record.keys() for record in records)
    assert records[-1]["playing"]
    first_frame = records[0]["frame"]
    wait_for(lambda: read_trace(trace)[-1]["frame"] != first_frame, "playback to advance")

    xdotool(display, "key", "space")
    paused = wait_for(
        lambda: [r for r in read_trace(trace) if not r["playing"]], "space to pause playback"
    )
    count = wait_idle(trace)  # paused and untouched: render on demand draws nothing
    frame = read_trace(trace)[-1]["frame"]
    assert frame == paused[0]["frame"], "a paused clock does not move"

    xdotool(display, "key", "Right")
    stepped = wait_for(
        lambda: next((r for r in read_trace(trace)[count:] if r["frame"] == frame + 1), None),
        "Right to step one frame",
    )
    woken = read_trace(trace)[count]
    assert woken["waits"] > read_trace(trace)[count - 1]["waits"] and woken["waited"] > 0.5
    assert woken["last_ms"] == 0.0, "no frame time across the wait"
    assert stepped["frame"] == frame + 1

    xdotool(display, "key", "F12")
    wait_for(lambda: shot.exists() and "saved" in read_trace(trace)[-1]["message"], "F12")
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape[2] == 3 and image.shape[0] >= 600
    assert warm_fraction(image) > 0.002, "the skeleton is visible"
    panel = image[40:200, 20:200].astype(int)
    assert panel.mean() < 90, "the dark ImGui panel is drawn at the top left"

    count = len(read_trace(trace))
    xdotool(display, "windowsize", window, "640", "480")
    shot.unlink()
    wait_for(lambda: len(read_trace(trace)) > count, "a frame after resizing")
    xdotool(display, "key", "F12")
    wait_for(lambda: shot.exists(), "F12 after resizing")
    resized = wait_for(lambda: image_when_complete(shot), "the resized screenshot")
    assert resized.shape[:2] == (480, 640)
    assert warm_fraction(resized) > 0.0003, "the skeleton is visible (the panel may hide some)"

    geometry = dict(
        line.split("=") for line in xdotool(display, "getwindowgeometry", "--shell", window).split()
    )
    x, y = int(geometry["X"]), int(geometry["Y"])
    on_screen = screen_image(display)[y : y + 480, x : x + 640]
    assert warm_fraction(on_screen) > 0.0003, "the X server shows the skeleton in the window"

    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_window_mouse_orbits_and_zooms_the_camera(display, viewer):
    process, trace, _ = viewer
    wait_for(lambda: len(read_trace(trace)) >= 3 or process.poll() is not None, "frames")
    window = find_window(display)
    x, y = 700, 300  # right of the panel, on the scene
    xdotool(display, "mousemove", "--window", window, str(x), str(y))
    before = wait_for(lambda: read_trace(trace)[-1]["camera"], "a trace record")

    xdotool(display, "mousedown", "1")
    for step in range(1, 6):
        xdotool(display, "mousemove", "--window", window, str(x + 20 * step), str(y + 4 * step))
        count = len(read_trace(trace))
        wait_for(lambda count=count: len(read_trace(trace)) > count, "a frame during the drag")
    xdotool(display, "mouseup", "1")

    def settled():
        """The camera once ten frames agree on its yaw (queued mouse motion is all drawn)."""
        cameras = [r["camera"] for r in read_trace(trace)[-10:]]
        yaws = {c["yaw"] for c in cameras}
        return len(cameras) == 10 and len(yaws) == 1 and cameras[-1]

    orbited = wait_for(lambda: (c := settled()) and c["yaw"] != before["yaw"] and c, "orbit")
    assert orbited["yaw"] < before["yaw"], "dragging right turns the camera"
    assert orbited["distance"] == before["distance"]

    xdotool(display, "click", "4")
    zoomed = wait_for(
        lambda: (c := read_trace(trace)[-1]["camera"])["distance"] < orbited["distance"] and c,
        "the wheel to zoom in",
    )
    assert zoomed["yaw"] == orbited["yaw"]
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=PATIENCE) == 0, process.stderr.read()


def test_dropped_bad_file_keeps_the_scene(display, tmp_path):
    """Files dropped on a real window go through the same path as GLFW's drop callback."""
    bad = tmp_path / "broken.amc"
    bad.write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 4 5 6\nlfemur not-a-number 0 0\n")
    files = [sample_file("skeleton.asf"), sample_file("walk.amc"), bad, sample_file("running.amc")]
    after_bad, after_good = run_script(display, "drop", *files)
    assert after_bad["same_scene"] and after_bad["error"]
    assert after_bad["message"].startswith(f"{bad}:"), after_bad["message"]
    assert after_bad["motions"] == ["walk.amc"]
    assert not after_good["error"]
    assert after_good["motions"] == ["walk.amc", "running.amc"]
