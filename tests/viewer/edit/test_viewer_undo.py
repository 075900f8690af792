"""The viewer's one undo history without a window: chains, target drags, gizmo turns, opens."""

from __future__ import annotations

import shutil

import numpy as np

from kinematics.core.rotations import euler_rotation
from viewer.edit import motion_document
from viewer.edit.bake_save import bake_selected, save_selected
from viewer.edit.commands import add_target, change_targets, open_scene, remove_target, switch_scene
from viewer.edit.undo import begin_gesture, finish_gesture, redo, travel_to, undo
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import update_ik

CHAIN = "lhumerus:lhand"


def open_state(folder, motion="walk.amc") -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files([folder / "skeleton.asf", folder / motion], None), "opened")
    state.playback.playing = False
    return state


def with_chain(folder) -> ViewerState:
    """The walk opened, the lhand chain added as a world target and solved once."""
    state = open_state(folder)
    add_target(state, f"{CHAIN}@world")
    update_ik(state)
    return state


def open_beside(state: ViewerState, *paths) -> None:
    """What the window does with dropped or picked files."""
    names = ", ".join(path.name for path in paths)
    open_scene(state, load_files(list(paths), state.scene), f"opened {names}", f"Open {names}")


def drag(state: ViewerState, index: int, offset, source: str = "drag", frames: int = 3) -> None:
    """A drag as the mouse does it: a press, moves solved frame by frame, a release."""
    target = state.ik.targets[index]
    begin_gesture(state, source, f"Move target {target.chain.effector}")
    for _ in range(frames):
        target.position = target.position + np.asarray(offset) / frames
        update_ik(state)
    finish_gesture(state, source)


def turn(state: ViewerState, index: int, degrees) -> None:
    """A gizmo turn: the orientation becomes "set", moved over two frames, one step."""
    target = state.ik.targets[index]
    begin_gesture(state, "gizmo", f"Rotate target {target.chain.effector}")
    for _ in range(2):
        target.orientation = "set"
        rotation = target.rotation if target.rotation is not None else np.eye(3)
        target.rotation = euler_rotation(np.asarray(degrees) / 2) @ rotation
        update_ik(state)
    finish_gesture(state, "gizmo")


def placed(target) -> bytes:
    """Where the target is put: in the world, or in the character's frame if it follows it
    (then its world point moves with the character, from frame to frame)."""
    if target.reference == "character" and target.anchor is not None:
        return target.anchor.tobytes()
    return target.position.tobytes()


def turned(target) -> bytes | None:
    """The target's rotation: in the world, or in the character's frame if it follows it
    (rounded: turning it with the heading from frame to frame is not exact)."""
    if target.rotation is None:
        return None
    if target.reference == "character" and target.frame is not None:
        return np.round(target.frame[0].T @ target.rotation, 10).tobytes()
    return target.rotation.tobytes()


def session(state: ViewerState) -> dict:
    """Everything an undo must give back, as plain comparable values."""
    solution = state.ik.solution
    motions = [] if state.scene is None else state.scene.motions
    return {
        "scene": id(state.scene),
        "motion_index": state.motion_index,
        "targets": [
            (
                t.name,
                t.reference,
                t.orientation,
                placed(t),
                turned(t),
            )
            for t in state.ik.targets
        ],
        "selected": state.ik_controls.selected_target,
        "solution": None
        if solution is None
        else (solution.angles.tobytes(), solution.translation.tobytes()),
        "motions": [
            (
                id(loaded),
                loaded.motion.angles.tobytes(),
                loaded.motion.translation.tobytes(),
                loaded.base.angles.tobytes(),
                loaded.edits,
            )
            for loaded in motions
        ],
    }


def test_undo_of_add_chain_drops_it_and_redo_brings_it_back(assets):
    state = open_state(assets)
    before = session(state)
    add_target(state, CHAIN)
    update_ik(state)
    added = session(state)
    assert state.history.undo_names == [f"Add chain {CHAIN}"]
    assert undo(state) and session(state) == before and not state.ik.targets
    assert state.messages["edit"].text == f"Undo Add chain {CHAIN}"
    assert redo(state) and session(state) == added


