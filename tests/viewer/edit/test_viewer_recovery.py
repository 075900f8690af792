"""Crash recovery without a window: the autosave's folder, writing and reading it, the offer.

``XDG_STATE_HOME`` points into ``tmp_path`` in every test, so nothing here
touches the real home.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from bvh_humanoid import write_humanoid

from kinematics.edit.feet import Lock
from viewer.app import initial_state
from viewer.edit import autosave_files
from viewer.edit.autosave_files import MANIFEST, read_autosave, write_autosave
from viewer.edit.bake_save import save_selected
from viewer.edit.commands import add_target, remove_pin, set_orientation, toggle_pin
from viewer.edit.motion_document import commit, commit_motion, key_pose
from viewer.edit.recovery import (
    answer_recovery,
    end_autosave,
    finish_job,
    poll_autosave,
    start_autosave,
    take_snapshot,
)
from viewer.edit.undo import undo
from viewer.model.autosave import INTERVAL, autosave_folder, state_home
from viewer.model.paths import default_files
from viewer.trace import frame_record

CHAIN = "lhumerus:lhand"


@pytest.fixture
def home(tmp_path, monkeypatch) -> Path:
    """The user's state folder, in ``tmp_path``."""
    folder = tmp_path / "state"
    monkeypatch.setenv("XDG_STATE_HOME", str(folder))
    return folder


@pytest.fixture
def files(tmp_path, assets) -> list[Path]:
    """Copies of the bundled skeleton and walk in ``tmp_path/user``."""
    user = tmp_path / "user"
    user.mkdir()
    for name in ("skeleton.asf", "walk.amc"):
        shutil.copy(assets / name, user / name)
    return [user / "skeleton.asf", user / "walk.amc"]


def session(files: list[Path], given: list[Path] | None = None):
    """A paused session on ``files`` that keeps an autosave (``given``: as on the command line)."""
    state = initial_state(files if given is None else given)
    state.playback.playing = False
    start_autosave(state, files)
    return state


def keep(state, now: float = 1000.0) -> bool:
    """Autosave now (if anything changed) and wait for the write."""
    started = poll_autosave(state, now)
    finish_job(state)
    return started


def edit(state) -> None:
    """A key at frame 50, a foot lock, a bake of frames 10-20 and two targets, one oriented."""
    loaded = state.motion()
    baked = loaded.motion.copy()
    baked.angles[9:20, state.scene.skeleton.dof_mask] += 1.5  # the dofs the file holds
    commit_motion(state, loaded, "Bake frames 10-20", baked)
    add_target(state, CHAIN)
    state.ik.targets[0].position = state.ik.targets[0].position + (0.5, 1.0, 0.25)
    add_target(state, "rfemur:rfoot@world")
    set_orientation(state, 1, "set")
    state.seek_number(50)
    assert key_pose(state)
    lock = Lock("lfoot", 70, 80, np.array([1.5, 0.25, -3.0]))
    commit(state, loaded, "Lock feet", loaded.base, replace(loaded.edits, locks=(lock,)))


def test_the_folder_is_the_users_state_folder_keyed_by_the_files(home, files, tmp_path):
    assert state_home() == home
    assert state_home({"HOME": "/home/me"}) == Path("/home/me/.local/state")
    assert state_home({"HOME": "/home/me", "XDG_STATE_HOME": "relative"}) == Path(
        "/home/me/.local/state"
    )
    folder = autosave_folder(files)
    assert folder.parent == home / "kinematics-viewer"
    assert folder.name.startswith("skeleton-")
    assert autosave_folder([str(path) for path in files]) == folder
    others = [files[0], files[1].with_name("run.amc")]
    assert autosave_folder(others) != folder
    assert autosave_folder(files[:1]) != folder
    assert autosave_folder(default_files()) != folder


def test_nothing_is_written_while_nothing_changed_and_at_most_every_interval(home, files):
    state = session(files)
    folder = state.autosave.folder
    assert not keep(state, 0.0) and not folder.exists(), "no change, no autosave"
    add_target(state, CHAIN)
    assert keep(state, 0.0) and (folder / MANIFEST).is_file()
    written = (folder / MANIFEST).read_text()
    state.ik.targets[0].position = state.ik.targets[0].position + 1.0
    assert not keep(state, INTERVAL / 2), "too soon after the last one"
    assert keep(state, INTERVAL + 0.1)
    assert (folder / MANIFEST).read_text() != written
    assert not keep(state, 10 * INTERVAL), "no change since"
    state.playback.playing = True  # a target following the character moves: not an edit
    state.playback.advance(0.5, state.frame_rate(), state.num_frames())
    state.ik.follow(state.scene.skeleton, state.posture())
    assert not keep(state, 20 * INTERVAL)


def test_a_write_does_not_hold_up_the_frame(home, files):
    state = session(files)
    edit(state)
    assert poll_autosave(state, 0.0)
    assert state.autosave.job is not None, "the files are written on a worker thread"
    finish_job(state)
    assert (state.autosave.folder / MANIFEST).is_file()


