"""Editing in the viewer without a window: keys, bakes, foot locks, undo and redo, sidecars."""

from __future__ import annotations

import shutil
from dataclasses import replace

import numpy as np
import pytest

from kinematics import read_amc
from kinematics.edit.sidecar import sidecar_path
from kinematics.edit.warp import key_from_posture
from viewer.edit import motion_document
from viewer.edit.bake_save import bake_selected, default_save_name, save_motion
from viewer.edit.commands import open_scene, switch_scene
from viewer.edit.undo import redo, undo
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import update_ik
from viewer.trace import frame_record
from viewer.ui.timeline_panel import frame_at, frame_x, tick_step


def open_state(folder, motion="walk.amc") -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files([folder / "skeleton.asf", folder / motion], None), "opened")
    state.playback.playing = False
    return state


def raise_hand(state: ViewerState, lift=(0.0, 1.0, 0.0)) -> None:
    target = state.ik.add(state.scene.skeleton, "lhumerus:lhand@world", state.posture())
    target.position = target.position + np.asarray(lift)
    update_ik(state)


def document(state: ViewerState):
    loaded = state.motion()
    return loaded.base.copy(), loaded.motion.copy(), loaded.edits


def assert_document(state: ViewerState, expected) -> None:
    base, motion, edits = expected
    loaded = state.motion()
    for array in ("angles", "translation", "stretch"):
        assert np.array_equal(getattr(loaded.base, array), getattr(base, array))
        assert np.array_equal(getattr(loaded.motion, array), getattr(motion, array))
    assert loaded.edits == edits


def test_key_this_pose_warps_the_motion_and_moves_and_deletes(assets):
    state = open_state(assets)
    original = state.motion().motion.copy()
    state.seek_number(20)
    raise_hand(state)
    wanted = state.shown_posture()
    state.edit.falloff = 5
    assert motion_document.key_pose(state)
    loaded = state.motion()
    assert loaded.edits.keys.frames == (19,) and loaded.modified
    np.testing.assert_allclose(loaded.motion.angles[19], wanted.angles, atol=1e-9)
    far = [f for f in range(original.num_frames) if abs(f - 19) > 5]
    assert np.array_equal(loaded.motion.angles[far], original.angles[far])
    assert loaded.history.undo_names == ["Key frame 20"]
    assert motion_document.key_pose(state)
    assert loaded.history.undo_names[-1] == "Re-key frame 20"
    assert motion_document.move_key(state, 19, 31)
    assert loaded.edits.keys.frames == (30,) and state.edit.selected_key == 30
    assert loaded.history.undo_names[-1] == "Move key 20 to 31"
    assert frame_record(state)["edit"]["keys"] == [31]
    assert motion_document.delete_key(state, 30)
    assert not len(loaded.edits.keys) and np.array_equal(loaded.motion.angles, original.angles)
    for _ in range(4):
        assert undo(state)
    assert np.array_equal(loaded.motion.angles, original.angles)
    assert not undo(state) and state.messages["edit"].error
    assert redo(state) and state.messages["edit"].text == "Redo Key frame 20"


def test_undo_then_redo_of_random_edits_returns_exactly_the_arrays(assets):
    state = open_state(assets)
    loaded, rng = state.motion(), np.random.default_rng(7)
    frames = loaded.motion.num_frames
    snapshots = [document(state)]
    for _ in range(30):
        kind = rng.integers(4)
        keys = loaded.edits.keys
        if kind == 0 or not len(keys):
            frame = int(rng.integers(frames))
            posture = loaded.base.posture(frame)
            posture.angles[:] += rng.normal(0.0, 5.0, posture.angles.shape)
            key = key_from_posture(loaded.base, frame, posture, int(rng.integers(0, 20)))
            motion_document.commit(
                state, loaded, "key", loaded.base, replace(loaded.edits, keys=keys.with_key(key))
            )
        elif kind == 1:
            frame = int(rng.choice(keys.frames))
            motion_document.move_key(
                state, frame, loaded.motion.first_frame + int(rng.integers(frames))
            )
        elif kind == 2:
            motion_document.delete_key(state, int(rng.choice(keys.frames)))
        else:
            baked = loaded.motion.copy()
            rows = rng.integers(frames, size=3)
            baked.angles[rows] += rng.normal(0.0, 1.0, baked.angles[rows].shape)
            motion_document.commit_motion(state, loaded, "bake", baked)
        if len(loaded.history.undo_names) == len(snapshots):
            snapshots.append(document(state))
    for expected in reversed(snapshots[:-1]):
        assert undo(state)
        assert_document(state, expected)
    for expected in snapshots[1:]:
        assert redo(state)
        assert_document(state, expected)


def test_bake_is_an_undoable_step_and_keeps_the_keys(assets):
    state = open_state(assets)
    before = document(state)
    state.seek_number(3)
    raise_hand(state)
    motion_document.key_pose(state)
    state.ik_controls.bake_range = [1, 4]
    bake_selected(state)
    loaded = state.motion()
    assert loaded.history.undo_names == ["Key frame 3", "Bake frames 1-4"]
    assert len(loaded.edits.keys) == 1
    assert not np.array_equal(loaded.motion.angles[:4], before[1].angles[:4])
    assert np.array_equal(loaded.base.angles[4:], before[0].angles[4:]), "the rest bit for bit"
    undo(state)
    undo(state)
    assert_document(state, before)


