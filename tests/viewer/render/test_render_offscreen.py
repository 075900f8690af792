"""Offscreen (EGL) render tests of the viewer's scene renderer.

They need the CMU sample data (``KINEMATICS_SAMPLE_DATA`` or ``../shared/mocap``
next to the project) and an EGL-capable OpenGL (Mesa llvmpipe is enough).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import sample_file as sample
from PIL import Image

from viewer.edit.commands import switch_scene
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import frame_camera
from viewer.render.headless import OffscreenView, create_offscreen_context
from viewer.render.renderer import LIGHT_DIRECTION

REPO = Path(__file__).resolve().parents[3]
SIZE = (320, 240)
WARMTH = 30  # red minus blue, 8-bit: the skeleton is orange, sky and floor are cool greys


@pytest.fixture(scope="module")
def view():
    try:
        ctx = create_offscreen_context()
    except Exception as error:  # no EGL driver on this machine
        pytest.skip(f"no offscreen OpenGL context: {error}")
    view = OffscreenView(SIZE, ctx)
    yield view
    view.release()


@pytest.fixture
def state() -> ViewerState:
    state = ViewerState()
    scene = load_files([sample("skeleton.asf"), sample("walk.amc")], None)
    switch_scene(state, scene, "test")
    state.playback.playing = False
    frame_camera(state)
    return state


def warm(pixels: np.ndarray) -> np.ndarray:
    """Which pixels (..., 3) have the skeleton's orange tint."""
    pixels = pixels.astype(int)
    return pixels[..., 0] - pixels[..., 2] > WARMTH


def test_image_is_not_blank(view, state):
    image = view.render(state)
    assert image.shape == (SIZE[1], SIZE[0], 3)
    assert image.dtype == np.uint8
    assert image.std() > 10
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 100


def test_joints_show_skeleton_colour_and_far_pixels_do_not(view, state):
    image = view.render(state)
    start, end = state.scene.display_points(state.posture())
    names = ["root", "head", "lhand", "rhand", "lfoot", "rfoot", "lradius", "rtibia"]
    bones = [state.scene.skeleton.bone_index(n) for n in names]
    pixels = state.camera.project(end[bones], SIZE)
    for name, (x, y) in zip(names, np.round(pixels).astype(int), strict=True):
        assert 2 <= x < SIZE[0] - 2 and 2 <= y < SIZE[1] - 2, f"{name} projects off screen"
        patch = image[y - 2 : y + 3, x - 2 : x + 3]
        assert warm(patch).any(), f"no skeleton colour at the {name} joint ({x}, {y})"
    skeleton_mask = warm(image)
    assert 0.002 < skeleton_mask.mean() < 0.3
    for x, y in [(2, 2), (SIZE[0] - 3, 2), (2, SIZE[1] - 3), (SIZE[0] - 3, SIZE[1] - 3)]:
        assert not warm(image[y, x]), f"skeleton colour far from the skeleton at ({x}, {y})"


