"""Reading and writing AMC motions."""

import os

import numpy as np
import pytest

from kinematics import Posture, read_amc, read_asf, write_amc
from kinematics.formats.amc import _careful_values, _fast_values, _Layout


def assert_same_motion(a, b):
    np.testing.assert_array_equal(a.angles, b.angles)
    np.testing.assert_array_equal(a.translation, b.translation)
    np.testing.assert_array_equal(a.stretch, b.stretch)
    assert a.degrees == b.degrees and a.first_frame == b.first_frame


def test_reads_cmu_motion(mocap):
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    assert motion.num_frames == 2751 and motion.frame_rate == 120.0
    assert motion.duration == pytest.approx(2751 / 120)
    assert motion.degrees and motion.first_frame == 1
    first = motion.posture(0)
    np.testing.assert_allclose(first.root_translation, [9.37216, 17.8693, -17.3198])
    np.testing.assert_allclose(first.angles[0], [-2.01677, -7.59696, -3.23164])
    np.testing.assert_allclose(first.angles[skeleton.bone_index("lradius")], [136.231, 0, 0])
    np.testing.assert_allclose(first.angles[skeleton.bone_index("rhand")], [-17.4806, 0, -21.0413])
    # Bones without dofs are zero, and so are axes a bone lacks.
    assert not first.angles[skeleton.bone_index("lhipjoint")].any()
    assert not motion.angles[:, ~skeleton.dof_mask].any()


def test_frame_rate_override(mocap):
    skeleton = read_asf(mocap / "skeleton.asf")
    motion = read_amc(mocap / "walk.amc", skeleton, frame_rate=60)
    assert motion.frame_rate == 60 and motion.duration == pytest.approx(173 / 60)
    with pytest.raises(ValueError, match="frame_rate"):
        read_amc(mocap / "walk.amc", skeleton, frame_rate=0)


def test_single_frame_file(mocap):
    skeleton = read_asf(mocap / "skeleton.asf")
    motion = read_amc(mocap / "ik_pose.amc", skeleton)
    assert motion.num_frames == 1
    np.testing.assert_allclose(
        motion.angles[0, skeleton.bone_index("lclavicle"), 1:], [-6.12195e-15, -5.91384e-15]
    )


def test_fast_and_careful_readers_agree(mocap):
    skeleton = read_asf(mocap / "01.asf")
    text = (mocap / "01_01.amc").read_text()
    lines = text.split("\n")
    start = lines.index("1")
    layout = _Layout(skeleton)
    fast = _fast_values("\n".join(lines[start:]), layout)
    assert fast is not None
    careful = _careful_values("01_01.amc", lines, start, layout)
    assert fast[0] == careful[0] == 1
    np.testing.assert_array_equal(fast[1], careful[1])


def test_bones_in_any_order_and_comments(mocap, tmp_path):
    skeleton = read_asf(mocap / "skeleton.asf")
    motion = read_amc(mocap / "walk.amc", skeleton)
    write_amc(tmp_path / "walk.amc", motion.posture(3))
    lines = (tmp_path / "walk.amc").read_text().splitlines()
    header, body = lines[:4], lines[4:]
    shuffled = header + ["# a comment", body[5], body[0], *body[6:], *body[1:5]]
    frames = shuffled + ["2  # second frame"] + list(reversed(body))
    (tmp_path / "shuffled.amc").write_text("\n".join(frames) + "\n")
    reread = read_amc(tmp_path / "shuffled.amc", skeleton)
    assert reread.num_frames == 2
    np.testing.assert_array_equal(reread.angles[0], motion.angles[3])
    np.testing.assert_array_equal(reread.angles[1], motion.angles[3])


def test_bone_omitted_in_every_frame_is_zero(mocap, tmp_path):
    skeleton = read_asf(mocap / "skeleton.asf")
    text = (mocap / "walk.amc").read_text().splitlines()
    kept = [line for line in text if not line.startswith("lthumb ")]
    (tmp_path / "no_thumb.amc").write_text("\n".join(kept) + "\n")
    motion = read_amc(tmp_path / "no_thumb.amc", skeleton)
    assert motion.num_frames == 173
    assert not motion.angles[:, skeleton.bone_index("lthumb")].any()


@pytest.mark.parametrize(
    "files",
    [("01.asf", "01_01.amc"), ("skeleton.asf", "walk.amc"), ("skeleton.asf", "ik_pose.amc")],
)
def test_read_write_read_round_trip(mocap, tmp_path, files):
    skeleton = read_asf(mocap / files[0])
    motion = read_amc(mocap / files[1], skeleton)
    write_amc(tmp_path / "out.amc", motion)
    assert_same_motion(read_amc(tmp_path / "out.amc", skeleton), motion)


def test_round_trip_of_project_assets_and_postures(assets, tmp_path):
    skeleton = read_asf(assets / "skeleton.asf")
    for name in ("walk", "wave", "rest"):
        motion = read_amc(assets / f"{name}.amc", skeleton)
        write_amc(tmp_path / "out.amc", motion)
        assert_same_motion(read_amc(tmp_path / "out.amc", skeleton), motion)
    posture = Posture.rest(skeleton, degrees=False)
    posture.angles[skeleton.bone_index("lfemur")] = [0.1, -0.2, 0.3]
    write_amc(tmp_path / "posture.amc", posture)
    reread = read_amc(tmp_path / "posture.amc", skeleton)
    assert reread.num_frames == 1 and not reread.degrees
    np.testing.assert_array_equal(reread.angles[0], posture.angles)


def test_write_is_atomic(assets, tmp_path, monkeypatch):
    skeleton = read_asf(assets / "skeleton.asf")
    motion = read_amc(assets / "walk.amc", skeleton)
    target = tmp_path / "walk.amc"
    target.write_text("old content\n")

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_amc(target, motion, skeleton)
    assert target.read_text() == "old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.amc"]


def test_write_needs_a_skeleton_only_when_the_motion_has_none(assets, tmp_path):
    skeleton = read_asf(assets / "skeleton.asf")
    motion = read_amc(assets / "wave.amc", skeleton)
    assert motion.skeleton is skeleton and motion.posture(5).skeleton is skeleton
    assert Posture.rest(skeleton).skeleton is skeleton
    bare = Posture(motion.angles[0], motion.translation[0], motion.stretch[0])
    with pytest.raises(ValueError, match="needs the skeleton"):
        write_amc(tmp_path / "bare.amc", bare)
    write_amc(tmp_path / "bare.amc", bare, skeleton)
    np.testing.assert_array_equal(
        read_amc(tmp_path / "bare.amc", skeleton).angles[0], motion.angles[0]
    )