def test_keys_locks_a_bake_and_targets_come_back(home, files):
    state = session(files)
    edit(state)
    keep(state)
    loaded, targets = state.motion(), state.ik.targets

    again = session(files)
    offer = again.autosave.offer
    assert offer is not None and frame_record(again)["prompt"] == offer.text
    assert "walk.amc: 1 key, 1 foot lock, frames 10-20 baked" in offer.text
    assert f"{CHAIN} (character), rfemur:rfoot (world)" in offer.text
    assert again.unsaved() == [] and again.ik.targets == []
    answer_recovery(again, "recover")
    assert again.autosave.offer is None and frame_record(again)["prompt"] is None
    recovered = again.motion()
    for array in ("angles", "translation", "stretch"):
        assert np.array_equal(getattr(recovered.base, array), getattr(loaded.base, array))
        assert np.array_equal(getattr(recovered.motion, array), getattr(loaded.motion, array))
    assert recovered.edits == loaded.edits
    assert again.unsaved() == ["walk.amc"] and again.frame_number() == 50
    assert again.history.undo_names == [], "the undo history starts from the recovered edits"
    assert [t.name for t in again.ik.targets] == [CHAIN, "rfemur:rfoot"]
    for mine, theirs in zip(again.ik.targets, targets, strict=True):
        assert (mine.reference, mine.orientation) == (theirs.reference, theirs.orientation)
        assert np.array_equal(mine.position, theirs.position)
    assert np.array_equal(again.ik.targets[1].rotation, targets[1].rotation)
    assert again.ik.targets[0].rotation is None

    assert key_pose(again) and undo(again)
    assert again.unsaved() == ["walk.amc"], "undone back to the recovered edits: still unsaved"
    assert save_selected(again)
    saved = files[1].with_name("walk-ik.amc")
    assert saved.is_file() and again.unsaved() == [], "Save writes where the motion belongs"


def test_a_bvh_session_and_the_bundled_files_come_back(home, tmp_path):
    bvh = write_humanoid(tmp_path, "run.bvh", frames=6)
    state = session([bvh])
    state.seek_number(2)
    assert key_pose(state)
    keep(state)
    again = session([bvh])
    answer_recovery(again, "recover")
    assert again.motion().edits == state.motion().edits and again.unsaved() == ["run.bvh"]
    np.testing.assert_allclose(again.motion().motion.angles, state.motion().motion.angles)

    bundled = session(default_files(), given=[])
    assert bundled.motion().path is None
    add_target(bundled, CHAIN)
    keep(bundled)
    back = session(default_files(), given=[])
    assert back.autosave.offer is not None and back.autosave.folder != again.autosave.folder
    answer_recovery(back, "recover")
    assert [t.name for t in back.ik.targets] == [CHAIN]


def test_an_interrupted_write_leaves_the_previous_autosave(home, files, monkeypatch):
    state = session(files)
    state.seek_number(30)
    assert key_pose(state)
    keep(state)
    folder, skeleton = state.autosave.folder, state.scene.skeleton
    state.seek_number(90)
    assert key_pose(state)
    later = take_snapshot(state)

    def killed(*args):  # the motion file is written, then the process dies
        raise KeyboardInterrupt

    monkeypatch.setattr(autosave_files, "write_sidecar", killed)
    with pytest.raises(KeyboardInterrupt):
        write_autosave(folder, later, skeleton)
    monkeypatch.undo()
    kept = read_autosave(folder, state.autosave.files, skeleton)
    assert [key.frame for key in kept.motions[0].edits.keys] == [29]

    def no_rename(*args):
        raise OSError("disk full")

    monkeypatch.setattr("kinematics.formats.atomic.os.replace", no_rename)
    with pytest.raises(OSError):
        write_autosave(folder, later, skeleton)
    monkeypatch.undo()
    kept = read_autosave(folder, state.autosave.files, skeleton)
    assert [key.frame for key in kept.motions[0].edits.keys] == [29]
    write_autosave(folder, later, skeleton)
    kept = read_autosave(folder, state.autosave.files, skeleton)
    assert [key.frame for key in kept.motions[0].edits.keys] == [29, 89]
    assert len(list(folder.iterdir())) == 3, "the manifest, the motion and its sidecar"


def damage_manifest(folder: Path) -> None:
    (folder / MANIFEST).write_text('{"format": "kinematics-viewer-autosave", "vers')


def damage_motion(folder: Path) -> None:
    name = json.loads((folder / MANIFEST).read_text())["motions"][0]["file"]
    (folder / name).write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2\n")


def not_an_autosave(folder: Path) -> None:
    (folder / MANIFEST).write_text('{"format": "kinematics-viewer-autosave", "version": 1}')


def binary(folder: Path) -> None:
    (folder / MANIFEST).write_bytes(b"\xff\xfe\x00garbage")


def bad_pin(folder: Path) -> None:
    manifest = json.loads((folder / MANIFEST).read_text())
    turned = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]  # not a rotation
    manifest["pins"] = [{"bone": "lfoot", "position": [0.0, 1.0, 2.0], "rotation": turned}]
    (folder / MANIFEST).write_text(json.dumps(manifest))


