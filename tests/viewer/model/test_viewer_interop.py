"""BVH exports the viewer must show as they are: position channels on every joint, Z up.

Truebones and MakeHuman export every joint with ``Xposition Yposition
Zposition`` (often with ``OFFSET 0 0 0``); MakeHuman and Blender export Z up.
The files are the hand-made humanoid of ``bvh_humanoid.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from bvh_humanoid import HEIGHT, write_humanoid

import kinematics as k
from viewer.edit.commands import switch_scene
from viewer.model.figure import HUMAN_HEIGHT
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import frame_camera

WARMTH = 30  # red minus blue, 8-bit: the skeleton is orange, sky and floor are cool greys


def opened(*paths, up: str | None = None) -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files(list(paths), None, up), "opened")
    state.playback.playing = False
    return state


@pytest.fixture
def positioned(tmp_path):
    """The humanoid with position channels on every joint and every OFFSET 0 0 0."""
    return write_humanoid(tmp_path, "truebones.bvh", positions=True)


def joint_segments(skeleton: k.Skeleton) -> list[tuple[int, int]]:
    """(parent joint, joint) index pairs of ``skeleton.joint_names``, End Sites included."""
    start = {int(b): j for j, (b, at) in enumerate(skeleton.joint_points) if at == 0}
    pairs = []
    for j, (bone, at) in enumerate(skeleton.joint_points.tolist()):
        if at == 1:
            while skeleton.helper[bone]:
                bone = int(skeleton.parent[bone])
            pairs.append((start[bone], j))
        elif bone != 0:
            pairs.append((start[skeleton.visible_parent(bone)], j))
    return pairs


def test_joints_with_position_channels_are_joined_by_bones(positioned):
    state = opened(positioned)
    scene, posture = state.scene, state.posture()
    skeleton = scene.skeleton
    assert not skeleton.length[~skeleton.end_site].any(), "the channels place every joint"
    joints = scene.to_display(k.joint_positions(skeleton, posture))
    drawn = scene.segments(scene.display_points(posture))
    lengths = np.linalg.norm(drawn.end - drawn.start, axis=-1)
    shown = [(s, e) for s, e, n in zip(drawn.start, drawn.end, lengths, strict=True) if n > 1e-9]
    pairs = joint_segments(skeleton)
    assert len(shown) == len(pairs)
    for parent, joint in pairs:
        distance = np.linalg.norm(joints[joint] - joints[parent])
        assert distance > 0.01
        assert any(
            np.allclose(s, joints[parent], atol=1e-9) and np.allclose(e, joints[joint], atol=1e-9)
            for s, e in shown
        ), f"no bone from {skeleton.joint_names[parent]} to {skeleton.joint_names[joint]}"
    assert len(drawn.radius) == len(drawn.joint_radius) == len(drawn.start)
    assert (drawn.radius > 0).all()


def test_a_file_with_zero_offsets_is_shown_human_sized(positioned):
    scene = opened(positioned).scene
    assert scene.scale * 100 * HEIGHT == pytest.approx(HUMAN_HEIGHT, rel=0.05)


def test_the_position_channel_bones_render(positioned):
    pytest.importorskip("moderngl")
    from viewer.render.headless import OffscreenView, create_offscreen_context

    try:
        ctx = create_offscreen_context()
    except Exception as error:  # no EGL driver on this machine
        pytest.skip(f"no offscreen OpenGL context: {error}")
    view = OffscreenView((320, 240), ctx)
    try:
        state = opened(positioned)
        frame_camera(state)
        image = view.render(state).astype(int)
        scene, posture = state.scene, state.posture()
        joints = scene.to_display(k.joint_positions(scene.skeleton, posture))
        names = scene.skeleton.joint_names
        # Midpoints of the thigh and the upper arm: only a bone is drawn there, no joint.
        for parent, child in [
            ("mixamorig:LeftLeg", "mixamorig:LeftFoot"),
            ("mixamorig:LeftArm", "mixamorig:LeftForeArm"),
        ]:
            middle = (joints[names.index(parent)] + joints[names.index(child)]) / 2
            x, y = np.round(state.camera.project(middle[None], (320, 240))[0]).astype(int)
            patch = image[y - 1 : y + 2, x - 1 : x + 2]
            assert (patch[..., 0] - patch[..., 2] > WARMTH).any(), (
                f"no bone from {parent} to {child}"
            )
    finally:
        view.release()


# -- the up axis ----------------------------------------------------------------

Z_UP_NOTE = "Z-up file: shown with z up (--up y to override)"


@pytest.mark.parametrize("positions", [False, True], ids=["offsets", "position-channels"])
def test_the_up_axis_is_found_from_the_rest_pose(tmp_path, positions):
    for up in ("y", "z"):
        path = write_humanoid(tmp_path, f"{up}.bvh", up=up, positions=positions)
        skeleton, motion = k.read_bvh(path)
        assert k.up_axis(skeleton, motion.posture(0) if positions else None) == up


def test_cmu_and_bundled_skeletons_are_y_up(mocap, assets):
    for path in (mocap / "01.asf", mocap / "skeleton.asf", assets / "skeleton.asf"):
        assert k.up_axis(k.read_asf(path)) == "y"
    state = opened(mocap / "01.asf", mocap / "01_01.amc")
    assert state.scene.up == "y" and Z_UP_NOTE not in state.message


def test_a_z_up_file_opens_standing_and_says_so(tmp_path):
    path = write_humanoid(tmp_path, "makehuman.bvh", up="z")
    standing = opened(path)
    assert standing.scene.up == "z" and standing.scene.up_note == Z_UP_NOTE
    end = standing.scene.display_points(standing.motion().motion.posture(1)).end
    assert np.ptp(end[:, 1]) > 1.5, "it stands"
    lying = opened(path, up="y")
    assert lying.scene.up == "y" and not lying.scene.up_note
    upright = opened(write_humanoid(tmp_path, "y.bvh"))
    assert upright.scene.up == "y" and not upright.scene.up_note


def test_the_view_panel_choice_holds_for_the_files_opened_after(tmp_path):
    path = write_humanoid(tmp_path, "z.bvh", up="z")
    state = opened(path)
    state.scene = state.scene.with_up("y")  # the View panel's "Y up"
    assert not state.scene.up_note
    again = load_files([write_humanoid(tmp_path, "other.bvh", up="z", scheme="cmu")], state.scene)
    assert again.up == "y"


def test_the_command_line_says_a_file_is_z_up(tmp_path, capsys):
    from viewer.app import initial_state, main

    path = write_humanoid(tmp_path, "z.bvh", up="z")
    state = initial_state([path])
    assert state.scene.up == "z" and Z_UP_NOTE in state.messages["files"].text
    assert initial_state([path], up="y").scene.up == "y"
    pytest.importorskip("moderngl")
    out = tmp_path / "shot.png"
    try:
        code = main(["--headless", "--screenshot", str(out), "--size", "200x150", str(path)])
    except Exception as error:  # no EGL driver on this machine
        pytest.skip(f"no offscreen OpenGL context: {error}")
    assert code == 0
    assert Z_UP_NOTE in capsys.readouterr().err
    main(["--headless", "--screenshot", str(out), "--size", "200x150", "--up", "z", str(path)])
    assert Z_UP_NOTE not in capsys.readouterr().err
