"""Full-body posing without a window: a joint dragged with the whole body, pins, balance, undo,
the sidecar, the trace and the command line."""

from __future__ import annotations

import shutil
from dataclasses import replace

import numpy as np
import pytest

from kinematics import forward_kinematics
from kinematics.edit.sidecar import read_pins, sidecar_path
from viewer.app import add_chains, build_parser, main
from viewer.edit.bake_save import bake_selected, save_motion
from viewer.edit.commands import add_target, remove_pin, switch_scene, toggle_pin
from viewer.edit.undo import begin_gesture, finish_gesture, redo, undo
from viewer.model.balance import balance_shape, convex_hull, within
from viewer.model.posing import body_center, foot_bones
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import update_ik
from viewer.trace import frame_record


@pytest.fixture
def rest_state(assets) -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "rest.amc"], None), "opened")
    state.playback.playing = False
    return state


def size_of(state: ViewerState) -> float:
    """The skeleton's size: the diagonal of its rest pose's bounding box, file units."""
    end = forward_kinematics(state.scene.skeleton, state.posture()).end
    return float(np.linalg.norm(end.max(axis=0) - end.min(axis=0)))


def pose_drag(state: ViewerState, bone: str, offset, frames: int = 12) -> None:
    """A joint drag as the mouse does it: press, moves solved frame by frame, release."""
    posing, skeleton = state.ik.posing, state.scene.skeleton
    begin_gesture(state, "pose", f"Pose {bone}")
    start = posing.start_drag(skeleton, state.shown_posture(), bone).position.copy()
    for frame in range(1, frames + 1):
        posing.move_drag(start + np.asarray(offset, dtype=float) * frame / frames)
        update_ik(state)
    for _ in range(20):  # the last position held until solved
        update_ik(state)
    posing.end_drag()
    finish_gesture(state, "pose")