@pytest.mark.parametrize(
    "damage", [damage_manifest, damage_motion, not_an_autosave, binary, bad_pin]
)
def test_an_autosave_that_cannot_be_read_is_reported_in_one_line(home, files, damage):
    state = session(files)
    assert key_pose(state)
    keep(state)
    damage(state.autosave.folder)
    again = session(files)
    assert again.autosave.offer is None and again.message_is_error
    assert again.message.startswith("autosave ignored: ") and "\n" not in again.message
    assert again.scene is not None and again.unsaved() == []
    add_target(again, CHAIN)
    assert keep(again), "the next autosave replaces it"
    assert session(files).autosave.offer is not None


def test_the_autosave_of_other_files_is_not_offered(home, files, tmp_path):
    state = session(files)
    assert key_pose(state)
    keep(state)
    others = [files[0], tmp_path / "user" / "other.amc"]
    shutil.copy(files[1], others[1])
    shutil.copytree(state.autosave.folder, autosave_folder(others))
    again = session(others)
    assert again.autosave.offer is None
    assert "the autosave of other files" in again.message and again.message_is_error


def test_a_folder_that_cannot_be_written_is_reported_once(tmp_path, files, monkeypatch):
    blocked = tmp_path / "not-a-folder"
    blocked.write_text("a file where the state folder should be")
    monkeypatch.setenv("XDG_STATE_HOME", str(blocked))
    state = session(files)
    assert key_pose(state)
    keep(state)
    assert state.message_is_error and "editing goes on without it" in state.message
    state.report("something else")
    state.seek_number(100)
    assert key_pose(state)
    keep(state, 2000.0)
    assert state.messages["edit"].text.startswith("Key frame 100"), "editing goes on"
    assert state.message == "Key frame 100 (falloff 30 frames)", "reported once"
    assert blocked.read_text() == "a file where the state folder should be"


def test_nothing_is_written_over_the_users_files(home, files):
    before = {path: path.read_bytes() for path in files}
    state = session(files)
    edit(state)
    keep(state)
    assert sorted(files[0].parent.iterdir()) == sorted(files)
    assert {path: path.read_bytes() for path in files} == before
    written = {path.relative_to(home).parts[:2] for path in home.rglob("*") if path.is_file()}
    assert written == {("kinematics-viewer", state.autosave.folder.name)}


def test_discard_and_a_clean_quit_remove_the_autosave(home, files):
    state = session(files)
    assert key_pose(state)
    keep(state)
    folder = state.autosave.folder
    quitting = session(files)
    end_autosave(quitting)
    assert folder.is_dir(), "quitting without answering the offer keeps it"
    again = session(files)
    answer_recovery(again, "discard")
    assert not folder.exists() and again.unsaved() == [] and not len(again.motion().edits.keys)

    assert key_pose(again)
    keep(again)
    assert folder.is_dir()
    end_autosave(again)
    assert not folder.exists(), "a clean quit removes it"
    assert session(files).autosave.offer is None


def test_saving_everything_leaves_nothing_to_recover(home, files):
    state = session(files)
    assert key_pose(state)
    keep(state)
    assert save_selected(state)
    keep(state, 2000.0)
    assert not state.autosave.folder.exists()


def test_pins_come_back_and_a_pin_alone_is_kept(home, files):
    state = session(files)
    folder = state.autosave.folder
    toggle_pin(state, "lfoot")
    toggle_pin(state, "rfoot")
    assert keep(state), "pins alone are worth recovering"
    pins = [held.copy() for held in state.ik.posing.pins]
    written = json.loads((folder / MANIFEST).read_text())["pins"]
    assert [item["bone"] for item in written] == ["lfoot", "rfoot"]

    again = session(files)
    assert "  pins: lfoot, rfoot" in again.autosave.offer.text
    assert again.ik.posing.pins == []
    answer_recovery(again, "recover")
    assert "2 pins" in again.message
    recovered = again.ik.posing.pins
    assert [held.bone for held in recovered] == ["lfoot", "rfoot"]
    for mine, theirs in zip(recovered, pins, strict=True):
        assert mine.same(theirs), "the very same floats"
        assert mine.chain.translate and mine.chain.base == "root"
    assert [chain.effector for chain, _ in again.ik.posing.goals()] == ["lfoot", "rfoot"]

    state.ik.posing.pins[0].position = state.ik.posing.pins[0].position + 0.5
    assert keep(state, 2000.0), "a moved pin is a change"
    remove_pin(state, 1)
    remove_pin(state, 0)
    assert keep(state, 3000.0) and not folder.exists(), "nothing left to recover"


def test_an_autosave_from_before_pins_has_none(home, files):
    state = session(files)
    assert key_pose(state)
    keep(state)
    folder = state.autosave.folder
    manifest = json.loads((folder / MANIFEST).read_text())
    assert manifest.pop("pins") == []
    (folder / MANIFEST).write_text(json.dumps(manifest))
    snapshot = read_autosave(folder, state.autosave.files, state.scene.skeleton)
    assert snapshot.pins == {} and len(snapshot.edited) == 1
