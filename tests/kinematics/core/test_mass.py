"""Segment masses (de Leva 1996) by bone names, and the centre of mass against hand computation."""

import re

import numpy as np
import pytest
from bvh_humanoid import BODY, humanoid_bvh, joint_name

from kinematics import (
    Posture,
    SegmentMasses,
    center_of_mass,
    forward_kinematics,
    read_amc,
    read_asf,
    read_bvh,
    segment_masses,
)
from kinematics.core.mass import DE_LEVA, LIMBS, TRUNK

SMPL = {
    "hips": "Pelvis",
    "spine": "Spine1",
    "chest": "Spine3",
    "neck": "Neck",
    "head": "Head",
    "clavicle": "{}_Collar",
    "arm": "{}_Shoulder",
    "forearm": "{}_Elbow",
    "hand": "{}_Wrist",
    "thigh": "{}_Hip",
    "shin": "{}_Knee",
    "foot": "{}_Ankle",
    "toe": "{}_Foot",
}
RIGIFY = {
    "hips": "DEF-spine",
    "spine": "DEF-spine.001",
    "chest": "DEF-spine.003",
    "neck": "DEF-spine.004",
    "head": "DEF-spine.006",
    "clavicle": "DEF-shoulder.{}",
    "arm": "DEF-upper_arm.{}",
    "forearm": "DEF-forearm.{}",
    "hand": "DEF-hand.{}",
    "thigh": "DEF-thigh.{}",
    "shin": "DEF-shin.{}",
    "foot": "DEF-foot.{}",
    "toe": "DEF-toe.{}",
}


def renamed_humanoid(tmp_path, names: dict, sides=("L", "R"), name="renamed.bvh"):
    """The test humanoid (LAFAN1 names) with every joint renamed by role, read back."""
    renamed = {}
    for role, _, _ in BODY:
        part = role if role in ("hips", "spine", "chest", "neck", "head") else role[1:]
        renamed[joint_name(role, "lafan")] = names[part].format(sides[role[0] == "r"])
    text = re.sub(
        r"(ROOT|JOINT) (\S+)\n",
        lambda found: f"{found[1]} {renamed[found[2]]}\n",
        humanoid_bvh("lafan"),
    )
    path = tmp_path / name
    path.write_text(text)
    return read_bvh(path)


def humanoid(tmp_path, scheme="lafan"):
    path = tmp_path / f"{scheme}.bvh"
    path.write_text(humanoid_bvh(scheme))
    return read_bvh(path)


def test_table_totals_match_de_leva():
    table = {row.segment: row for row in DE_LEVA}
    total = (
        table["head"].mass
        + sum(table[n].mass for n in TRUNK)
        + 2 * sum(table[n].mass for n in LIMBS)
    )
    assert total == pytest.approx(100.0, abs=1e-9)
    # de Leva's trunk from the seventh cervical vertebra to the mid-hip: 43.46 %, 603.3 mm.
    assert sum(table[n].mass for n in TRUNK) == pytest.approx(43.46, abs=1e-9)
    assert sum(table[n].length for n in TRUNK) == pytest.approx(603.3, abs=1e-9)
    assert (table["thigh"].mass, table["thigh"].center) == (14.16, 40.95)


def test_cmu_01_gets_its_named_segments(mocap):
    skeleton = read_asf(mocap / "01.asf")
    masses = segment_masses(skeleton)
    share = dict(zip(skeleton.bone_names, masses.mass, strict=True))
    assert masses.mass.sum() == pytest.approx(1.0, abs=1e-12)
    assert "CMU ASF" in masses.source
    for side in "lr":
        assert share[f"{side}femur"] == pytest.approx(0.1416)
        assert share[f"{side}tibia"] == pytest.approx(0.0433)
        assert share[f"{side}foot"] == pytest.approx(0.0137)
        assert share[f"{side}humerus"] == pytest.approx(0.0271)
        assert share[f"{side}radius"] == pytest.approx(0.0162)
        assert share[f"{side}hand"] == pytest.approx(0.0061)
        for folded in ("hipjoint", "toes", "clavicle", "wrist", "fingers", "thumb"):
            assert share[f"{side}{folded}"] == 0.0
    assert share["lowerback"] == pytest.approx(0.1117)
    assert share["upperback"] == pytest.approx(0.1633)
    assert share["thorax"] == pytest.approx(0.1596)
    neck_and_head = share["lowerneck"] + share["upperneck"] + share["head"]
    assert neck_and_head == pytest.approx(0.0694)
    femur = skeleton.bone_index("lfemur")
    assert masses.center[femur] == pytest.approx(0.4095)
    assert masses.segments[femur] == "left thigh"
    assert ((masses.center >= 0) & (masses.center <= 1)).all()
    shown = str(masses)
    assert "lfemur" in shown and "left thigh" in shown and "100.00" in shown
    assert "lfingers" in shown.splitlines()[-1]  # listed among the bones without mass


