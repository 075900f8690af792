"""The project's own default skeleton and motions."""

import subprocess
import sys

import numpy as np
import pytest

from kinematics import forward_kinematics, read_amc, read_asf


@pytest.fixture(scope="module")
def skeleton(assets):
    return read_asf(assets / "skeleton.asf")


def test_generator_reproduces_the_committed_files(assets, tmp_path):
    subprocess.run(
        [sys.executable, str(assets / "make_assets.py"), str(tmp_path)],
        check=True,
        capture_output=True,
    )
    for name in ("skeleton.asf", "walk.amc", "wave.amc", "rest.amc"):
        made, committed = (tmp_path / name).read_text(), (assets / name).read_text()
        assert same_text_and_numbers(made, committed), name


def same_text_and_numbers(made: str, committed: str) -> bool:
    """The same lines and words, numbers equal to 1e-12 of their size.

    The motions' root heights come from forward kinematics, whose last bit
    depends on the processor's floating-point instructions (FMA or not), so
    the shortest text of a number may differ in its last digit between machines.
    """
    made_lines, committed_lines = made.splitlines(), committed.splitlines()
    if len(made_lines) != len(committed_lines):
        return False
    for made_line, committed_line in zip(made_lines, committed_lines, strict=True):
        made_words, committed_words = made_line.split(), committed_line.split()
        if len(made_words) != len(committed_words):
            return False
        for a, b in zip(made_words, committed_words, strict=True):
            if a == b:
                continue
            try:
                x, y = float(a), float(b)
            except ValueError:
                return False
            if abs(x - y) > 1e-12 * max(abs(x), abs(y)):
                return False
    return True


def test_the_number_comparison_tells_a_changed_motion():
    assert same_text_and_numbers("root 18.756672028751407", "root 18.75667202875141")
    assert not same_text_and_numbers("root 18.7566720288", "root 18.75667202875141")
    assert not same_text_and_numbers("root 1 2", "root 1")
    assert not same_text_and_numbers("lfemur 1", "rfemur 1")


@pytest.mark.parametrize("name", ["walk", "wave", "rest"])
def test_motions_respect_limits_and_floor(assets, skeleton, name):
    motion = read_amc(assets / f"{name}.amc", skeleton)
    limits = np.degrees(skeleton.limits)
    assert (
        (motion.angles >= limits[..., 0] - 1e-9) & (motion.angles <= limits[..., 1] + 1e-9)
    ).all()
    lowest = forward_kinematics(skeleton, motion).end[..., 1].min(axis=-1)
    np.testing.assert_allclose(lowest, 0.0, atol=1e-9)


def test_plausible_human(skeleton):
    height_cm = 2.54 / 0.45 * (skeleton.ancestry @ (skeleton.direction * skeleton.length[:, None]))
    head, toe = skeleton.bone_index("head"), skeleton.bone_index("ltoes")
    assert 150 < height_cm[head, 1] - height_cm[toe, 1] < 190
    assert (
        skeleton.length[skeleton.bone_index("lfemur")]
        == skeleton.length[skeleton.bone_index("rfemur")]
    )


def test_walk_moves_forward_and_alternates_legs(assets, skeleton):
    motion = read_amc(assets / "walk.amc", skeleton)
    pose = forward_kinematics(skeleton, motion)
    assert motion.root_translation[-1, 2] - motion.root_translation[0, 2] > 50
    left = pose.end[:, skeleton.bone_index("lfoot"), 2] - pose.end[:, 0, 2]
    right = pose.end[:, skeleton.bone_index("rfoot"), 2] - pose.end[:, 0, 2]
    assert np.corrcoef(left, right)[0, 1] < -0.5


def test_wave_raises_right_hand_above_head(assets, skeleton):
    pose = forward_kinematics(skeleton, read_amc(assets / "wave.amc", skeleton))
    hand, head = skeleton.bone_index("rhand"), skeleton.bone_index("head")
    assert pose.end[0, hand, 1] < pose.end[0, head, 1]
    assert pose.end[-1, hand, 1] > pose.end[-1, head, 1]
