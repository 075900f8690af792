"""Interactive IK without a window: picking rays, the IK session, baking, saving, the trace."""

from __future__ import annotations

import shutil
from dataclasses import replace

import numpy as np
import pytest

from kinematics import IKOptions, forward_kinematics, read_amc, read_asf
from kinematics.ik.reference import character_frame, from_character, to_character
from viewer.app import build_parser, main
from viewer.edit.bake_save import bake_selected, default_save_name, save_motion, save_selected
from viewer.edit.commands import add_target, remove_target, switch_scene
from viewer.model.camera import OrbitCamera
from viewer.model.ik_session import IKSession
from viewer.model.presets import presets
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import bone_colors, markers, update_ik
from viewer.render.picking import cursor_ray, drag_point, pick_sphere, ray_plane
from viewer.trace import frame_record


@pytest.fixture
def rest_state(assets) -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "rest.amc"], None), "opened")
    state.playback.playing = False
    return state


def effector_of(state: ViewerState, index: int = 0) -> np.ndarray:
    target = state.ik.targets[index]
    posture = state.shown_posture()
    return forward_kinematics(state.scene.skeleton, posture).end[target.chain.effector_index]


# -- rays ---------------------------------------------------------------------


@pytest.mark.parametrize("shift", [0.0, 0.3])
def test_cursor_ray_passes_through_the_projected_point(shift):
    camera = OrbitCamera(target=np.array([0.2, 1.0, -0.3]), distance=3.0, center_shift=shift)
    point = np.array([0.5, 1.3, 0.1])
    size = (900, 600)
    cursor = camera.project(point[None], size)[0]
    origin, direction = cursor_ray(camera, cursor, size)
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    along = np.dot(point - origin, direction)
    assert along > 0
    np.testing.assert_allclose(origin + along * direction, point, atol=1e-9)


def test_ray_plane_hits_and_misses():
    hit = ray_plane(np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([1, 2, -5.0]), np.eye(3)[2])
    np.testing.assert_allclose(hit, [0, 0, -5])
    assert ray_plane(np.zeros(3), np.eye(3)[0], np.array([0, 0, -5.0]), np.eye(3)[2]) is None
    assert ray_plane(np.zeros(3), np.eye(3)[2], np.array([0, 0, -5.0]), np.eye(3)[2]) is None


def test_pick_sphere_takes_the_nearest_hit_and_misses_outside():
    centres = np.array([[0, 0, -5.0], [0, 0, -2.0], [1.0, 0, -3.0]])
    direction = np.array([0.0, 0.0, -1.0])
    assert pick_sphere(np.zeros(3), direction, centres, 0.1) == 1
    assert pick_sphere(np.array([0.95, 0, 0]), direction, centres, 0.1) == 2
    assert pick_sphere(np.array([0.5, 0, 0]), direction, centres, 0.1) is None
    assert pick_sphere(np.zeros(3), -direction, centres, 0.1) is None
    assert pick_sphere(np.zeros(3), direction, np.zeros((0, 3)), 0.1) is None


def test_drag_point_stays_in_the_camera_facing_plane_under_the_cursor():
    camera = OrbitCamera(target=np.array([0.0, 1.0, 0.0]), distance=4.0)
    through = np.array([0.3, 1.2, 0.2])
    size = (800, 600)
    start = camera.project(through[None], size)[0]
    moved = drag_point(camera, (start[0] + 40, start[1] - 25), size, through)
    assert np.dot(moved - through, camera.forward()) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(camera.project(moved[None], size)[0], start + [40, -25], atol=1e-6)
    np.testing.assert_allclose(drag_point(camera, tuple(start), size, through), through, atol=1e-9)


# -- the IK session -----------------------------------------------------------


