"""The edit history (undo and redo exact, storing only what changed) and sidecar files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinematics import FormatError, read_amc, read_asf
from kinematics.edit.edits import Edits
from kinematics.edit.feet import Lock
from kinematics.edit.history import History
from kinematics.edit.sidecar import read_sidecar, sidecar_path, write_sidecar
from kinematics.edit.warp import DisplacementKeys, Key

ARRAYS = ("angles", "translation", "stretch")


@pytest.fixture(scope="module")
def walk(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


def random_edit(skeleton, motion, edits, rng, step):
    """An edit of the kinds an editor makes: cells of some frames, a key, a lock, a new motion."""
    kind = step % 5
    if kind == 4 and step % 10 == 9:  # another motion loaded: other frame count
        other = motion.copy()
        frames = int(rng.integers(5, motion.num_frames))
        return type(motion)(
            other.angles[:frames].copy(),
            other.translation[:frames].copy(),
            other.stretch[:frames].copy(),
            frame_rate=motion.frame_rate,
        ), Edits()
    edited = motion.copy()
    if kind in (0, 1):
        first = int(rng.integers(0, motion.num_frames))
        last = int(rng.integers(first, min(first + 40, motion.num_frames)))
        bones = rng.choice(skeleton.num_bones, size=3, replace=False)
        edited.angles[first : last + 1, bones] += rng.normal(size=(last - first + 1, 3, 3))
        if kind == 1:
            edited.translation[first, 0] = -0.0
        return edited, edits
    if kind == 2:
        frame = int(rng.integers(0, motion.num_frames))
        key = Key(frame, rng.normal(size=(skeleton.num_bones, 3)), rng.normal(size=3), 7)
        return edited, Edits(edits.keys.with_key(key), edits.locks)
    first = int(rng.integers(0, motion.num_frames - 5))
    lock = Lock("lfoot", first, first + 4, rng.normal(size=3))
    return edited, Edits(edits.keys, (*edits.locks, lock))


def snapshot(motion, edits):
    return tuple(getattr(motion, name).tobytes() for name in ARRAYS), edits


@pytest.mark.parametrize("seed", range(4))
def test_undo_then_redo_of_random_edits_restores_the_arrays_exactly(walk, seed):
    skeleton, motion = walk
    rng = np.random.default_rng(seed)
    history = History()
    edits = Edits()
    states = [snapshot(motion, edits)]
    for step in range(25):
        edited, new_edits = random_edit(skeleton, motion, edits, rng, step)
        history.record(f"edit {step}", motion, edited, edits)
        motion, edits = edited, new_edits
        states.append(snapshot(motion, edits))
    assert history.undo_names[-1] == "edit 24" and not history.redo_names
    for back in range(25, 0, -1):
        motion, edits, name = history.undo(motion, edits)
        assert name == f"edit {back - 1}"
        assert snapshot(motion, edits) == states[back - 1]
    with pytest.raises(IndexError):
        history.undo(motion, edits)
    for forward in range(1, 26):
        motion, edits, _ = history.redo(motion, edits)
        assert snapshot(motion, edits) == states[forward]
    with pytest.raises(IndexError):
        history.redo(motion, edits)


def test_a_new_edit_clears_redo_and_steps_store_only_what_changed(walk):
    skeleton, motion = walk
    history = History()
    edited = motion.copy()
    edited.angles[10:20, 3, 0] += 1.0
    step = history.record("bend", motion, edited, Edits())
    assert step.patches[0].values.shape == (10, 1) and step.patches[1].values.size == 0
    assert step.nbytes < 1000
    back, _, _ = history.undo(edited, Edits())
    assert history.redo_names == ["bend"]
    history.record("other", back, edited, Edits())
    assert history.redo_names == [] and history.undo_names == ["other"]


def test_undo_back_to_the_save_is_at_the_saved_point_and_a_lost_save_never(walk):
    _, motion = walk
    history, edits = History(), Edits()
    assert history.at_saved, "as opened"
    edited = motion.copy()
    edited.angles[0, 0, 0] += 1.0
    history.record("one", motion, edited, edits)
    assert not history.at_saved
    history.mark_saved()
    history.record("two", edited, motion, edits)
    assert not history.at_saved
    shown, _, _ = history.undo(motion, edits)
    assert history.at_saved
    shown, _, _ = history.undo(shown, edits)
    assert not history.at_saved
    history.record("three", shown, edited, edits)  # the saved state is out of reach now
    assert not history.at_saved
    history.undo(edited, edits)
    assert not history.at_saved


def test_a_byte_limit_drops_the_oldest_steps(walk):
    skeleton, motion = walk
    history = History(limit=12000)
    for step in range(10):
        edited = motion.copy()
        edited.angles[:, 2, 0] += step + 1
        history.record(f"edit {step}", motion, edited, Edits())
        motion = edited
    assert history.nbytes <= 12000 and history.undo_names == ["edit 8", "edit 9"]


def test_a_hundred_edits_of_a_long_motion_stay_small(mocap):
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    rng = np.random.default_rng(7)
    history, edits = History(), Edits()
    for step in range(100):
        edited, new_edits = random_edit(skeleton, motion, edits, rng, step if step % 10 != 9 else 0)
        if step % 20 == 0:  # a lock of both legs over the whole motion
            edited = motion.copy()
            edited.angles[:, 2:6] += 0.5
        history.record(f"edit {step}", motion, edited, edits)
        motion, edits = edited, new_edits
    assert history.nbytes < 50e6


def sample_edits(skeleton, motion):
    rng = np.random.default_rng(3)
    angles = rng.normal(size=(skeleton.num_bones, 3)) * skeleton.dof_mask
    angles[2, 1] = -0.0
    keys = DisplacementKeys(
        (
            Key(4, angles, rng.normal(size=3), 12),
            Key(100, np.zeros((skeleton.num_bones, 3)), [0.1, 1e-300, -2.5], 0),
        )
    )
    locks = (Lock("lfoot", 80, 87, rng.normal(size=3)), Lock("rtoes", 21, 28, [1.0, 0.0, -0.0]))
    return Edits(keys, locks)


def test_sidecar_round_trip_is_exact(walk, tmp_path):
    skeleton, motion = walk
    edits = sample_edits(skeleton, motion)
    path = sidecar_path(tmp_path / "walk.amc")
    assert path.name == "walk.amc.edits.json"
    write_sidecar(path, edits, skeleton, motion)
    json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))
    again = read_sidecar(path, skeleton, motion)
    assert again == edits
    assert np.signbit(again.keys.at(4).angles[2, 1]) and np.signbit(again.locks[1].pin[2])
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # atomic: no temporary left
    empty = tmp_path / "empty.edits.json"
    write_sidecar(empty, Edits(), skeleton, motion)
    assert read_sidecar(empty, skeleton, motion) == Edits()


@pytest.mark.parametrize(
    ("change", "line", "message"),
    [
        (lambda t: t.replace('"keys": [', '"keys": [[', 1), None, "not JSON"),
        (lambda t: t.replace("kinematics-edits", "other"), 1, "not a sidecar"),
        (lambda t: t.replace('"version": 1', '"version": 3'), 1, "version"),
        (lambda t: t.replace('"first_frame": 1', '"first_frame": 0'), 1, "another motion"),
        (lambda t: t.replace('"degrees": true', '"degrees": false'), 1, "another motion"),
        (lambda t: t.replace('"lfemur"', '"nose"'), 3, "key 1: unknown bone 'nose'"),
        (lambda t: t.replace('"frame": 101', '"frame": 9999'), 4, "key 2: frame 9999 is not"),
        (lambda t: t.replace('"falloff": 0', '"falloff": -1'), 4, "falloff"),
        (lambda t: t.replace('"first": 81', '"first": 90'), 7, "lock 1: first 90 comes after"),
        (lambda t: t.replace('"bone": "rtoes"', '"bone": "tail"'), 8, "lock 2: unknown bone"),
        (lambda t: t.replace('"pin": [1.0, 0.0, -0.0]', '"pin": [1, 2]'), 8, "3 numbers"),
        (lambda t: t.replace('"frame": 101', '"frame": 5'), 3, "same frame"),
        (lambda t: t.replace('"falloff": 12, ', ""), 3, "missing falloff"),
    ],
)
def test_bad_sidecars_are_refused_at_their_line(walk, tmp_path, change, line, message):
    skeleton, motion = walk
    path = tmp_path / "walk.amc.edits.json"
    write_sidecar(path, sample_edits(skeleton, motion), skeleton, motion)
    text = path.read_text()
    bad = change(text)
    assert bad != text
    path.write_text(bad)
    with pytest.raises(FormatError, match=message) as caught:
        read_sidecar(path, skeleton, motion)
    assert caught.value.path == str(path)
    if line is not None:
        assert caught.value.line == line, str(caught.value)
    assert str(caught.value).startswith(f"{path}:")