def test_undo_of_remove_chain_restores_its_target_exactly(assets):
    state = open_state(assets)
    add_target(state, "lowerback:head")
    target = add_target(state, f"{CHAIN}@character")
    target.set_orientation("hold", state.scene.skeleton, state.shown_posture())
    drag(state, 1, (2.0, 3.0, -1.0))
    turn(state, 1, (20.0, 0.0, 10.0))
    kept = state.ik.targets[1]
    position, rotation = kept.position.copy(), kept.rotation.copy()
    before = session(state)
    remove_target(state, 1)
    removed = session(state)
    assert state.history.undo_names[-1] == f"Remove chain {CHAIN}"
    assert [t.name for t in state.ik.targets] == ["lowerback:head"]
    assert undo(state) and session(state) == before
    back = state.ik.targets[1]
    assert back.reference == "character" and back.orientation == "set"
    assert np.array_equal(back.position, position) and np.array_equal(back.rotation, rotation)
    assert back is not kept, "a copy: later edits of the restored target keep the step intact"
    update_ik(state)
    assert session(state) == before, "the restored IK posture is the one shown before"
    assert redo(state) and session(state) == removed


def test_a_drag_is_one_step_that_restores_the_target_and_the_posture(assets):
    state = with_chain(assets)
    before = session(state)
    drag(state, 0, (3.0, 4.0, 0.0), frames=5)
    update_ik(state)
    after = session(state)
    assert state.history.undo_names == [f"Add chain {CHAIN}", "Move target lhand"]
    assert after["solution"] != before["solution"]
    assert undo(state)
    update_ik(state)
    assert session(state) == before
    assert redo(state)
    update_ik(state)
    assert session(state) == after


def test_a_gizmo_turn_is_one_step_and_a_click_that_moves_nothing_none(assets):
    state = with_chain(assets)
    begin_gesture(state, "drag", "Move target lhand")  # a press and release in place
    finish_gesture(state, "drag")
    assert state.history.undo_names == [f"Add chain {CHAIN}"]
    before = session(state)
    turn(state, 0, (0.0, 30.0, 0.0))
    after = session(state)
    assert state.history.undo_names[-1] == "Rotate target lhand"
    assert undo(state) and session(state) == before
    assert state.ik.targets[0].orientation == "free" and state.ik.targets[0].rotation is None
    assert redo(state) and session(state) == after


def test_undo_during_a_drag_ends_it_first_and_undoes_it(assets):
    state = with_chain(assets)
    before = session(state)
    begin_gesture(state, "drag", "Move target lhand")
    state.ik.targets[0].position = state.ik.targets[0].position + 2.0
    assert undo(state) and state.messages["edit"].text == "Undo Move target lhand"
    assert session(state) == before and state.history.gesture is None


def test_opening_a_motion_beside_is_undone_by_taking_it_out(assets):
    state = open_state(assets)
    add_target(state, CHAIN)
    motion_document.key_pose(state)
    before = session(state)
    open_beside(state, assets / "wave.amc")
    opened = session(state)
    assert [m.name for m in state.scene.motions] == ["walk.amc", "wave.amc"]
    assert state.history.undo_names[-1] == "Open wave.amc" and state.motion().name == "wave.amc"
    assert undo(state) and session(state) == before
    assert [m.name for m in state.scene.motions] == ["walk.amc"]
    assert redo(state) and session(state) == opened


def test_opening_another_skeleton_is_undone_with_its_motions_edits_and_chains(assets, tmp_path):
    for name in ("skeleton.asf", "wave.amc"):
        shutil.copy(assets / name, tmp_path / name)
    state = open_state(assets)
    add_target(state, CHAIN)
    drag(state, 0, (1.0, 2.0, 0.0))
    motion_document.key_pose(state)
    bake_selected(state)
    before = session(state)
    walk = state.motion()
    open_beside(state, tmp_path / "skeleton.asf", tmp_path / "wave.amc")
    assert state.scene.motions[0] is not walk and not state.ik.targets, "replaced"
    replaced = session(state)
    assert undo(state) and session(state) == before
    assert state.motion() is walk and len(walk.edits.keys) == 1
    assert undo(state), "the motion's own history came back with it"
    assert state.history.undo_names[-1].startswith("Key frame")
    assert redo(state) and redo(state) and session(state) == replaced