def test_presets_are_chains_of_the_default_skeleton(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    session = IKSession()
    posture = read_amc(assets / "rest.amc", skeleton).posture(0)
    chains = presets(skeleton)
    assert len(chains) == 7
    for text in chains.values():
        session.add(skeleton, text, posture)
    assert [t.name for t in session.targets] == [text.split("@")[0] for text in chains.values()]
    colors = {tuple(t.color) for t in session.targets}
    assert len(colors) == len(session.targets), "every target has its own colour"


def test_add_rejects_bad_chains(rest_state):
    skeleton = rest_state.scene.skeleton
    with pytest.raises(ValueError):
        rest_state.ik.add(skeleton, "lhand:lhumerus", rest_state.posture())
    with pytest.raises(ValueError):
        rest_state.ik.add(skeleton, "nobone:lhand", rest_state.posture())
    assert not rest_state.ik.targets


def test_target_starts_on_effector_and_solving_follows_it(rest_state):
    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = ik.add(skeleton, "lhumerus:lhand", rest_state.posture())
    np.testing.assert_allclose(target.position, effector_of(rest_state))
    update_ik(rest_state)
    assert target.result.iterations == 0 and target.error() < ik.options.epsilon
    before = rest_state.shown_posture().angles.copy()
    for _ in range(5):  # a drag: the target moves a little every frame
        target.position = target.position + [0.2, 0.3, 0.0]
        update_ik(rest_state)
        assert target.result.converged
        assert np.linalg.norm(effector_of(rest_state) - target.position) < ik.options.epsilon
    assert not np.allclose(rest_state.shown_posture().angles, before)
    np.testing.assert_array_equal(
        rest_state.posture().angles, rest_state.scene.motions[0].motion.angles[0]
    )


def test_unreachable_target_with_revert_keeps_the_posture(rest_state):
    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = ik.add(skeleton, "lhumerus:lhand", rest_state.posture())
    target.position = target.position + [1.0, 0.5, 0.0]
    update_ik(rest_state)
    solved = rest_state.shown_posture().angles.copy()
    target.position = target.position + [0.0, 30.0, 0.0]
    update_ik(rest_state)
    assert not target.result.converged and target.error() > 20
    np.testing.assert_array_equal(rest_state.shown_posture().angles, solved)
    ik.options = replace(ik.options, on_failure="keep")
    update_ik(rest_state)
    assert not target.result.converged
    assert not np.array_equal(rest_state.shown_posture().angles, solved)


def test_same_inputs_are_not_solved_again(rest_state, monkeypatch):
    import viewer.model.ik_session as session_module

    calls = []
    real = session_module.IKSolve
    monkeypatch.setattr(session_module, "IKSolve", lambda *a, **k: calls.append(1) or real(*a, **k))
    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = ik.add(skeleton, "lhumerus:lhand", rest_state.posture())
    target.position = target.position + [0.0, 30.0, 0.0]  # far out of reach
    for _ in range(3):
        update_ik(rest_state)
    assert len(calls) == 1  # reverted: the next start posture is the same, so is the answer
    assert not target.result.converged
    target.position = target.position - [0.0, 29.0, 0.0]
    update_ik(rest_state)
    ik.options = replace(ik.options, step=0.2)
    update_ik(rest_state)
    assert len(calls) == 3


def test_several_chains_solve_together_and_remove(rest_state):
    ik = rest_state.ik
    left = add_target(rest_state, "lhumerus:lhand")
    right = add_target(rest_state, "rhumerus:rhand")
    assert rest_state.ik_controls.selected_target == 1
    left.position = left.position + [0.5, 1.0, 0.5]
    right.position = right.position + [-0.5, 1.0, 0.5]
    update_ik(rest_state)
    assert left.result is right.result and left.result.converged
    assert left.result.effectors.shape == (2, 3)
    for index in range(2):
        error = np.linalg.norm(effector_of(rest_state, index) - ik.targets[index].position)
        assert error < ik.options.epsilon
    remove_target(rest_state, 0)
    assert [t.name for t in ik.targets] == ["rhumerus:rhand"]
    assert rest_state.ik_controls.selected_target == 0
    remove_target(rest_state, 0)
    assert not ik.active() and rest_state.shown_posture() is not None


def test_reset_posture_and_target_to_effector(rest_state):
    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = ik.add(skeleton, "lhumerus:lhand", rest_state.posture())
    start = target.position.copy()
    target.position = start + [100.0, 0, 0]
    ik.options = replace(ik.options, on_failure="keep")
    update_ik(rest_state)
    ik.target_to_effector(0)
    np.testing.assert_allclose(target.position, target.effector())
    ik.reset_posture(skeleton, rest_state.posture())
    np.testing.assert_allclose(target.position, start)
    update_ik(rest_state)
    np.testing.assert_allclose(rest_state.shown_posture().angles, rest_state.posture().angles)


def test_parameters_reach_the_solver(rest_state):
    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = ik.add(skeleton, "lhumerus:lhand", rest_state.posture())
    target.position = target.position + [1.0, 1.0, 0.0]
    ik.options = IKOptions(epsilon=0.05, solver="dls", limits="off")
    update_ik(rest_state)
    assert ik.used == IKOptions(epsilon=0.05, solver="dls", limits="off")
    errors = ik.last.errors
    assert errors[-1] < 0.05 <= errors[-2]


def test_markers_and_chain_tint(rest_state):
    ik = rest_state.ik
    target = ik.add(rest_state.scene.skeleton, "lhumerus:lhand", rest_state.posture())
    update_ik(rest_state)
    points = rest_state.scene.display_points(rest_state.shown_posture())
    centre, radius, color = markers(rest_state, points)
    assert centre.shape == (2, 3) and radius.shape == (2,) and color.shape == (2, 3)
    np.testing.assert_allclose(centre[0], target.position * rest_state.scene.scale)
    plain = radius[0]
    rest_state.ik_controls.hovered = 0
    lit_centre, lit_radius, lit_color = markers(rest_state, points)
    assert lit_radius[0] > plain and (lit_color[0] >= color[0]).all()
    tint = bone_colors(rest_state)
    assert not np.allclose(tint[target.chain.bones], tint[0])


# -- IK over a motion, bake and save ------------------------------------------


def walk_state(assets) -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "walk.amc"], None), "opened")
    return state


