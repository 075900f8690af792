"""Sidecar files that once gave a RecursionError, a ValueError or a huge message."""

from __future__ import annotations

import numpy as np
import pytest

from kinematics import FormatError, read_amc, read_asf
from kinematics.edit.edits import Edits
from kinematics.edit.feet import Lock
from kinematics.edit.sidecar import read_sidecar, write_sidecar
from kinematics.edit.warp import DisplacementKeys, Key

MAX_MESSAGE = 200


@pytest.fixture(scope="module")
def walk(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


def good_text(skeleton, motion, tmp_path) -> str:
    keys = DisplacementKeys((Key(4, np.ones((skeleton.num_bones, 3)), [0.0, 1.0, 2.0], 3),))
    path = tmp_path / "good.edits.json"
    write_sidecar(path, Edits(keys, (Lock("lfoot", 8, 9, [1.0, 0.0, 0.0]),)), skeleton, motion)
    return path.read_text()


def refused(path, skeleton, motion, line=None):
    with pytest.raises(FormatError) as caught:
        read_sidecar(path, skeleton, motion)
    error = caught.value
    assert error.path == str(path) and str(error).startswith(f"{path}")
    assert len(error.message) <= MAX_MESSAGE, error.message[:300]
    if line is not None:
        assert error.line == line, str(error)
    return error


@pytest.mark.parametrize("depth", [1000, 100_000])
@pytest.mark.parametrize("where", ["top", "key"])
def test_deep_nesting_is_a_format_error(walk, tmp_path, depth, where):
    skeleton, motion = walk
    nested = "[" * depth + "]" * depth
    text = good_text(skeleton, motion, tmp_path)
    if where == "top":
        text = nested
    else:
        text = text.replace('"falloff": 3', f'"falloff": {nested}')
    path = tmp_path / "deep.edits.json"
    path.write_text(text)
    error = refused(path, skeleton, motion)
    assert "nested" in error.message or "falloff" in error.message


@pytest.mark.parametrize("field", ["frame", "falloff", "first"])
def test_a_5000_digit_number_is_a_format_error(walk, tmp_path, field):
    skeleton, motion = walk
    text = good_text(skeleton, motion, tmp_path)
    old = {"frame": '"frame": 5', "falloff": '"falloff": 3', "first": '"first": 9'}[field]
    text = text.replace(old, old.split(":")[0] + ": " + "7" * 5000)
    path = tmp_path / "digits.edits.json"
    path.write_text(text)
    refused(path, skeleton, motion, line=3 if field != "first" else 6)


@pytest.mark.parametrize(
    "old, new",
    [
        ('"lfoot"', '"' + "x" * 100_000 + '"'),
        ('"falloff": 3', '"falloff": "' + "x" * 100_000 + '"'),
        ('"root": [0.0, 1.0, 2.0]', '"root": "' + "x" * 100_000 + '"'),
        ('"root": [0.0, 1.0, 2.0]', '"root": [' + ", ".join(["1"] * 30_000) + "]"),
        ('"pin": [1.0, 0.0, 0.0]', '"pin": [1, 2, 1' + "0" * 400 + "]"),
        ('"pin": [1.0, 0.0, 0.0]', '"pin": [1, 2, 1e999]'),
        ('"falloff": 3', '"falloff": 3, "' + "y" * 100_000 + '": 1'),
        ('"falloff": 3', '"falloff": 1' + "0" * 4000),
        ('"version": 1', '"version": "' + "v" * 100_000 + '"'),
        ('"first_frame": 1', '"first_frame": "' + "f" * 100_000 + '"'),
        ('"keys": [', '"keys": ["' + "k" * 100_000 + '",'),
        ('"angles": {', '"angles": {"' + "b" * 100_000 + '": [1, 2, 3], '),
    ],
)
def test_messages_stay_short(walk, tmp_path, old, new):
    skeleton, motion = walk
    text = good_text(skeleton, motion, tmp_path)
    assert old in text
    path = tmp_path / "long.edits.json"
    path.write_text(text.replace(old, new, 1))
    refused(path, skeleton, motion)


def test_the_viewer_opens_the_motion_without_its_edits_and_says_why(walk, tmp_path):
    from viewer.edit.motion_document import restore_sidecar

    skeleton, motion = walk
    path = tmp_path / "walk.amc"
    path.write_bytes(b"")
    (tmp_path / "walk.amc.edits.json").write_text("[" * 100_000 + "]" * 100_000)

    class Loaded:
        edits = None
        base = None

    loaded = Loaded()
    loaded.path, loaded.motion = path, motion
    message = restore_sidecar(loaded, skeleton)
    assert message.startswith(f"{tmp_path / 'walk.amc.edits.json'}") and len(message) < 300
    assert loaded.edits is None