def test_lock_feet_runs_on_a_thread_as_one_undoable_step(assets):
    state = open_state(assets)
    before = document(state)
    contacts = motion_document.detect(state)
    assert contacts is not None and frame_record(state)["edit"]["contacts"] > 0
    job = motion_document.start_lock(state)
    assert job is not None and state.edit.lock is job
    assert motion_document.finish_lock(state, wait=True) and state.edit.lock is None
    loaded = state.motion()
    assert loaded.history.undo_names == ["Lock feet"] and loaded.edits.locks
    assert "locked" in state.messages["edit"].text
    locked = document(state)
    assert not np.array_equal(locked[1].angles, before[1].angles)
    undo(state)
    assert_document(state, before)
    redo(state)
    assert_document(state, locked)


def test_a_lock_whose_scene_was_replaced_meanwhile_changes_nothing(assets):
    """Opening another skeleton while the feet lock leaves the hidden motion as it was."""
    state = open_state(assets)
    hidden = state.motion()
    before = hidden.motion.angles.copy()
    assert motion_document.start_lock(state) is not None
    open_scene(state, load_files([assets / "skeleton.asf"], None), "opened", "Open skeleton.asf")
    assert motion_document.finish_lock(state, wait=True)
    assert "closed while locking" in state.messages["edit"].text
    assert np.array_equal(hidden.motion.angles, before) and hidden.history.undo_names == []
    undo(state)  # the open undone: the motion is back, without a lock step
    assert state.motion() is hidden and hidden.history.undo_names == []


def test_a_cancelled_lock_changes_nothing(assets):
    state = open_state(assets)
    before = document(state)
    job = motion_document.start_lock(state)
    job.cancelled = True
    assert motion_document.finish_lock(state, wait=True)
    assert "cancelled" in state.messages["edit"].text
    assert_document(state, before)
    assert state.motion().history.undo_names == []


def test_save_writes_a_sidecar_and_reopening_restores_the_keys_and_locks(assets, tmp_path):
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(assets / name, tmp_path / name)
    state = open_state(tmp_path)
    state.seek_number(10)
    raise_hand(state)
    motion_document.key_pose(state)
    motion_document.start_lock(state)
    motion_document.finish_lock(state, wait=True)
    loaded = state.motion()
    assert save_motion(state, loaded)
    saved = tmp_path / default_save_name("walk.amc")
    assert sidecar_path(saved).is_file() and "edits" in state.messages["bake"].text
    again = open_state(tmp_path, saved.name)
    reopened = again.motion()
    assert reopened.edits == loaded.edits and reopened.edits.locks
    np.testing.assert_array_equal(
        reopened.motion.angles, read_amc(saved, again.scene.skeleton).angles
    )
    np.testing.assert_allclose(reopened.base.angles, loaded.base.angles, atol=1e-6)
    assert motion_document.delete_key(again, 9)  # ready to edit further
    np.testing.assert_allclose(reopened.motion.angles[9], loaded.base.angles[9], atol=1e-6)


def test_a_bad_sidecar_is_reported_and_the_motion_opens(assets, tmp_path):
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(assets / name, tmp_path / name)
    sidecar_path(tmp_path / "walk.amc").write_text("{not json\n")
    state = open_state(tmp_path)
    assert state.motion() is not None and not len(state.motion().edits.keys)
    assert state.messages["edit"].error and "edits.json:1:" in state.messages["edit"].text


@pytest.mark.parametrize(
    "text",
    [
        '{"version": 1, "keys": [' + "[" * 1000 + "]" * 1000 + "]}",
        '{"version": ' + "7" * 5000 + "}",
    ],
    ids=["nested 1000 deep", "5000 digits"],
)
def test_a_sidecar_that_breaks_the_json_reader_is_reported_and_the_motion_opens(
    assets, tmp_path, text
):
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(assets / name, tmp_path / name)
    sidecar_path(tmp_path / "walk.amc").write_text(text)
    state = open_state(tmp_path)
    assert state.motion() is not None and not len(state.motion().edits.keys)
    message = state.messages["edit"]
    assert message.error and "walk.amc.edits.json" in message.text and len(message.text) <= 200


@pytest.mark.parametrize(("frames", "width"), [(2751, 300.0), (10, 300.0), (100000, 250.0)])
def test_timeline_ticks_are_round_and_fit(frames, width):
    step = tick_step(frames, width)
    assert str(step).strip("0") in ("1", "2", "5")
    pixels = step * width / frames  # between labels
    assert pixels >= 48.0 or step == 1
    assert pixels < 48.0 * 5 or step == 1
    assert frame_at(frame_x(frames // 3, 10.0, width, frames), 10.0, width, frames) == frames // 3
    assert frame_at(-50.0, 10.0, width, frames) == 0
    assert frame_at(10.0 + width + 50.0, 10.0, width, frames) == frames - 1


def test_a_hundred_edits_of_01_01_keep_the_history_under_50_mb(mocap):
    state = ViewerState()
    switch_scene(state, load_files([mocap / "01.asf", mocap / "01_01.amc"], None), "opened")
    loaded, rng = state.motion(), np.random.default_rng(3)
    frames = loaded.motion.num_frames
    for step in range(100):
        frame = int(rng.integers(frames))
        if step % 2:
            posture = loaded.base.posture(frame)
            posture.angles[:] += rng.normal(0.0, 3.0, posture.angles.shape)
            key = key_from_posture(loaded.base, frame, posture, 60)
            keys = loaded.edits.keys.with_key(key)
            motion_document.commit(
                state, loaded, "key", loaded.base, replace(loaded.edits, keys=keys)
            )
        else:  # a bake of 120 frames
            baked = loaded.motion.copy()
            baked.angles[frame : frame + 120] += rng.normal(0.0, 1.0, 3)
            motion_document.commit_motion(state, loaded, "bake", baked)
    assert len(loaded.history.undo_names) == 100
    assert loaded.history.nbytes < 50 * 2**20
