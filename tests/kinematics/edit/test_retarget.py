"""Retargeting: the same skeleton gives the motion back; other subjects, rigs, rest poses, up axes
and names get the source's segment directions, heading, scaled root and locked feet."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest
from bvh_humanoid import humanoid_bvh
from rigs import angles_between, limb_segments, mixamo_joints, mixamo_rig, rig_bvh, smpl_rig

from kinematics import (
    FormatError,
    RetargetMap,
    detect_contacts,
    find_retarget_map,
    forward_kinematics,
    lock_feet,
    plan_locks,
    read_amc,
    read_asf,
    read_bvh,
    read_gltf,
    read_retarget_map,
    retarget,
    write_bvh,
    write_gltf,
    write_retarget_map,
)
from kinematics.core.body import body_segments
from kinematics.core.rotations import rotation_between
from kinematics.edit.retarget_plan import RetargetPlan


@pytest.fixture(scope="module")
def course(assets):
    """The project's own CMU-like skeleton (T-pose, y up) and its walk."""
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


@pytest.fixture(scope="module")
def rigs(tmp_path_factory):
    """The Mixamo-named A-pose rig and the SMPL-named z-up rig (skeletons only)."""
    folder = tmp_path_factory.mktemp("rigs")
    return read_bvh(mixamo_rig(folder))[0], read_bvh(smpl_rig(folder))[0]


@pytest.fixture(scope="module")
def subject(mocap):
    """CMU subject 01 and a third of its 01_01 capture (every third frame)."""
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    rows = slice(None, None, 3)
    thinned = replace(
        motion,
        angles=motion.angles[rows],
        translation=motion.translation[rows],
        stretch=motion.stretch[rows],
        frame_rate=40.0,
    )
    return skeleton, thinned


def direction_errors(source, motion, target, result) -> np.ndarray:
    """Angles (degrees) between the source's and the target's limb segments and trunk."""
    turn = RetargetPlan(source, target).turn
    ours = limb_segments(source, forward_kinematics(source, motion))
    theirs = limb_segments(target, forward_kinematics(target, result))
    return np.concatenate([angles_between(ours[name] @ turn.T, theirs[name]) for name in ours])


def test_the_same_skeleton_gives_the_motion_back(course, subject):
    for skeleton, motion in (course, subject):
        back = retarget(skeleton, motion, skeleton, feet=False)
        assert back.skeleton is skeleton and back.num_frames == motion.num_frames
        assert np.abs(back.angles - motion.angles).max() < 1e-9
        assert np.abs(back.translation - motion.translation).max() < 1e-9
        assert (back.frame_rate, back.first_frame) == (motion.frame_rate, motion.first_frame)
    skeleton, motion = course
    locked = lock_feet(
        skeleton, motion, plan_locks(skeleton, motion, detect_contacts(skeleton, motion))
    )
    assert np.allclose(retarget(skeleton, motion, skeleton).angles, locked.motion.angles, atol=1e-6)