def test_sky_gradient_and_floor(view, state):
    image = view.render(state).astype(int)
    top, horizon_band = image[1].mean(axis=0), image[SIZE[1] // 3].mean(axis=0)
    assert top[2] > top[0] + 20, "the sky is blue at the top"
    assert horizon_band.sum() > top.sum(), "the sky gets lighter towards the horizon"


def test_two_frames_differ(view, state):
    first = view.render(state).astype(int)
    state.playback.seek(80, state.num_frames())
    later = view.render(state).astype(int)
    changed = np.abs(first - later).sum(axis=-1) > 30
    assert changed.mean() > 0.005


def test_same_frame_renders_the_same(view, state):
    assert np.array_equal(view.render(state), view.render(state))


def test_shadow_darkens_the_floor(view, state):
    lit = view.render(state).astype(int)
    state.display.shadows = False
    unshadowed = view.render(state).astype(int)
    darker = (unshadowed - lit).sum(axis=-1) > 45
    assert darker.mean() > 0.002, "switching shadows off brightens some floor pixels"
    assert not (lit - unshadowed > 2).any(), "the shadow only darkens"


def test_shadow_lies_under_the_feet(view, state):
    """The planar shadow starts where a foot touches the floor, along the light."""
    lit = view.render(state).astype(int)
    state.display.shadows = False
    unshadowed = view.render(state).astype(int)
    darker = (unshadowed - lit).sum(axis=-1) > 45
    _, end = state.scene.display_points(state.posture())
    lowest = end[np.argmin(end[:, 1])]
    floor = state.floor_height()
    on_floor = lowest - LIGHT_DIRECTION * (lowest[1] - floor) / LIGHT_DIRECTION[1]
    x, y = np.round(state.camera.project(on_floor[None], SIZE)[0]).astype(int)
    assert darker[y - 6 : y + 7, x - 6 : x + 7].any(), f"no shadow near the lowest foot ({x}, {y})"
    ys, xs = np.nonzero(darker)
    away = LIGHT_DIRECTION * [-1, 0, -1]  # the shadow falls away from the light
    far = state.camera.project((on_floor + away)[None], SIZE)[0] - [x, y]
    assert ((np.c_[xs, ys] - [x, y]) @ far > 0).mean() > 0.8, "the shadow falls away from the light"


def test_overlapping_parts_do_not_darken_twice(view, state):
    """Each shadow pixel is the floor without the sun, never darker (MIN blending)."""
    lit = view.render(state).astype(int)
    state.display.shadows = False
    unshadowed = view.render(state).astype(int)
    darker = (unshadowed - lit).sum(axis=-1) > 45
    # Fully shadowed floor: sqrt(albedo * sky ambient), about 0.25 on a grid line.
    assert lit[darker].min() >= 0.22 * 255


def test_grid_lines_on_the_floor(view, state):
    with_grid = view.render(state).astype(int)
    state.display.grid = False
    plain = view.render(state).astype(int)
    lines = (plain - with_grid).sum(axis=-1) > 30
    assert lines[SIZE[1] // 2 :].mean() > 0.03, "grid lines darken the floor"
    assert not lines[: SIZE[1] // 4].any(), "no grid in the sky"


def test_msaa_image_matches_the_plain_one(view, state):
    """4x MSAA goes through a multisampled target and a resolve; same scene, smoother edges."""
    plain = view.render(state).astype(int)
    smooth_view = OffscreenView(SIZE, view.ctx, samples=4)
    smooth = smooth_view.render(state).astype(int)
    assert smooth_view.renderer.samples == 4
    assert np.abs(plain - smooth).mean() < 3
    assert (warm(plain) == warm(smooth)).mean() > 0.98


def pass_names(view: OffscreenView, state: ViewerState) -> list[str]:
    """Draw ``state`` through ``view``'s renderer pass by pass; the passes' names."""
    steps = view.renderer.passes(state.camera, view.target, state.display)
    for _, draw in steps:
        draw()
    return [name for name, _ in steps]


@pytest.mark.parametrize("samples", [0, 4])
def test_still_view_copies_sky_and_floor_from_the_cache_pixel_for_pixel(view, state, samples):
    """Once the view holds still for two frames the backdrop comes from its cache: same image."""
    still = OffscreenView(SIZE, view.ctx, samples=samples)  # shares the context: no release
    drawn, cached, copied = (still.render(state) for _ in range(3))
    assert np.array_equal(drawn, cached) and np.array_equal(drawn, copied)
    names = pass_names(still, state)
    assert "sky and floor from the cache" in names and "floor" not in names
    # The skeleton still changes over the cached backdrop, as a fresh renderer draws it.
    state.display.joints = False
    over_cache = still.render(state)
    fresh = OffscreenView(SIZE, view.ctx, samples=samples)
    assert np.array_equal(over_cache, fresh.render(state))
    assert not np.array_equal(over_cache, copied)


def test_moving_view_draws_sky_and_floor_every_frame(view, state):
    """An orbiting camera never pays for caching the backdrop."""
    for _ in range(3):
        state.camera.yaw += 0.05
        names = pass_names(view, state)
        assert "floor" in names and "sky" in names
        assert not any("cache" in name for name in names)


def test_floor_holds_still_while_a_hand_moves(view, state):
    """The floor follows the root in steps, not the reach of a dragged hand."""
    renderer = view.renderer
    start, end = state.scene.display_points(state.posture())
    radii = state.scene.bone_radius, state.scene.joint_radius
    renderer.update_pose(start, end, *radii, 0.0)
    placement = renderer.floor_placement()
    outermost = np.argmax(end[:, 0])  # a hand or a foot: moving it moves the bounds
    for step in range(1, 6):
        moved = end.copy()
        moved[outermost] += [0.01 * step, 0.0, 0.0]  # up to 5 cm further out
        renderer.update_pose(start, moved, *radii, 0.0)
        assert renderer.floor_placement() == placement
    walked = end + [1.0, 0.0, 0.0]
    renderer.update_pose(start, walked, *radii, 0.0)
    x, z, extent = renderer.floor_placement()
    assert (x - placement[0], z, extent) == pytest.approx((1.0, placement[1], placement[2]))


def test_resize(view, state):
    view.resize((200, 150))
    try:
        image = view.render(state)
        assert image.shape == (150, 200, 3)
        assert warm(image).any()
    finally:
        view.resize(SIZE)
    assert view.render(state).shape == (SIZE[1], SIZE[0], 3)


def test_rest_posture_without_motion(view):
    state = ViewerState()
    switch_scene(state, load_files([sample("01.asf")], None), "test")
    frame_camera(state)
    assert state.num_frames() == 0
    assert warm(view.render(state)).mean() > 0.002


def test_headless_command_writes_png(tmp_path):
    out = tmp_path / "shot.png"
    args = ["--headless", "--screenshot", str(out), "--size", "160x120", "--frame", "5"]
    args += [str(sample("skeleton.asf")), str(sample("walk.amc"))]
    result = subprocess.run(
        [sys.executable, "-m", "viewer", *args], cwd=REPO, capture_output=True, text=True
    )
    if "egl" in result.stderr.lower() and result.returncode:
        pytest.skip(f"no EGL: {result.stderr[-300:]}")
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out).convert("RGB"))
    assert image.shape == (120, 160, 3)
    assert warm(image).any()


def test_headless_command_reports_bad_file(tmp_path):
    bad = tmp_path / "bad.asf"
    bad.write_text(":version 1.10\n:units\n  mass 1\n:root\n  order TX TY TZ RX RY RZ\n  junk\n")
    out = tmp_path / "shot.png"
    result = subprocess.run(
        [sys.executable, "-m", "viewer", "--headless", "--screenshot", str(out), str(bad)],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert f"{bad}:" in result.stderr
    assert not out.exists()


def test_headless_command_uses_bundled_assets_by_default(tmp_path):
    if not (REPO / "assets" / "skeleton.asf").is_file():
        pytest.skip("the project's assets/ are not generated yet")
    out = tmp_path / "default.png"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "viewer",
            "--headless",
            "--screenshot",
            str(out),
            "--size",
            "160x120",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert warm(np.asarray(Image.open(out).convert("RGB"))).any()
