"""Pins in sidecar files: kept exactly, refused at their line when bad, version 1 still read."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinematics import FormatError, read_amc, read_asf
from kinematics.core.rotations import euler_rotation
from kinematics.edit.edits import Edits
from kinematics.edit.feet import Lock
from kinematics.edit.sidecar import PinPlace, read_pins, read_sidecar, write_sidecar


@pytest.fixture(scope="module")
def walk(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


def sample_pins() -> dict[str, PinPlace]:
    turned = euler_rotation([10.0, -35.5, 120.25])
    return {
        "lfoot": PinPlace(np.array([1.0 / 3.0, 0.9, -0.0]), turned),
        "head": PinPlace(np.array([1e-300, 17.5, 2.0]), np.eye(3)),
    }


def test_pins_come_back_exactly_with_the_edits(walk, tmp_path):
    skeleton, motion = walk
    path = tmp_path / "walk.amc.edits.json"
    edits = Edits(locks=(Lock("rfoot", 3, 9, [1.0, 0.0, 2.0]),))
    pins = sample_pins()
    write_sidecar(path, edits, skeleton, motion, pins)
    document = json.loads(path.read_text())
    assert document["version"] == 2 and [pin["bone"] for pin in document["pins"]] == list(pins)
    assert read_sidecar(path, skeleton, motion) == edits
    again = read_pins(path, skeleton, motion)
    assert list(again) == list(pins)
    for bone, held in pins.items():
        assert np.array_equal(again[bone].position, held.position)
        assert np.array_equal(again[bone].rotation, held.rotation)
    assert np.signbit(again["lfoot"].position[2])


def test_a_sidecar_without_pins_stays_version_1_and_version_1_reads(walk, tmp_path):
    skeleton, motion = walk
    path = tmp_path / "walk.amc.edits.json"
    edits = Edits(locks=(Lock("rfoot", 3, 9, [1.0, 0.0, 2.0]),))
    write_sidecar(path, edits, skeleton, motion)
    assert json.loads(path.read_text())["version"] == 1
    assert "pins" not in path.read_text()
    assert read_sidecar(path, skeleton, motion) == edits
    assert read_pins(path, skeleton, motion) == {}


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('"bone": "head"', '"bone": "tail"', "unknown bone 'tail'"),
        ('"bone": "head"', '"bone": "lfoot"', "lfoot again"),
        ('"position": [1e-300, 17.5, 2.0]', '"position": [1, 2]', "position must be 3 numbers"),
        ("[0.0, 0.0, 1.0]]", "[0.0, 0.0, 2.0]]", "must be a rotation matrix"),
        ("[0.0, 0.0, 1.0]]", "[0.0, 0.0, 1.0], [0, 0, 0]]", "rotation must be 3 rows"),
        (', "rotation": [[1.0', ', "turn": [[1.0', "missing rotation"),
    ],
)
def test_bad_pins_are_refused_at_their_line(walk, tmp_path, old, new, message):
    skeleton, motion = walk
    path = tmp_path / "walk.amc.edits.json"
    write_sidecar(path, Edits(), skeleton, motion, sample_pins())
    before, found, after = path.read_text().rpartition(old)  # the second pin's
    assert found
    path.write_text(before + new + after)
    with pytest.raises(FormatError, match=f"pin 2: .*{message}") as caught:
        read_pins(path, skeleton, motion)
    assert caught.value.line == 8, str(caught.value)