def test_the_same_bvh_skeleton_gives_the_motion_back(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(humanoid_bvh(scheme="lafan", frames=6))
    skeleton, motion = read_bvh(path)
    back = retarget(skeleton, motion, skeleton, feet=False)
    assert np.abs(back.angles - motion.angles).max() < 1e-9
    assert np.abs(back.translation - motion.translation).max() < 1e-9


def test_cmu_subject_onto_another_subject(subject, mocap):
    source, motion = subject
    target = read_asf(mocap / "skeleton.asf")
    result = retarget(source, motion, target)
    assert result.skeleton is target and result.num_frames == motion.num_frames
    errors = direction_errors(source, motion, target, result)
    assert np.median(errors) <= 5.0 and np.percentile(errors, 95) <= 15.0
    assert np.isfinite(result.angles).all() and not result.angles[:, ~target.dof_mask].any()


def test_onto_a_mixamo_named_a_pose_rig(course, rigs, tmp_path):
    source, motion = course
    mixamo = rigs[0]
    mapping = find_retarget_map(source, mixamo)
    assert (("lhumerus",), ("mixamorig:LeftArm",)) in mapping.groups
    assert (("lowerneck", "upperneck"), ("mixamorig:Neck",)) in mapping.groups
    result = retarget(source, motion, mixamo)
    errors = direction_errors(source, motion, mixamo, result)
    assert np.median(errors) <= 1.0 and np.percentile(errors, 95) <= 15.0
    # The source's rest (a T-pose) on the A-pose rig: its arms level, not 45 degrees down.
    rest = replace(
        motion,
        angles=np.zeros_like(motion.angles[:1]),
        translation=motion.translation[:1],
        stretch=motion.stretch[:1],
    )
    level = forward_kinematics(mixamo, retarget(source, rest, mixamo, feet=False))
    for side in ("Left", "Right"):
        shoulder = level.start[0, mixamo.bone_index(f"mixamorig:{side}Arm")]
        wrist = level.start[0, mixamo.bone_index(f"mixamorig:{side}Hand")]
        assert abs(wrist[1] - shoulder[1]) < 1e-6 * np.linalg.norm(wrist - shoulder)
    fingers = [
        b for b, name in enumerate(mixamo.bone_names) if "Hand" in name and name[-1].isdigit()
    ]
    assert fingers and not result.angles[:, fingers].any(), "unmapped joints stay at rest"
    path = tmp_path / "walk-mixamo.bvh"
    write_bvh(path, mixamo, result)
    again, read_back = read_bvh(path)
    assert again.bone_names == mixamo.bone_names
    ends = forward_kinematics(again, read_back).end - forward_kinematics(mixamo, result).end
    assert np.abs(ends).max() < 1e-6


def test_a_bvh_source_onto_an_asf_target(course, tmp_path):
    path = tmp_path / "arms-down.bvh"
    path.write_text(humanoid_bvh(scheme="cmu", frames=5))
    source, motion = read_bvh(path)
    target = course[0]
    result = retarget(source, motion, target, feet=False)
    pose, ours = forward_kinematics(target, result), forward_kinematics(source, motion)
    for arm, theirs in (("lhumerus", "LeftArm"), ("rhumerus", "RightArm")):
        bone, joint = target.bone_index(arm), source.bone_index(theirs)
        down = angles_between(ours.end[1, joint] - ours.start[1, joint], [0, -1, 0])
        assert down == pytest.approx(10.0), "the humanoid's second frame: arms 80 degrees down"
        assert angles_between(pose.end[1, bone] - pose.start[1, bone], [0, -1, 0]) < down + 1.0
        assert angles_between(pose.end[0, bone] - pose.start[0, bone], [0, -1, 0]) > 85.0
    plan = RetargetPlan(source, target)
    steps = np.diff(result.translation[2:, 0], axis=0)  # the source walks 10 cm a frame along z
    assert np.allclose(steps, [0.0, 0.0, 10.0 * plan.scale], atol=1e-9)
    assert direction_errors(source, motion, target, result).max() < 3.0


def test_a_cmu_capture_as_bvh_retargets_as_the_asf_does(subject, mocap, tmp_path):
    source, motion = subject
    write_bvh(tmp_path / "01_01.bvh", source, motion)
    bvh_source, bvh_motion = read_bvh(tmp_path / "01_01.bvh")
    target = read_asf(mocap / "skeleton.asf")
    from_asf = retarget(source, motion, target, feet=False)
    from_bvh = retarget(bvh_source, bvh_motion, target, feet=False)
    ends = forward_kinematics(target, from_asf).end - forward_kinematics(target, from_bvh).end
    assert np.abs(ends).max() < 1e-4


def test_a_z_up_target_stands_up_and_keeps_the_heading(course, rigs):
    source, motion = course
    smpl = rigs[1]
    result = retarget(source, motion, smpl)
    pose = forward_kinematics(smpl, result)
    head, pelvis = smpl.bone_index("Head"), smpl.bone_index("Pelvis")
    assert (pose.start[:, head, 2] - pose.start[:, pelvis, 2] > 0.4).all(), "z up, upright"
    walked = motion.root_translation[-1] - motion.root_translation[0]  # along +z, y up
    moved = result.root_translation[-1] - result.root_translation[0]
    plan = RetargetPlan(source, smpl)
    assert np.allclose(moved[:2], plan.scale * np.array([walked[0], -walked[2]]), atol=1e-9)
    errors = direction_errors(source, motion, smpl, result)
    assert np.median(errors) <= 1.0 and np.percentile(errors, 95) <= 15.0


def facing(skeleton, pose, up: int) -> np.ndarray:
    """The horizontal way the hips face, per frame (F, 3): (left hip - right hip) x up."""
    parts = body_segments(skeleton)
    left = pose.start[:, parts["left thigh"][0]] - pose.start[:, parts["right thigh"][0]]
    forward = np.cross(left, np.eye(3)[up])
    forward[:, up] = 0.0
    return forward


def test_a_rig_facing_another_way_at_rest_keeps_the_source_heading(course, tmp_path):
    turned = []
    for name, parent, (x, y, z) in mixamo_joints():
        turned.append((name, parent, (z, y, -x)))  # a quarter turn about y: facing +x
    (tmp_path / "sideways.bvh").write_text(rig_bvh(turned, prefix="mixamorig:"))
    target, _ = read_bvh(tmp_path / "sideways.bvh")
    source, motion = course
    result = retarget(source, motion, target, feet=False)
    ours = facing(source, forward_kinematics(source, motion), 1)
    theirs = facing(target, forward_kinematics(target, result), 1)
    assert angles_between(ours, theirs).max() < 1.0
    assert direction_errors(source, motion, target, result).max() < 1.0


def test_several_bones_onto_one_and_one_onto_several(course, tmp_path):
    """CMU's spine of three onto the humanoid's two, and back with the spine bent."""
    path = tmp_path / "humanoid.bvh"
    path.write_text(humanoid_bvh(scheme="lafan", frames=4))
    humanoid, motion = read_bvh(path)
    cmu, walk = course
    mapping = find_retarget_map(cmu, humanoid)
    assert (("lowerback", "upperback", "thorax"), ("Spine", "Spine1")) in mapping.groups
    onto = retarget(cmu, walk, humanoid, feet=False)
    assert direction_errors(cmu, walk, humanoid, onto).max() < 1.0
    bent = motion.copy()
    for joint, angle in (("Spine", 20.0), ("Spine1", 30.0)):
        bent.angles[:, humanoid.bone_index(joint), 0] = angle  # forward, about x
    back = retarget(humanoid, bent, cmu, feet=False)
    assert direction_errors(humanoid, bent, cmu, back).max() < 1.0
    shares = [
        np.linalg.norm(back.angles[-1, cmu.bone_index(bone)])
        for bone in ("lowerback", "upperback", "thorax")
    ]
    assert all(10.0 < share < 30.0 for share in shares), f"the bend shared out: {shares}"


def test_root_height_and_stride_scale_with_the_legs(course, rigs):
    source, motion = course
    mixamo = rigs[0]
    plan = RetargetPlan(source, mixamo)
    thigh, shin, foot = (mixamo.bone_index(f"mixamorig:Left{p}") for p in ("UpLeg", "Leg", "Foot"))
    rest = plan.target_rest
    legs = np.linalg.norm(rest.start[shin] - rest.start[thigh]) + np.linalg.norm(
        rest.start[foot] - rest.start[shin]
    )
    assert 0.5 * legs < plan.scale * 15.0 < 2.0 * legs  # the course skeleton's legs: ~15 units
    result = retarget(source, motion, mixamo, feet=False)
    stride = np.diff(result.root_translation, axis=0)
    assert np.allclose(stride, plan.scale * np.diff(motion.root_translation, axis=0), atol=1e-9)
    low = forward_kinematics(mixamo, result).end[..., 1].min(axis=1)
    assert np.abs(np.percentile(low, 5)) < 0.05 * legs, "the feet on the floor"


def test_feet_are_locked_on_the_source_contacts(course, rigs):
    source, motion = course
    mixamo = rigs[0]
    plan = RetargetPlan(source, mixamo)
    contacts = detect_contacts(source, motion)
    locked, loose = retarget(source, motion, mixamo), retarget(source, motion, mixamo, feet=False)
    source_pose = forward_kinematics(source, motion)
    for side, ours in (("Left", "lfoot"), ("Right", "rfoot")):
        mask = contacts.mask(ours)
        both = mask[1:] & mask[:-1]
        ankle = mixamo.bone_index(f"mixamorig:{side}Foot")

        def slide(pose, bone, both=both):
            steps = np.diff(pose.start[:, bone], axis=0)[both][:, [0, 2]]
            return np.linalg.norm(steps, axis=1).mean()

        source_slide = plan.scale * slide(source_pose, source.bone_index(ours))
        assert slide(forward_kinematics(mixamo, locked), ankle) <= 1.5 * source_slide
        assert slide(forward_kinematics(mixamo, locked), ankle) < slide(
            forward_kinematics(mixamo, loose), ankle
        )


def test_hands_can_stay_where_the_source_has_them_from_the_root(course, tmp_path):
    longer = []  # the Mixamo rig with longer arms, so that the source's wrists are in reach
    for name, parent, offset in mixamo_joints():
        grow = 1.3 if re.search(r"(ForeArm|Hand)$", name) else 1.0
        longer.append((name, parent, tuple(grow * v for v in offset)))
    (tmp_path / "long-arms.bvh").write_text(rig_bvh(longer, prefix="mixamorig:"))
    target, _ = read_bvh(tmp_path / "long-arms.bvh")
    source, motion = course
    plan = RetargetPlan(source, target)
    ours = forward_kinematics(source, motion)
    for hands in (False, True):
        result = retarget(source, motion, target, feet=False, hands=hands)
        theirs = forward_kinematics(target, result)
        misses = []
        for arm, forearm in (("lradius", "LeftForeArm"), ("rradius", "RightForeArm")):
            reach = ours.end[:, source.bone_index(arm)] - ours.start[:, 0]
            held = theirs.end[:, target.bone_index(f"mixamorig:{forearm}")] - theirs.start[:, 0]
            misses.append(np.linalg.norm(held - plan.scale * reach, axis=1).max())
        if hands:
            assert max(misses) < 0.1, "kept within a millimetre"
        else:
            assert min(misses) > 5.0, "longer arms reach further without it"


def test_unmapped_target_joints_stay_at_rest(course, rigs):
    source, motion = course
    mixamo = rigs[0]
    legs = RetargetMap(
        (
            (("root",), ("mixamorig:Hips",)),
            (("lfemur",), ("mixamorig:LeftUpLeg",)),
            (("ltibia",), ("mixamorig:LeftLeg",)),
        )
    )
    result = retarget(source, motion, mixamo, legs, feet=False)
    moving = {
        mixamo.bone_index(n) for n in ("mixamorig:Hips", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg")
    }
    still = [b for b in range(mixamo.num_bones) if b not in moving]
    assert not result.angles[:, still].any() and result.angles[:, sorted(moving)].any()


def test_a_map_is_written_and_read_back(course, rigs, tmp_path):
    source, _ = course
    mapping = find_retarget_map(source, rigs[0])
    write_retarget_map(tmp_path / "map.json", mapping)
    assert read_retarget_map(tmp_path / "map.json", source, rigs[0]) == mapping
    text = '{"groups": [{"source": "root", "target": "mixamorig:Hips"}]}'
    (tmp_path / "short.json").write_text(text)
    short = read_retarget_map(tmp_path / "short.json", source, rigs[0])
    assert short.groups == ((("root",), ("mixamorig:Hips",)),)


BAD_MAPS = [
    ('{"groups": [\n  {"source": ["root"], "target": ["mixamorig:Hips"]\n', 3, "not valid JSON"),
    ('{"pairs": []}', 1, 'a "groups" list'),
    ('{"groups": [\n  "lhumerus"\n]}', 2, 'expected {"source": ..., "target": ...}'),
    (
        '{"groups": [\n  {"source": ["root"], "target": ["mixamorig:Hips"]},\n'
        '  {"source": ["lhumerous"], "target": ["mixamorig:LeftArm"]}\n]}',
        3,
        "bone 'lhumerous' is not a joint of .*did you mean lhumerus",
    ),
    (
        '{"groups": [\n  {"source": ["lhumerus"], "target": ["mixamorig:LeftArm"]},\n'
        '  {"source": ["lradius"],\n   "target": ["mixamorig:LeftArm"]}\n]}',
        4,
        "group 2: target bone mixamorig:LeftArm is in more than one group",
    ),
    (
        '{"groups": [\n  {"source": ["lhumerus",\n  "lfemur"],'
        ' "target": ["mixamorig:LeftArm"]}\n]}',
        3,
        "not a chain: lhumerus is not above lfemur",
    ),
    ('{"groups": [\n  {"source": [1, 2], "target": ["mixamorig:LeftArm"]}\n]}', 2, "list of names"),
    ('{"groups": [{"source": "root", "target": "mixamorig:Hips", "weight": 1}]}', 1, "expected"),
    ('{"groups": [{"source": [], "target": "mixamorig:Hips"}]}', 1, "chain is empty"),
]


@pytest.mark.parametrize(("text", "line", "message"), BAD_MAPS)
def test_a_bad_map_file_names_the_file_line_and_fault(course, rigs, tmp_path, text, line, message):
    path = tmp_path / "map.json"
    path.write_text(text)
    with pytest.raises(FormatError) as raised:
        read_retarget_map(path, course[0], rigs[0])
    assert raised.value.path == str(path) and raised.value.line == line
    assert re.search(message, raised.value.message), raised.value.message


def test_maps_that_do_not_fit_are_refused(course, tmp_path):
    source, motion = course
    with pytest.raises(ValueError, match="is not a joint of"):
        retarget(source, motion, source, RetargetMap(((("root",), ("nowhere",)),)))
    text = humanoid_bvh(scheme="lafan")
    for number, name in enumerate(sorted(set(re.findall(r"(?:JOINT|ROOT) (\S+)", text)))):
        text = re.sub(rf"\b{name}\b", f"bone{number}", text)
    (tmp_path / "plain.bvh").write_text(text)
    plain, _ = read_bvh(tmp_path / "plain.bvh")
    with pytest.raises(ValueError, match="could be paired by name; give a retarget map"):
        retarget(source, motion, plain)


def test_body_segments_by_names_and_hierarchy(course, rigs):
    cmu, (mixamo, smpl) = course[0], rigs

    def named(skeleton):
        return {k: [skeleton.bone_names[b] for b in v] for k, v in body_segments(skeleton).items()}

    assert named(cmu)["spine"] == ["lowerback", "upperback", "thorax"]
    assert named(cmu)["neck"] == ["lowerneck", "upperneck"]
    assert named(mixamo)["spine"] == ["mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Spine2"]
    assert named(mixamo)["left toes"] == ["mixamorig:LeftToeBase"]
    assert named(smpl)["left foot"] == ["L_Ankle"] and named(smpl)["left toes"] == ["L_Foot"]
    assert named(smpl)["right upper arm"] == ["R_Shoulder"]
    assert named(smpl)["hips"] == ["Pelvis"] and named(smpl)["head"] == ["Head"]


def twist(rotation: np.ndarray, direction: np.ndarray) -> float:
    """The angle (degrees) of ``rotation``'s turn about ``direction``, its swing taken out."""
    swing = rotation_between(direction, rotation @ direction)
    rest = swing.T @ rotation  # a turn about ``direction`` alone
    return float(np.degrees(np.arccos(np.clip((np.trace(rest) - 1.0) / 2.0, -1.0, 1.0))))


def test_the_twist_about_a_segment_is_kept_on_another_rest_pose(course, rigs):
    source, motion = course
    mixamo = rigs[0]
    posture = replace(
        motion,
        angles=np.zeros_like(motion.angles[:2]),
        translation=motion.translation[:2],
        stretch=motion.stretch[:2],
    )
    arm = source.bone_index("lhumerus")
    posture.angles[1, source.bone_index("lradius"), 0] = 90.0  # the elbow bent, to show it
    axis = source.axis[arm].T @ source.direction[arm]  # the bone's own axis, in its C frame
    assert np.allclose(np.abs(axis), np.eye(3)[1]), "lhumerus turns about its length with ry"
    posture.angles[1, arm, 1] = 40.0
    pose = forward_kinematics(mixamo, retarget(source, posture, mixamo, feet=False))
    bone = mixamo.bone_index("mixamorig:LeftArm")
    change = pose.rotation[1, bone] @ pose.rotation[0, bone].T  # from the source's rest on
    along = pose.rotation[0, bone] @ mixamo.direction[bone]
    assert np.allclose(change @ along, along), "the arm keeps its direction: no swing"
    assert twist(change, along) == pytest.approx(40.0), "turned about itself as the source"


def test_onto_a_gltf_skeleton(course, rigs, tmp_path):
    """A glTF character (the Mixamo rig written as GLB, read back in metres, y up)."""
    source, motion = course
    path = tmp_path / "mixamo.glb"
    write_gltf(path, rigs[0])
    character, _ = read_gltf(path)
    result = retarget(source, motion, character)
    assert result.skeleton is character and result.num_frames == motion.num_frames
    errors = direction_errors(source, motion, character, result)
    assert np.median(errors) <= 5.0 and np.percentile(errors, 95) <= 15.0
    out = tmp_path / "walk-mixamo.glb"
    write_gltf(out, character, {"walk": result})
    again, motions = read_gltf(out)
    ends = (
        forward_kinematics(again, motions["walk"]).end - forward_kinematics(character, result).end
    )
    assert np.abs(ends).max() < 1e-6 * float(character.length.sum())