def test_a_joint_dragged_without_a_chain_moves_the_body_and_the_feet_stay(rest_state):
    state, skeleton = rest_state, rest_state.scene.skeleton
    rest = forward_kinematics(skeleton, state.posture())
    hand = skeleton.bone_index("lhand")
    feet = [skeleton.bone_index(foot[0]) for foot in foot_bones(skeleton)]
    assert not state.ik.active()
    pose_drag(state, "lhand", (2.0, 3.0, 2.0))
    assert state.ik.active() and "IK switched off" not in state.message
    posed = forward_kinematics(skeleton, state.shown_posture())
    goal = rest.end[hand] + [2.0, 3.0, 2.0]
    assert np.linalg.norm(posed.end[hand] - goal) < state.ik.options.epsilon + 1e-9
    assert np.abs(posed.end[feet] - rest.end[feet]).max() < 1e-6 * size_of(state)
    turned = np.einsum("bij,bik->bjk", posed.rotation[feet], rest.rotation[feet])
    angles = np.degrees(np.arccos(np.clip((np.trace(turned, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert angles.max() < 1e-3
    assert not np.allclose(posed.end[0], rest.end[0]), "the hips moved too"
    assert [str(c) for c in state.ik.posing.posed] == ["root:lhand", "root:lfoot", "root:rfoot"]
    shown = state.shown_posture()
    update_ik(state)
    assert np.array_equal(state.shown_posture().angles, shown.angles), "the posture stays"
    assert state.history.undo_names == ["Pose lhand"]


def test_dragging_the_hips_down_with_balance_crouches_over_the_feet(rest_state):
    state, skeleton = rest_state, rest_state.scene.skeleton
    state.ik.posing.balance = True
    rest = forward_kinematics(skeleton, state.posture())
    femur, tibia = skeleton.bone_index("lfemur"), skeleton.bone_index("ltibia")
    leg = float(skeleton.length[femur] + skeleton.length[tibia])
    pose_drag(state, "root", (0.0, -0.25 * leg, 0.0))
    posed = forward_kinematics(skeleton, state.shown_posture())
    assert posed.end[0][1] == pytest.approx(rest.end[0][1] - 0.25 * leg, abs=2e-3)
    feet = [skeleton.bone_index(foot[0]) for foot in foot_bones(skeleton)]
    assert np.abs(posed.end[feet] - rest.end[feet]).max() < 1e-6 * size_of(state)
    knee = state.shown_posture().angles[tibia] - state.posture().angles[tibia]
    assert np.abs(knee).max() > 20.0, "the knees bent"
    moved = body_center(skeleton, posed) - body_center(skeleton, rest)
    assert np.hypot(moved[0], moved[2]) < 1e-3 * size_of(state), "the centre of mass stayed over"


def test_the_dragged_foot_is_free_and_a_pinned_joint_moves_with_its_pin(rest_state):
    state, skeleton, posing = rest_state, rest_state.scene.skeleton, rest_state.ik.posing
    drag = posing.start_drag(skeleton, state.posture(), "ltibia")  # the left ankle
    assert [held.bone for held in drag.feet] == ["rfoot"]
    posing.end_drag()
    posing.pin_feet = False
    assert posing.start_drag(skeleton, state.posture(), "lhand").feet == ()
    posing.end_drag()
    toggle_pin(state, "head")
    held = posing.pins[0].position.copy()
    pose_drag(state, "head", (0.0, 0.0, 1.5))
    np.testing.assert_allclose(posing.pins[0].position, held + [0.0, 0.0, 1.5])
    head = forward_kinematics(skeleton, state.shown_posture()).end[skeleton.bone_index("head")]
    assert np.linalg.norm(head - posing.pins[0].position) < state.ik.options.epsilon


def test_pinning_and_unpinning_are_steps_undone_and_redone(rest_state):
    state, posing = rest_state, rest_state.ik.posing
    toggle_pin(state, "head")
    toggle_pin(state, "lhand")
    assert [held.bone for held in posing.pins] == ["head", "lhand"]
    assert state.messages["pins"].text == "pinned lhand"
    remove_pin(state, 0)
    assert [held.bone for held in posing.pins] == ["lhand"]
    toggle_pin(state, "lhand")
    assert posing.pins == [] and state.messages["pins"].text == "unpinned lhand"
    assert state.history.undo_names == ["Pin head", "Pin lhand", "Unpin head", "Unpin lhand"]
    assert undo(state) and undo(state)
    assert [held.bone for held in posing.pins] == ["head", "lhand"]
    assert redo(state) and [held.bone for held in posing.pins] == ["lhand"]
    toggle_pin(state, "nose")
    assert state.messages["pins"].error and "nose" in state.messages["pins"].text


def test_a_joint_drag_is_one_step_and_undo_brings_the_posture_back(rest_state):
    state = rest_state
    pose_drag(state, "rhand", (-2.0, 2.0, 1.0))
    posed = state.shown_posture().angles.copy()
    assert not np.array_equal(posed, state.posture().angles)
    assert undo(state)
    update_ik(state)
    assert np.array_equal(state.shown_posture().angles, state.posture().angles)
    assert state.ik.posing.posed == ()
    assert redo(state)
    update_ik(state)
    assert np.array_equal(state.shown_posture().angles, posed)
    begin_gesture(state, "pose", "Pose head")  # a press and release in place is no step
    state.ik.posing.start_drag(state.scene.skeleton, state.shown_posture(), "head")
    update_ik(state)
    state.ik.posing.end_drag()
    finish_gesture(state, "pose")
    assert state.history.undo_names == ["Pose rhand"]


def test_pins_go_to_the_sidecar_and_come_back_with_the_motion(assets, tmp_path):
    for name in ("skeleton.asf", "rest.amc"):
        shutil.copy(assets / name, tmp_path / name)
    state = ViewerState()
    files = [tmp_path / "skeleton.asf", tmp_path / "rest.amc"]
    switch_scene(state, load_files(files, None), "opened")
    pose_drag(state, "lhand", (1.0, 1.0, 0.0))
    toggle_pin(state, "lhand")
    toggle_pin(state, "rfoot")
    assert save_motion(state, state.motion())
    saved = tmp_path / "rest-ik.amc"
    assert set(read_pins(sidecar_path(saved), state.scene.skeleton, state.motion().motion)) == {
        "lhand",
        "rfoot",
    }
    again = ViewerState()
    switch_scene(again, load_files([tmp_path / "skeleton.asf", saved], None), "opened")
    assert [held.bone for held in again.ik.posing.pins] == ["lhand", "rfoot"]
    for old, new in zip(state.ik.posing.pins, again.ik.posing.pins, strict=True):
        assert np.array_equal(old.position, new.position)
        assert np.array_equal(old.rotation, new.rotation)
    assert again.messages["pins"].text == "pinned lhand, rfoot as saved"


def test_the_trace_has_priorities_pin_drift_and_the_centre_of_mass(rest_state):
    state = rest_state
    add_target(state, "lhumerus:lhand")
    toggle_pin(state, "rfoot")
    state.ik.posing.balance = True
    update_ik(state)
    record = frame_record(state, (1280, 720))
    assert record["targets"][0]["priority"] == 2, "after the pins and the balance by default"
    posing = record["posing"]
    (pin,) = posing["pins"]
    assert pin["bone"] == "rfoot" and not pin["feet"] and pin["distance"] < 1e-9
    assert pin["angle"] < 1e-6 and len(pin["screen"]) == 2
    pose = forward_kinematics(state.scene.skeleton, state.shown_posture())
    np.testing.assert_allclose(
        posing["center_of_mass"], body_center(state.scene.skeleton, pose), atol=1e-5
    )
    shape = posing["balance_shape"]
    assert len(shape["support_screen"]) >= 3 and len(shape["screen"]) == 2
    assert set(posing["joints_screen"]) >= {"root", "lhand", "lfoot", "head"}
    assert "work_ms" in record


def test_the_support_polygon_is_the_hull_of_the_pinned_feet(rest_state):
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 0]], dtype=float)
    hull = convex_hull(square)
    assert len(hull) == 4 and within(hull, np.array([0.5, 0.2]))
    assert not within(hull, np.array([1.5, 0.2])) and not within(hull[:2], hull[0])
    state = rest_state
    floor = state.floor_height()
    both = balance_shape(state.scene, state.posture(), {"lfoot", "rfoot"}, floor)
    one = balance_shape(state.scene, state.posture(), {"lfoot"}, floor)
    assert len(both.support) == 4 and np.allclose(both.support[:, 1], floor)
    assert np.ptp(both.support[:, 0]) > 2 * np.ptp(one.support[:, 0])
    assert both.ground[1] == floor and both.ground[0] == both.center[0]


def test_the_command_line_sets_pins_priorities_translation_and_balance(assets):
    words = "--chain root:lhand --priority 2 --chain rhumerus:rhand --pin lfoot --pin rfoot"
    args = build_parser().parse_args([*words.split(), "--translate-root", "--balance"])
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "rest.amc"], None), "opened")
    add_chains(state, args)
    posing = state.ik.posing
    assert [t.priority for t in state.ik.targets] == [2, None]
    assert [held.bone for held in posing.pins] == ["lfoot", "rfoot"]
    assert posing.translate_root and posing.balance
    chains = [str(chain) for chain, _ in state.ik.pairs()]
    assert chains == ["root:lhand", "rhumerus:rhand", "root:lfoot", "root:rfoot"]
    assert state.ik.pairs()[0][0].translate and state.history.undo_names == []