def test_undoing_an_edit_of_another_motion_selects_it(assets):
    state = open_state(assets)
    add_target(state, CHAIN)
    motion_document.key_pose(state)
    open_beside(state, assets / "wave.amc")
    walk, wave = state.scene.motions
    motion_document.key_pose(state)
    state.select(0)
    assert undo(state) and state.motion() is wave and not len(wave.edits.keys)
    assert state.messages["edit"].text == "Undo Key frame 1 (wave.amc)"
    assert undo(state) and state.scene.motions == [walk]
    state.seek_number(5)
    motion_document.key_pose(state)  # a new edit: what was undone cannot be redone
    assert state.history.redo_names == [] and wave.history.redo_names == []
    assert state.history.undo_names[-2:] == ["Key frame 1", "Key frame 5"]


def test_undo_then_redo_of_random_mixed_edits_returns_exactly_each_state(assets):
    state = open_state(assets)
    rng = np.random.default_rng(11)
    snapshots = [session(state)]
    for _ in range(40):
        kind = int(rng.integers(8))
        targets = state.ik.targets
        count = len(state.history.undo_names)
        if kind == 0 or not targets:
            add_target(state, ["lhumerus:lhand", "rfemur:rfoot", "lowerback:head"][rng.integers(3)])
        elif kind == 1 and len(targets) > 1:
            remove_target(state, int(rng.integers(len(targets))))
        elif kind == 2:
            drag(state, int(rng.integers(len(targets))), rng.normal(0.0, 2.0, 3))
        elif kind == 3:
            turn(state, int(rng.integers(len(targets))), rng.normal(0.0, 20.0, 3))
        elif kind == 4:
            state.seek_number(state.first_frame() + int(rng.integers(state.num_frames())))
            update_ik(state)
            motion_document.key_pose(state)
        elif kind == 5 and state.motion().edits.keys.frames:
            loaded = state.motion()
            frame = int(rng.choice(loaded.edits.keys.frames))
            if rng.integers(2):
                motion_document.delete_key(state, frame)
            else:
                motion_document.move_key(state, frame, state.first_frame() + int(rng.integers(30)))
        elif kind == 6 and len(state.scene.motions) < 3:
            open_beside(state, assets / ["wave.amc", "rest.amc"][rng.integers(2)])
        else:
            state.seek_number(state.first_frame() + int(rng.integers(state.num_frames())))
            state.ik_controls.bake_range = [state.frame_number()] * 2
            bake_selected(state)
        update_ik(state)
        if len(state.history.undo_names) > count:
            snapshots.append(session(state))
        state.motion_index = int(rng.integers(len(state.scene.motions)))  # not a step
        state.playback.seek(state.playback.frame, state.num_frames())
    names = state.history.undo_names
    assert len(names) == len(snapshots) - 1 and len(set(n.split()[0] for n in names)) >= 5
    for expected in reversed(snapshots[:-1]):
        assert undo(state)
        update_ik(state)
        assert _without_selection(session(state)) == _without_selection(expected)
    assert not undo(state)
    for expected in snapshots[1:]:
        assert redo(state)
        update_ik(state)
        assert _without_selection(session(state)) == _without_selection(expected)


def _without_selection(values: dict) -> dict:
    """Without the selected motion (switching motions is not an edit) and the IK posture
    (undoing an edit of a motion leaves IK solving the frame as it now is)."""
    return {k: v for k, v in values.items() if k not in ("motion_index", "solution")}


def test_panel_edits_of_a_target_are_steps_and_no_change_is_none(assets):
    state = with_chain(assets)
    target = state.ik.targets[0]
    skeleton = state.scene.skeleton
    steps = [
        ("Keep lhand with the character", lambda: target.set_reference("character")),
        (
            "Orientation of lhand hold",
            lambda: target.set_orientation("hold", skeleton, state.shown_posture()),
        ),
        ("Reset posture", lambda: state.ik.reset_posture(skeleton, state.posture())),
    ]
    target.position = target.position + 1.0  # moved off the effector, not yet a step
    states = [session(state)]
    for name, change in steps:
        change_targets(state, name, change)
        update_ik(state)
        states.append(session(state))
        assert state.history.undo_names[-1] == name
    change_targets(state, "Target lhand to effector", lambda: state.ik.target_to_effector(0))
    assert state.history.undo_names[-1] == "Reset posture", "on its effector already: no step"
    for expected in reversed(states[:-1]):
        assert undo(state)
        assert _targets(session(state)) == _targets(expected)
    for expected in states[1:]:
        assert redo(state)
        assert _targets(session(state)) == _targets(expected)