def test_ik_over_playback_keeps_the_hand_fixed_in_the_world(assets):
    state = walk_state(assets)
    ik = state.ik
    target = ik.add(state.scene.skeleton, "lclavicle:lhand@world", state.posture())
    fixed = target.position.copy()
    frame_rate = state.frame_rate()
    moved = []
    for _ in range(8):  # the walking body carries the shoulder out of reach after 10 frames
        state.playback.advance(1.0 / frame_rate, frame_rate, state.num_frames())
        update_ik(state)
        moved.append(state.posture().root_translation.copy())
        assert target.result.converged
        np.testing.assert_allclose(target.position, fixed)
        assert np.linalg.norm(effector_of(state) - fixed) < ik.options.epsilon
    assert state.playback.frame == 8
    assert np.linalg.norm(moved[-1] - moved[0]) > 1.0, "the body moved under the fixed hand"


def test_a_hand_following_the_character_walks_along(assets):
    state = walk_state(assets)
    ik, skeleton = state.ik, state.scene.skeleton
    target = add_target(state, "lclavicle:lhand")
    assert target.reference == "character"
    foot = add_target(state, "rfemur:rfoot")
    assert foot.reference == "world" and foot.orientation == "hold", "a planted foot stays flat"
    remove_target(state, 1)
    raised = target.position + [0.0, 1.0, 0.0]
    target.position = raised.copy()
    update_ik(state)
    anchor = to_character(raised, character_frame(skeleton, state.posture()))
    frame_rate = state.frame_rate()
    for _ in range(40):
        state.playback.advance(1.0 / frame_rate, frame_rate, state.num_frames())
        update_ik(state)
        expected = from_character(anchor, character_frame(skeleton, state.posture()))
        np.testing.assert_allclose(target.position, expected, atol=1e-9)
        assert np.linalg.norm(effector_of(state) - expected) < ik.options.epsilon
    assert np.linalg.norm(target.position - raised) > 1.0, "the target went along"
    target.set_reference("world")
    held = target.position.copy()
    state.playback.advance(5.0 / frame_rate, frame_rate, state.num_frames())
    update_ik(state)
    np.testing.assert_allclose(target.position, held)


def test_bake_writes_the_range_and_leaves_the_rest(assets):
    state = walk_state(assets)
    ik, skeleton = state.ik, state.scene.skeleton
    motion = state.motion().motion
    target = ik.add(skeleton, "lclavicle:lhand@world", state.posture())
    target.position = target.position + [0.0, 1.0, 0.0]
    result = ik.bake(skeleton, motion, 2, 6, 0)
    baked = result.motion
    assert result.failed == 0 and baked is not motion
    assert result.frames.tolist() == [2, 3, 4, 5, 6] and result.converged.all()
    changed = np.flatnonzero(
        [not np.array_equal(baked.angles[f], motion.angles[f]) for f in range(10)]
    )
    assert changed.tolist() == [2, 3, 4, 5, 6]
    for frame in changed:
        end = forward_kinematics(skeleton, baked.posture(frame)).end[target.chain.effector_index]
        assert np.linalg.norm(end - target.position) < ik.options.epsilon


