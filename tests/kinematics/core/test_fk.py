"""Forward kinematics against hand computation, a naive reference and invariants."""

import numpy as np
import pytest

from kinematics import Motion, Posture, forward_kinematics, read_amc, read_asf, write_amc
from kinematics.core.rotations import euler_to_matrix


def reference_pose(skeleton, posture):
    """Textbook per-bone loop of the formula in docs/conventions.md, one frame, no compiled code."""
    angles = posture.radians()
    rotation = np.zeros((skeleton.num_bones, 3, 3))
    start = np.zeros((skeleton.num_bones, 3))
    end = np.zeros((skeleton.num_bones, 3))
    for b in range(skeleton.num_bones):
        frame = skeleton.axis[b]
        local = frame @ euler_to_matrix(angles[b][None], skeleton.rotation_order[b])[0] @ frame.T
        p = skeleton.parent[b]
        if p < 0:
            rotation[b] = local
            start[b] = end[b] = posture.translation[0]
            continue
        rotation[b] = rotation[p] @ local
        start[b] = end[p]
        end[b] = start[b] + rotation[b] @ skeleton.direction[b] * skeleton.length[b]
    return start, end, rotation


def tiny_posture(root_rx=0.0, upper_rx=0.0, lower_rz=0.0):
    angles = np.zeros((3, 3))
    angles[0, 0], angles[1, 0], angles[2, 2] = root_rx, upper_rx, lower_rz
    translation = np.zeros((3, 3))
    translation[0] = (1, 2, 3)
    return Posture(angles, translation, np.zeros(3), degrees=True)


def test_hand_computed_skeleton(tiny_asf):
    skeleton = read_asf(tiny_asf)
    rest = forward_kinematics(skeleton, tiny_posture())
    np.testing.assert_allclose(rest.end, [[1, 2, 3], [3, 2, 3], [3, 3, 3]], atol=1e-12)
    # upper's axis C = Rz(90) turns its rx into a rotation about world y.
    bent = forward_kinematics(skeleton, tiny_posture(upper_rx=90, lower_rz=90))
    np.testing.assert_allclose(bent.end, [[1, 2, 3], [1, 2, 1], [1, 2, 2]], atol=1e-12)
    # The root's orientation Rz(90) likewise turns the root's rx about world y.
    turned = forward_kinematics(skeleton, tiny_posture(root_rx=90, upper_rx=90, lower_rz=90))
    np.testing.assert_allclose(turned.end, [[1, 2, 3], [-1, 2, 3], [0, 2, 3]], atol=1e-12)
    np.testing.assert_allclose(turned.start[1:], turned.end[[0, 1]], atol=1e-12)
    np.testing.assert_allclose(turned.rotation[1], np.diag([-1.0, 1.0, -1.0]), atol=1e-12)


def test_matches_reference_on_real_motion(mocap):
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    pose = forward_kinematics(skeleton, motion)
    assert pose.start.shape == pose.end.shape == (2751, 31, 3)
    assert pose.rotation.shape == (2751, 31, 3, 3)
    for frame in (0, 1000, 2750):
        start, end, rotation = reference_pose(skeleton, motion.posture(frame))
        np.testing.assert_allclose(pose.start[frame], start, atol=1e-10)
        np.testing.assert_allclose(pose.end[frame], end, atol=1e-10)
        np.testing.assert_allclose(pose.rotation[frame], rotation, atol=1e-12)