@pytest.mark.parametrize(
    "args, message",
    [
        (["--chain", "root:lhand", "--priority", "1", "--priority", "2"], "but 2 --priority"),
        (["--pin", "tail"], "--pin tail: unknown bone 'tail'"),
        (["--priority", "-1"], "argument --priority: a priority is an integer 0 or more"),
    ],
)
def test_bad_posing_options_are_one_line_and_exit_2(assets, tmp_path, capsys, args, message):
    files = [str(assets / "skeleton.asf"), str(assets / "rest.amc")]
    try:
        status = main([*args, "--headless", "--screenshot", str(tmp_path / "a.png"), *files])
    except SystemExit as ended:  # argparse's own errors
        status = ended.code
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.splitlines()) == 1
    assert status == 2 and list(tmp_path.iterdir()) == []


def test_baking_holds_the_pins_and_a_refused_solve_is_reported(rest_state):
    state, skeleton = rest_state, rest_state.scene.skeleton
    toggle_pin(state, "lhand")
    held = state.ik.posing.pins[0]
    held.position = held.position + [0.0, 2.0, 1.0]  # the pin dragged up and forward
    state.ik_controls.bake_range = [1, 1]
    bake_selected(state)
    assert state.messages["bake"].text.startswith("baked IK into frames 1-1")
    hand = forward_kinematics(skeleton, state.motion().motion).end[0, skeleton.bone_index("lhand")]
    assert np.linalg.norm(hand - held.position) < state.ik.options.epsilon
    state.ik.options = replace(state.ik.options, solver="ccd")
    add_target(state, "lhumerus:lhand")  # a second level: the pin first
    bake_selected(state)
    assert state.messages["bake"].error and "could not bake" in state.messages["bake"].text


def test_a_pose_stays_on_its_frame_and_another_frame_shows_the_motion(assets):
    state = ViewerState()
    switch_scene(state, load_files([assets / "skeleton.asf", assets / "walk.amc"], None), "opened")
    state.playback.playing = False
    state.seek_number(40)
    pose_drag(state, "lhand", (1.0, 2.0, 0.0))
    posed = state.shown_posture().angles.copy()
    assert not np.array_equal(posed, state.posture().angles)
    state.playback.step(1, state.num_frames())
    update_ik(state)
    assert not state.ik.posing.here(state.posture())
    assert np.array_equal(state.shown_posture().angles, state.posture().angles)
    state.seek_number(40)
    update_ik(state)
    assert np.array_equal(state.shown_posture().angles, posed), "back on its own frame"
    state.seek_number(50)
    update_ik(state)
    assert undo(state) and redo(state), "the pose is a step still"
    state.seek_number(40)
    update_ik(state)
    assert np.array_equal(state.shown_posture().angles, posed), "redone on its own frame"
    state.seek_number(45)
    pose_drag(state, "rhand", (0.0, 1.0, 0.0))  # a pose of another frame lets the first go
    state.seek_number(40)
    update_ik(state)
    assert np.array_equal(state.shown_posture().angles, state.posture().angles)