def _targets(values: dict) -> list:
    return values["targets"]


def dragged_often(assets, drags: int, **limits) -> ViewerState:
    """A chain added, then its target dragged ``drags`` times, under the history ``limits``."""
    state = open_state(assets)
    for name, value in limits.items():
        setattr(state.history, name, value)
    add_target(state, f"{CHAIN}@world")
    for _ in range(drags):
        drag(state, 0, (0.1, 0.0, 0.0), frames=1)
    return state


def test_session_steps_beyond_the_byte_limit_drop_the_oldest(assets):
    state = dragged_often(assets, 60, limit=200_000)
    names = state.history.undo_names
    assert 1 < len(names) < 60 and names[-1] == "Move target lhand"
    assert 0.5 * 200_000 < state.history.nbytes <= 200_000, "full, and within its limit"
    while undo(state):
        pass
    assert state.ik.targets, "the oldest steps, the chain's add among them, are gone"


def test_steps_beyond_the_step_limit_drop_the_oldest(assets):
    state = dragged_often(assets, 12, steps=10)
    motion_document.key_pose(state)  # a step of the motion's own history counts too
    names = state.history.undo_names
    assert len(names) == 10 and names[0] == "Move target lhand" and names[-1] != names[0]
    assert len(state.motion().history.undo_names) == 1
    undone = 0
    while undo(state):
        undone += 1
    assert undone == 10 and state.ik.targets, "the chain's add was dropped, not undone"


def test_undo_back_to_the_opened_or_saved_motion_leaves_nothing_unsaved(assets, tmp_path):
    state = open_state(assets)
    add_target(state, CHAIN)
    motion_document.key_pose(state)
    assert state.unsaved() == ["walk.amc"]
    undo(state)
    assert state.unsaved() == [], "as it was opened"
    redo(state)
    assert state.unsaved() == ["walk.amc"]
    state.ik_controls.save_path = str(tmp_path / "walk-ik.amc")
    assert save_selected(state) and state.unsaved() == []
    state.seek_number(30)
    motion_document.key_pose(state)
    undo(state)
    assert state.unsaved() == [], "as it was saved"
    undo(state)
    assert state.unsaved() == ["walk.amc"], "before the save"
    open_beside(state, tmp_path / "walk-ik.amc")
    state.motion().modified = False  # what "Discard" does before opening another skeleton
    state.scene.motions[0].modified = False
    undo(state)
    assert state.unsaved() == ["walk.amc"], "its unsaved key back with it"


def test_travel_to_a_step_of_the_list_undoes_or_redoes_up_to_it(assets):
    state = open_state(assets)
    states = [session(state)]
    add_target(state, f"{CHAIN}@world")
    states.append(session(state))
    for offset in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        drag(state, 0, offset, frames=1)
        states.append(session(state))
    travel_to(state, 1)
    assert state.history.undo_names == [f"Add chain {CHAIN}"] and len(state.history.redo_names) == 3
    assert _targets(session(state)) == _targets(states[1])
    travel_to(state, 4)
    assert _targets(session(state)) == _targets(states[4])
    travel_to(state, 0)
    assert not state.ik.targets and state.history.redo_names[0] == "Move target lhand"


def test_switching_the_up_axis_keeps_every_step_and_is_not_one(assets):
    state = open_state(assets)
    add_target(state, CHAIN)
    motion_document.key_pose(state)
    open_beside(state, assets / "wave.amc")
    state.select(0)
    state.scene = state.scene.with_up("z")  # what the View section's "Z up" does
    state.ik.up = "z"
    assert state.history.undo_names[-1] == "Open wave.amc"
    assert undo(state) and len(state.scene.motions) == 1 and state.scene.up == "z"
    assert undo(state) and not len(state.motion().edits.keys), "the key undone"
    assert redo(state) and len(state.motion().edits.keys) == 1
    assert redo(state) and len(state.scene.motions) == 2 and state.scene.up == "z"