def test_posture_matches_motion_frame(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    motion = read_amc(assets / "walk.amc", skeleton)
    whole = forward_kinematics(skeleton, motion)
    single = forward_kinematics(skeleton, motion.posture(42))
    assert single.end.shape == (31, 3)
    np.testing.assert_array_equal(single.end, whole.end[42])


@pytest.mark.parametrize("files", [("01.asf", "01_01.amc"), ("skeleton.asf", "walk.amc")])
def test_bone_lengths_preserved_in_every_frame(mocap, files):
    skeleton = read_asf(mocap / files[0])
    pose = forward_kinematics(skeleton, read_amc(mocap / files[1], skeleton))
    lengths = np.linalg.norm(pose.end - pose.start, axis=-1)
    np.testing.assert_allclose(lengths, np.broadcast_to(skeleton.length, lengths.shape), atol=1e-9)


def test_project_motions_keep_lengths(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    for name in ("walk", "wave", "rest"):
        pose = forward_kinematics(skeleton, read_amc(assets / f"{name}.amc", skeleton))
        lengths = np.linalg.norm(pose.end - pose.start, axis=-1)
        np.testing.assert_allclose(
            lengths, np.broadcast_to(skeleton.length, lengths.shape), atol=1e-9
        )


@pytest.mark.parametrize("name", ["01.asf", "skeleton.asf"])
def test_zero_angles_give_rest_pose(mocap, name):
    skeleton = read_asf(mocap / name)
    pose = forward_kinematics(skeleton, Posture.rest(skeleton))
    expected = skeleton.ancestry @ (skeleton.direction * skeleton.length[:, None])
    np.testing.assert_allclose(pose.end, expected + skeleton.root_position, atol=1e-12)
    np.testing.assert_allclose(
        pose.rotation, np.broadcast_to(np.eye(3), pose.rotation.shape), atol=1e-12
    )


def test_root_follows_translation(mocap):
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    pose = forward_kinematics(skeleton, motion)
    np.testing.assert_array_equal(pose.start[:, 0], motion.root_translation)
    np.testing.assert_array_equal(pose.end[:, 0], motion.root_translation)
    np.testing.assert_allclose(motion.root_translation[0], [9.37216, 17.8693, -17.3198])
    shifted = motion.copy()
    shifted.translation[:, 0] += (1.0, -2.0, 0.5)
    moved = forward_kinematics(skeleton, shifted)
    np.testing.assert_allclose(
        moved.end - pose.end, np.broadcast_to([1.0, -2.0, 0.5], pose.end.shape), atol=1e-9
    )


def test_degrees_and_radians_files_agree(mocap, tmp_path):
    skeleton = read_asf(mocap / "skeleton.asf")
    motion = read_amc(mocap / "walk.amc", skeleton)
    in_radians = motion.copy()
    in_radians.angles = np.radians(motion.angles)
    in_radians.degrees = False
    write_amc(tmp_path / "walk_rad.amc", in_radians)
    assert ":RADIANS" in (tmp_path / "walk_rad.amc").read_text()
    reread = read_amc(tmp_path / "walk_rad.amc", skeleton)
    assert not reread.degrees
    np.testing.assert_allclose(
        forward_kinematics(skeleton, reread).end,
        forward_kinematics(skeleton, motion).end,
        atol=1e-10,
    )


def test_translation_and_stretch_dofs(tmp_path):
    text = """:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    name slider
    direction 1 0 0
    length 1
    axis 0 0 90 XYZ
    dof tx l
  end
:hierarchy
  begin
    root slider
  end
"""
    (tmp_path / "s.asf").write_text(text)
    skeleton = read_asf(tmp_path / "s.asf")
    (tmp_path / "s.amc").write_text(":DEGREES\n1\nroot 0 0 0 0 0 0\nslider 2 0.5\n")
    motion = read_amc(tmp_path / "s.amc", skeleton)
    pose = forward_kinematics(skeleton, motion)
    # tx moves the start along the bone's local x, which C = Rz(90) turns to world y.
    np.testing.assert_allclose(pose.start[0, 1], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(pose.end[0, 1], [1.5, 2, 0], atol=1e-12)


def test_accepts_motion_built_from_postures(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    motion = read_amc(assets / "wave.amc", skeleton)
    rebuilt = Motion.from_postures([motion.posture(i) for i in range(5)])
    np.testing.assert_array_equal(
        forward_kinematics(skeleton, rebuilt).end, forward_kinematics(skeleton, motion).end[:5]
    )