@pytest.mark.parametrize(
    ("scheme", "convention"),
    [("mixamo", "Mixamo"), ("cmu", "CMU"), ("lafan", "LAFAN1"), ("smpl", "SMPL"),
     ("smpl words", "SMPL"), ("rigify", "Rigify")],
)  # fmt: skip
def test_bvh_rigs_get_named_segments(tmp_path, scheme, convention):
    if scheme == "smpl":
        skeleton, _ = renamed_humanoid(tmp_path, SMPL)
    elif scheme == "smpl words":
        words = {part: name.lower() for part, name in SMPL.items()}
        skeleton, _ = renamed_humanoid(tmp_path, words, sides=("left", "right"))
    elif scheme == "rigify":
        skeleton, _ = renamed_humanoid(tmp_path, RIGIFY)
    else:
        skeleton, _ = humanoid(tmp_path, scheme)
    masses = segment_masses(skeleton)
    assert convention in masses.source
    assert masses.mass.sum() == pytest.approx(1.0, abs=1e-12)
    by_segment = {}
    for bone, carried in enumerate(masses.segments):
        for segment in filter(None, carried.split(", ")):
            by_segment[segment] = bone
    assert len(by_segment) == 16  # head, three trunk parts, six segments a side
    thigh = by_segment["left thigh"]
    assert masses.mass[thigh] == pytest.approx(0.1416)
    assert masses.center[thigh] == pytest.approx(0.4095)
    # Every rig is the same body, so the masses land on the same places.
    reference = segment_masses(humanoid(tmp_path, "lafan")[0])
    np.testing.assert_allclose(masses.mass, reference.mass, atol=1e-12)
    np.testing.assert_allclose(masses.center, reference.center, atol=1e-12)


def test_unknown_rig_gets_mass_by_bone_length(tmp_path):
    names = {part: f"bone_{part}_{{}}" for part in SMPL}
    skeleton, _ = renamed_humanoid(tmp_path, names)
    masses = segment_masses(skeleton)
    assert "length" in masses.source
    np.testing.assert_allclose(masses.mass, skeleton.length / skeleton.length.sum())
    np.testing.assert_array_equal(masses.center, np.where(skeleton.length > 0, 0.5, 0.0))
    # One required part missing (no head) is not the table either.
    headless = dict(SMPL, head="Skull")
    assert "length" in segment_masses(renamed_humanoid(tmp_path, headless)[0]).source


def test_center_of_a_symmetric_pose_lies_on_the_symmetry_plane(tmp_path):
    skeleton, motion = humanoid(tmp_path, "mixamo")
    center = center_of_mass(skeleton, motion)
    assert center.shape == (3, 3)
    np.testing.assert_allclose(center[:, 0], 0.0, atol=1e-12)  # x = 0: between left and right
    assert center[1, 1] < center[0, 1]  # arms down lower it


def test_hand_computed_center_of_the_t_pose(tmp_path):
    """The humanoid's T-pose in metres (tests/support/bvh_humanoid.py), segment by segment."""
    skeleton, motion = humanoid(tmp_path, "lafan")
    trunk = 0.5  # root (y = 1) to the neck (y = 1.5), straight up
    upper = 1.5 - trunk * (0.5066 * 242.1) / 603.3
    middle = 1.5 - trunk * (242.1 + 0.4502 * 215.5) / 603.3
    lower = 1.5 - trunk * (242.1 + 215.5 + 0.6115 * 145.7) / 603.3
    head = 1.75 - 0.5002 * 0.25  # vertex (y = 1.75) to the neck
    foot = 0.4415 * 0.18 / 0.13  # along ankle -> toe base (0.13 m), then the toe (0.05 m)
    points = [
        (15.96, (0, upper, 0)),
        (16.33, (0, middle, 0)),
        (11.17, (0, lower, 0)),
        (6.94, (0, head, 0)),
    ]
    for x in (1, -1):
        points += [
            (14.16, (0.1 * x, 0.95 - 0.4095 * 0.45, 0)),
            (4.33, (0.1 * x, 0.5 - 0.4395 * 0.42, 0)),
            (1.37, (0.1 * x, 0.08 - 0.05 * foot, 0.12 * foot)),
            (2.71, ((0.17 + 0.5772 * 0.28) * x, 1.45, 0)),
            (1.62, ((0.45 + 0.4574 * 0.25) * x, 1.45, 0)),
            (0.61, ((0.70 + 0.79 * 0.10) * x, 1.45, 0)),  # no fingers: wrist to the hand's end
        ]
    expected = sum(m * np.array(p) for m, p in points) / sum(m for m, _ in points)
    center = center_of_mass(skeleton, motion.posture(0))
    np.testing.assert_allclose(center, expected * 100, atol=1e-9)  # the file is in centimetres