def test_bake_save_and_reload_next_to_the_motion(assets, tmp_path, monkeypatch):
    folder = tmp_path / "motions"
    folder.mkdir()
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(assets / name, folder / name)
    monkeypatch.chdir(tmp_path)
    state = walk_state(folder)
    ik = state.ik
    assert not save_selected(state) and state.message_is_error
    assert "bake" in state.messages["bake"].text and not list(folder.glob("*-ik.amc"))
    target = ik.add(state.scene.skeleton, "lhumerus:lhand", state.posture())
    target.position = target.position + [0.5, 1.0, 0.0]
    state.ik_controls.bake_range = [1, 4]
    bake_selected(state)
    assert state.unsaved() == ["walk.amc"]
    loaded = state.motion()
    assert save_motion(state, loaded) and not state.unsaved()
    path = folder / default_save_name("walk.amc")
    assert state.message == f"saved {path}" and state.messages["bake"].text == state.message
    again = read_amc(path, state.scene.skeleton)
    assert again.num_frames == loaded.motion.num_frames
    np.testing.assert_allclose(again.angles, loaded.motion.angles, atol=1e-12)
    np.testing.assert_allclose(again.translation, loaded.motion.translation, atol=1e-12)


def test_save_failure_is_reported_and_keeps_the_changes(assets, tmp_path):
    state = walk_state(assets)
    state.ik.add(state.scene.skeleton, "lhumerus:lhand", state.posture())
    bake_selected(state)
    state.ik_controls.save_path = str(tmp_path / "missing" / "folder" / "out.amc")
    assert not save_motion(state, state.motion())
    assert state.message_is_error and state.unsaved() == ["walk.amc"]


def test_opening_another_skeleton_drops_the_targets(assets, rest_state):
    rest_state.ik.add(rest_state.scene.skeleton, "lhumerus:lhand", rest_state.posture())
    switch_scene(rest_state, load_files([assets / "wave.amc"], rest_state.scene), "opened")
    assert len(rest_state.ik.targets) == 1
    switch_scene(rest_state, load_files([assets / "skeleton.asf"], rest_state.scene), "opened")
    assert not rest_state.ik.targets


# -- trace and command line ---------------------------------------------------


def test_trace_record_has_the_ik_fields(rest_state):
    ik = rest_state.ik
    target = ik.add(rest_state.scene.skeleton, "lhumerus:lhand", rest_state.posture())
    target.position = target.position + [0.3, 0.3, 0.0]
    update_ik(rest_state)
    record = frame_record(rest_state, (800, 600), {"bake": [1.0, 2.0, 3.0, 4.0]})
    assert {"frame", "fps", "playing", "dragging", "targets", "camera", "message"} <= set(record)
    assert record["dragging"] is False and record["widgets"] == {"bake": [1.0, 2.0, 3.0, 4.0]}
    for key in (
        "solver",
        "step",
        "epsilon",
        "max_iterations",
        "damping",
        "limits",
        "on_failure",
        "restarts",
    ):
        assert key in record["ik"]
    (entry,) = record["targets"]
    assert entry["chain"] == "lhumerus:lhand" and entry["converged"]
    assert entry["iterations"] > 0 and entry["error"] < ik.options.epsilon
    pixels = rest_state.camera.project(target.position[None] * rest_state.scene.scale, (800, 600))
    np.testing.assert_allclose(entry["target_screen"], pixels[0], atol=0.01)
    np.testing.assert_allclose(entry["effector"], target.position, atol=ik.options.epsilon)


def test_command_line_chain_and_target(assets, tmp_path):
    parser = build_parser()
    args = parser.parse_args(
        ["--chain", "lhumerus:lhand", "--chain", "rfemur:rfoot", "--target", "1,2,3"]
    )
    assert args.chain == ["lhumerus:lhand", "rfemur:rfoot"] and args.target == [[1.0, 2.0, 3.0]]
    with pytest.raises(SystemExit):
        parser.parse_args(["--target", "1,2"])
    shot = tmp_path / "ik.png"
    files = [str(assets / "skeleton.asf"), str(assets / "rest.amc")]
    assert main(["--chain", "nobone:lhand", "--headless", "--screenshot", str(shot), *files]) == 2
    assert main(["--chain", "a:b", "--chain", "c", "--headless", "--screenshot", str(shot)]) == 2


def test_headless_image_shows_the_target_sphere(assets, tmp_path):
    shot = tmp_path / "ik.png"
    files = [str(assets / "skeleton.asf"), str(assets / "rest.amc")]
    args = ["--chain", "lhumerus:lhand", "--target", "9,17,8", "--size", "480x360"]
    assert main([*args, "--headless", "--screenshot", str(shot), *files]) == 0
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    sky_blue = (pixels[..., 2] > 150) & (pixels[..., 1] > 120) & (pixels[..., 0] < 120)
    assert sky_blue.sum() > 30, "the first target's sky-blue sphere is drawn"


def test_a_refused_solve_switches_ik_off_with_a_message(rest_state):
    target = rest_state.ik.add(rest_state.scene.skeleton, "lhumerus:lhand", rest_state.posture())
    target.position = np.array([np.nan, 0.0, 0.0])
    update_ik(rest_state)
    assert not rest_state.ik.enabled and rest_state.message_is_error
    assert rest_state.message.startswith("IK switched off")


def test_a_long_solve_goes_on_over_frames_and_ends_as_one_call(rest_state):
    from kinematics import solve_ik

    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = add_target(rest_state, "lowerback:rfingers@world")
    target.position = target.position + [0.0, 40.0, 0.0]  # out of reach: 1000 iterations
    start = ik.start_posture(rest_state.posture())
    direct = solve_ik(skeleton, start, ik.pairs(), **ik.options.arguments())
    frames = 0
    while True:
        update_ik(rest_state, budget=1e-4)  # far less than the solve needs
        frames += 1
        if not ik.solving:
            break
        assert rest_state.message == "" or not rest_state.message_is_error
        shown = rest_state.shown_posture()
        assert shown is not ik.solution and np.isfinite(shown.angles).all()
        assert ik.last is None or ik.last.iterations == 0
    assert frames > 3, "the solve was spread over frames"
    result = target.result
    assert (result.iterations, result.restarts, result.converged) == (
        direct.iterations,
        direct.restarts,
        direct.converged,
    )
    np.testing.assert_array_equal(ik.solution.angles, direct.posture.angles)
    np.testing.assert_array_equal(result.errors, direct.errors)
    update_ik(rest_state, budget=1e-4)
    assert not ik.solving, "the same inputs are not solved again"


def test_orientation_hold_and_free_reach_the_solver(rest_state):
    from kinematics import Target

    ik, skeleton = rest_state.ik, rest_state.scene.skeleton
    target = add_target(rest_state, "lhumerus:lhand@world")
    assert target.orientation == "free" and target.goal() is target.position
    target.set_orientation("hold", skeleton, rest_state.shown_posture())
    hand = forward_kinematics(skeleton, rest_state.shown_posture()).rotation[
        target.chain.effector_index
    ]
    np.testing.assert_allclose(target.rotation, hand)
    assert isinstance(target.goal(), Target)
    target.position = target.position + [0.3, 0.3, 0.0]
    update_ik(rest_state)
    assert target.result.converged
    assert target.orientation_error() <= ik.options.angle_tolerance
    solved = forward_kinematics(skeleton, rest_state.shown_posture()).rotation[
        target.chain.effector_index
    ]
    angle = np.degrees(np.arccos(np.clip((np.trace(solved @ hand.T) - 1) / 2, -1, 1)))
    assert angle <= ik.options.angle_tolerance
    target.set_orientation("free", skeleton, rest_state.shown_posture())
    assert target.rotation is None and target.orientation_error() is None
    with pytest.raises(ValueError, match="orientation"):
        target.set_orientation("upright", skeleton, rest_state.shown_posture())
    foot = add_target(rest_state, "rfemur:rfoot")
    assert foot.orientation == "hold" and foot.rotation is not None


def test_a_held_orientation_turns_with_a_character_target(assets):
    state = walk_state(assets)
    skeleton = state.scene.skeleton
    target = add_target(state, "lclavicle:lhand")
    target.set_orientation("hold", skeleton, state.shown_posture())
    held = target.rotation.copy()
    start = character_frame(skeleton, state.posture())[0]
    frame_rate = state.frame_rate()
    state.playback.advance(30 / frame_rate, frame_rate, state.num_frames())
    update_ik(state)
    now = character_frame(skeleton, state.posture())[0]
    np.testing.assert_allclose(target.rotation, now @ start.T @ held, atol=1e-12)