def along(points, fraction):
    """The point at ``fraction`` of the polyline through ``points``, by length."""
    points = np.asarray(points)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    reach = fraction * steps.sum()
    for i, step in enumerate(steps):
        if reach <= step:
            return points[i] + reach / step * (points[i + 1] - points[i])
        reach -= step
    return points[-1]


def test_hand_computed_center_of_a_cmu_frame(mocap):
    """Frame 1000 of 01_01, from the posed landmarks and de Leva's numbers directly."""
    skeleton = read_asf(mocap / "01.asf")
    posture = read_amc(mocap / "01_01.amc", skeleton).posture(1000)
    pose = forward_kinematics(skeleton, posture)

    def start(name):
        return pose.start[skeleton.bone_index(name)]

    def end(name):
        return pose.end[skeleton.bone_index(name)]

    neck = start("lowerneck")
    spine = [neck, start("thorax"), start("upperback"), start("lowerback")]  # down to the root
    points = [
        (6.94, along([end("head"), start("head"), start("upperneck"), neck], 0.5002)),
        (15.96, along(spine, 0.5066 * 242.1 / 603.3)),
        (16.33, along(spine, (242.1 + 0.4502 * 215.5) / 603.3)),
        (11.17, along(spine, (457.6 + 0.6115 * 145.7) / 603.3)),
    ]
    for s in "lr":
        points += [
            (14.16, along([start(f"{s}femur"), start(f"{s}tibia")], 0.4095)),
            (4.33, along([start(f"{s}tibia"), start(f"{s}foot")], 0.4395)),
            (1.37, along([start(f"{s}foot"), end(f"{s}foot"), end(f"{s}toes")], 0.4415)),
            (2.71, along([start(f"{s}humerus"), start(f"{s}radius")], 0.5772)),
            (1.62, along([start(f"{s}radius"), end(f"{s}radius"), end(f"{s}wrist")], 0.4574)),
            (0.61, along([start(f"{s}hand"), end(f"{s}hand")], 0.79)),
        ]
    expected = sum(m * p for m, p in points) / sum(m for m, _ in points)
    np.testing.assert_allclose(center_of_mass(skeleton, posture), expected, atol=1e-9)
    np.testing.assert_allclose(center_of_mass(skeleton, pose), expected, atol=1e-9)


def test_motion_and_posture_results_agree(mocap):
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    centers = center_of_mass(skeleton, motion)
    assert centers.shape == (motion.num_frames, 3)
    for frame in (0, 700, 2750):
        np.testing.assert_allclose(
            centers[frame], center_of_mass(skeleton, motion.posture(frame)), atol=1e-12
        )
    # The body moves about in 01_01: the centre is not one point.
    assert np.ptp(centers[:, 1]) > 1.0


def test_given_masses_any_scale_and_checked(mocap):
    skeleton = read_asf(mocap / "01.asf")
    rest = Posture.rest(skeleton)
    masses = segment_masses(skeleton)
    kilograms = SegmentMasses(
        masses.bone_names, masses.mass * 73.0, masses.center, masses.segments, "73 kg"
    )
    np.testing.assert_allclose(
        center_of_mass(skeleton, rest, kilograms), center_of_mass(skeleton, rest), atol=1e-12
    )
    only_head = np.zeros(skeleton.num_bones)
    only_head[skeleton.bone_index("head")] = 1.0
    ends = SegmentMasses(masses.bone_names, only_head, only_head, masses.segments, "head top")
    head_top = forward_kinematics(skeleton, rest).end[skeleton.bone_index("head")]
    np.testing.assert_allclose(center_of_mass(skeleton, rest, ends), head_top, atol=1e-12)
    wrong = [
        (SegmentMasses(masses.bone_names[::-1], masses.mass, masses.center, (), ""), "other bones"),
        (SegmentMasses(masses.bone_names, -masses.mass, masses.center, (), ""), ">= 0"),
        (SegmentMasses(masses.bone_names, masses.mass[:3], masses.center, (), ""), "shape"),
        (SegmentMasses(masses.bone_names, masses.mass, masses.center * np.nan, (), ""), "finite"),
    ]
    for bad, message in wrong:
        with pytest.raises(ValueError, match=message):
            center_of_mass(skeleton, rest, bad)
    with pytest.raises(ValueError, match="SegmentMasses"):
        center_of_mass(skeleton, rest, masses.mass)
