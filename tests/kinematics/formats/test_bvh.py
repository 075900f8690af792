"""BVH: reading, writing, converting to and from ASF/AMC, FK per joint, IK on BVH chains."""

import numpy as np
import pytest

import kinematics as k
from kinematics.cli.main import main
from kinematics.formats.asf_write import asf_skeleton

# Hips: rotation channels before position ones; Chest: 6 channels; three children of Chest
# at different offsets (helper bones); channel orders ZXY, XYZ, YZX, ZYX; End Sites.
HAND_BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 1 2 3
\tCHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition
\tJOINT Chest
\t{
\t\tOFFSET 0 5 0
\t\tCHANNELS 6 Xposition Yrotation Yposition Xrotation Zposition Zrotation
\t\tJOINT Neck
\t\t{
\t\t\tOFFSET 0 4 0.5
\t\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 0 2 0
\t\t\t}
\t\t}
\t\tJOINT LeftArm
\t\t{
\t\t\tOFFSET 2 3 0
\t\t\tCHANNELS 3 Yrotation Zrotation Xrotation
\t\t\tJOINT LeftForeArm
\t\t\t{
\t\t\t\tOFFSET 4 0 0
\t\t\t\tCHANNELS 2 Zrotation Yrotation
\t\t\t\tJOINT LeftHand
\t\t\t\t{
\t\t\t\t\tOFFSET 3 0 0
\t\t\t\t\tCHANNELS 3 Zrotation Yrotation Xrotation
\t\t\t\t\tEnd Site
\t\t\t\t\t{
\t\t\t\t\t\tOFFSET 1 0 0
\t\t\t\t\t}
\t\t\t\t}
\t\t\t}
\t\t}
\t\tJOINT RightArm
\t\t{
\t\t\tOFFSET -2 3 0
\t\t\tCHANNELS 0
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET -3 0 0
\t\t\t}
\t\t}
\t}
\tJOINT Leg
\t{
\t\tOFFSET 1 -1 0
\t\tCHANNELS 1 Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -6 0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.0417083750417
10 20 30 1 2 3 0.5 15 1.5 25 -0.5 35 40 50 60 70 80 90 100 110 120 130 160 33
0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
-45.5 91 12.25 -1e-3 2.5e2 7 3 -170 2 89.9 1 -90 1 2 3 4 5 6 7 8 9 10 13 14
"""

JOINTS = [
    "Hips",
    "Chest",
    "Neck",
    "Neck_end",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "LeftHand_end",
    "RightArm",
    "RightArm_end",
    "Leg",
    "Leg_end",
]


def plain_bvh_positions(text):
    """An independent reader and per-joint FK loop: joint names and (F, J, 3) positions."""
    tokens = text.replace("{", " { ").replace("}", " } ").split()
    joints, stack, i = [], [], 1  # each: name, parent, offset, channels
    while tokens[i] != "MOTION":
        word = tokens[i]
        if word in ("ROOT", "JOINT"):
            joints.append([tokens[i + 1], stack[-1] if stack else -1, None, []])
            i += 2
        elif word == "End":
            joints.append([joints[stack[-1]][0] + "_end", stack[-1], None, []])
            i += 2
        elif word == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif word == "}":
            stack.pop()
            i += 1
        elif word == "OFFSET":
            joints[-1][2] = np.array([float(t) for t in tokens[i + 1 : i + 4]])
            i += 4
        elif word == "CHANNELS":
            count = int(tokens[i + 1])
            joints[stack[-1]][3] = tokens[i + 2 : i + 2 + count]
            i += 2 + count
    frames = int(tokens[i + 2])
    width = sum(len(j[3]) for j in joints)
    values = np.array([float(t) for t in tokens[i + 6 :]]).reshape(frames, width)

    def axis_matrix(axis, degrees):
        c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
        a, b = (axis + 1) % 3, (axis + 2) % 3
        m = np.eye(3)
        m[a, a], m[a, b], m[b, a], m[b, b] = c, -s, s, c
        return m

    positions = np.zeros((frames, len(joints), 3))
    for f in range(frames):
        column, frames_g = 0, []
        for j, (_, parent, offset, channels) in enumerate(joints):
            local, turn = offset.copy(), np.eye(3)
            for name in channels:
                axis = "XYZ".index(name[0].upper())
                value = values[f, column]
                column += 1
                if name.lower().endswith("position"):
                    local[axis] = value
                else:
                    turn = turn @ axis_matrix(axis, value)
            if parent < 0:
                positions[f, j], frame_g = local, turn
            else:
                positions[f, j] = positions[f, parent] + frames_g[parent] @ local
                frame_g = frames_g[parent] @ turn
            frames_g.append(frame_g)
    return [j[0] for j in joints], positions


@pytest.fixture
def hand_bvh(tmp_path):
    path = tmp_path / "hand.bvh"
    path.write_text(HAND_BVH)
    return path


SKELETON_FIELDS = (
    "parent",
    "direction",
    "length",
    "axis",
    "rotation_order",
    "dof_mask",
    "limits",
    "root_position",
    "helper",
    "end_site",
    "rest_translation",
)


def assert_same_skeleton(a, b, axis_tolerance=0.0):
    assert a.bone_names == b.bone_names
    assert a.dofs == b.dofs
    assert a.dof_limits == b.dof_limits
    for name in SKELETON_FIELDS:
        if name == "axis" and axis_tolerance:
            np.testing.assert_allclose(a.axis, b.axis, rtol=0, atol=axis_tolerance)
        else:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_hand_written_fk_matches_a_plain_loop(hand_bvh):
    skeleton, motion = k.read_bvh(hand_bvh)
    names, expected = plain_bvh_positions(HAND_BVH)
    assert list(skeleton.joint_names) == names == JOINTS
    np.testing.assert_allclose(k.joint_positions(skeleton, motion), expected, atol=1e-12)
    assert motion.frame_time == 0.0417083750417
    assert motion.frame_rate == 1 / 0.0417083750417
    assert round(motion.frame_rate, 3) == 23.976


def test_mapping_hides_helpers_and_keeps_joint_names(hand_bvh):
    skeleton, _ = k.read_bvh(hand_bvh)
    visible = [skeleton.bone_names[b] for b in skeleton.visible_bones]
    assert visible == [n for n in JOINTS if not n.endswith("_end")]
    assert all(">" in skeleton.bone_names[b] for b in np.flatnonzero(skeleton.helper))
    chest = skeleton.bone_index("Chest")
    # ZXY listed (outermost first) is applied Y, X, Z: dofs list the first applied first.
    assert skeleton.dofs[0] == ("ry", "rx", "rz", "tx", "ty", "tz")
    assert skeleton.dofs[chest] == ("tx", "rz", "ty", "rx", "tz", "ry")
    assert skeleton.dofs[skeleton.bone_index("LeftForeArm")] == ("ry", "rz")
    chain = k.Chain(skeleton, "LeftArm", "LeftHand")
    assert chain.dof_names == [
        "LeftArm.rx",
        "LeftArm.rz",
        "LeftArm.ry",
        "LeftForeArm.ry",
        "LeftForeArm.rz",
        "LeftHand.rx",
        "LeftHand.ry",
        "LeftHand.rz",
    ]


def test_layout_variants_read_the_same(tmp_path, hand_bvh):
    """CRLF, tabs or spaces, trailing blanks, tokens spread over lines, lower-case names."""
    variant = HAND_BVH.replace("\t", "  ").replace("\n", "  \r\n")
    variant = variant.replace("OFFSET 0 5 0", "OFFSET\r\n 0\r\n 5\r\n 0").replace(
        "Xrotation Yrotation Zrotation", "xrotation\tYROTATION Zrotation"
    )
    variant = variant.replace("End Site\r\n", "End Site {").replace(
        "End Site {  \r\n\t\t\t{", "End Site {"
    )
    path = tmp_path / "variant.bvh"
    path.write_text(variant, newline="")
    a_skeleton, a_motion = k.read_bvh(hand_bvh)
    b_skeleton, b_motion = k.read_bvh(path)
    assert_same_skeleton(a_skeleton, b_skeleton)
    np.testing.assert_array_equal(a_motion.angles, b_motion.angles)
    np.testing.assert_array_equal(a_motion.translation, b_motion.translation)


def test_round_trip_is_exact(tmp_path, hand_bvh):
    skeleton, motion = k.read_bvh(hand_bvh)
    out = tmp_path / "again.bvh"
    k.write_bvh(out, skeleton, motion)
    assert "Frame Time: 0.0417083750417\n" in out.read_text()
    again, again_motion = k.read_bvh(out)
    assert_same_skeleton(skeleton, again)
    np.testing.assert_array_equal(motion.angles, again_motion.angles)
    np.testing.assert_array_equal(motion.translation, again_motion.translation)
    assert again_motion.frame_time == motion.frame_time
    third = tmp_path / "third.bvh"
    k.write_bvh(third, again, again_motion)
    assert third.read_text() == out.read_text()


def test_partial_position_channels_keep_the_offset(tmp_path):
    text = """HIERARCHY
ROOT r
{
  OFFSET 1 2 3
  CHANNELS 1 Yposition
  JOINT a
  {
    OFFSET 4 5 6
    CHANNELS 2 Zposition Xrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
10 20 30
-1 -2 90
"""
    path = tmp_path / "partial.bvh"
    path.write_text(text)
    skeleton, motion = k.read_bvh(path)
    names, expected = plain_bvh_positions(
        text.replace("CHANNELS 1 Yposition", "CHANNELS 1 Yposition")
    )
    # The plain loop replaces single components too: both keep the OFFSET's others.
    np.testing.assert_allclose(k.joint_positions(skeleton, motion), expected, atol=1e-12)
    out = tmp_path / "partial2.bvh"
    k.write_bvh(out, skeleton, motion)
    again, again_motion = k.read_bvh(out)
    assert_same_skeleton(skeleton, again)
    np.testing.assert_array_equal(
        k.joint_positions(again, again_motion), k.joint_positions(skeleton, motion)
    )


def conversions(mocap, assets):
    pairs = [
        (assets / "skeleton.asf", assets / "walk.amc"),
        (assets / "skeleton.asf", assets / "wave.amc"),
    ]
    if mocap is not None:
        pairs += [
            (mocap / "01.asf", mocap / "01_01.amc"),
            (mocap / "skeleton.asf", mocap / "walk.amc"),
        ]
    return pairs


@pytest.mark.parametrize("real", [False, True])
def test_asf_amc_to_bvh_keeps_every_bone_end(tmp_path, assets, request, real):
    mocap = request.getfixturevalue("mocap") if real else None
    for asf, amc in conversions(mocap, assets)[2 if real else 0 :]:
        skeleton = k.read_asf(asf)
        motion = k.read_amc(amc, skeleton, frame_rate=60.0)
        out = tmp_path / "out.bvh"
        k.write_bvh(out, skeleton, motion)
        bvh_skeleton, bvh_motion = k.read_bvh(out)
        assert bvh_motion.frame_rate == 60.0
        source = k.forward_kinematics(skeleton, motion)
        positions = k.joint_positions(bvh_skeleton, bvh_motion)
        names = bvh_skeleton.joint_names
        for b, bone in enumerate(skeleton.bone_names):
            children = skeleton.children(b)
            at = names.index(skeleton.bone_names[children[0]] if children else f"{bone}_end")
            np.testing.assert_allclose(positions[:, at], source.end[:, b], rtol=0, atol=1e-6)
            np.testing.assert_allclose(
                positions[:, names.index(bone)], source.start[:, b], rtol=0, atol=1e-6
            )


def test_bvh_to_asf_amc_keeps_every_joint(tmp_path, hand_bvh):
    skeleton, motion = k.read_bvh(hand_bvh)
    k.write_asf(tmp_path / "out.asf", skeleton)
    k.write_amc(tmp_path / "out.amc", motion, asf_skeleton(skeleton))
    asf = k.read_asf(tmp_path / "out.asf")
    amc = k.read_amc(tmp_path / "out.amc", asf)
    assert asf.bone_names[1:] == skeleton.bone_names[1:]
    assert asf.dofs == skeleton.dofs
    a, b = k.forward_kinematics(skeleton, motion), k.forward_kinematics(asf, amc)
    np.testing.assert_allclose(b.start, a.start, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.end, a.end, rtol=0, atol=1e-6)


def test_write_asf_round_trips_cmu_skeletons(tmp_path, mocap, assets):
    for path in (mocap / "01.asf", mocap / "skeleton.asf", assets / "skeleton.asf"):
        skeleton = k.read_asf(path)
        k.write_asf(tmp_path / "x.asf", skeleton)
        # Axes at gimbal lock (lhand's "axis 1.9e-14 90 90") come back equal to rounding.
        assert_same_skeleton(skeleton, k.read_asf(tmp_path / "x.asf"), axis_tolerance=1e-15)


def test_ik_on_a_bvh_chain(hand_bvh):
    skeleton, motion = k.read_bvh(hand_bvh)
    posture = motion.posture(0)
    chain = k.Chain(skeleton, "LeftArm", "LeftHand")
    start = k.forward_kinematics(skeleton, posture).end[chain.effector_index]
    target = start + np.array([-1.0, 1.5, 0.5])
    for solver in ("pinv", "dls", "ccd"):
        result = k.solve_ik(
            skeleton,
            posture,
            [(chain, target)],
            solver=solver,
            limits=False,
            max_iterations=5000,
            step=0.5,
        )
        assert result.converged, solver
        reached = k.forward_kinematics(skeleton, result.posture).end[chain.effector_index]
        assert np.linalg.norm(reached - target) < 1e-3
        hand_end = skeleton.joint_names.index("LeftHand_end")
        np.testing.assert_allclose(k.joint_positions(skeleton, result.posture)[hand_end], reached)


BAD = {
    "unclosed brace": (lambda t: t.replace("MOTION", "{\nMOTION", 1), "'{'"),
    "extra closing brace": (lambda t: t.replace("MOTION", "}\nMOTION", 1), "unmatched '}'"),
    "channel count too big": (
        lambda t: t.replace(
            "CHANNELS 3 Yrotation Zrotation Xrotation", "CHANNELS 4 Yrotation Zrotation Xrotation"
        ),
        "says 4 but lists 3",
    ),
    "channel count too small": (
        lambda t: t.replace(
            "CHANNELS 3 Yrotation Zrotation Xrotation", "CHANNELS 2 Yrotation Zrotation Xrotation"
        ),
        "says 2 but lists 3",
    ),
    "unknown channel": (
        lambda t: t.replace("Zrotation Yrotation\n", "Zrotation Wrotation\n"),
        "unknown channel 'Wrotation'",
    ),
    "short row": (
        lambda t: t.replace("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0", "0 0"),
        "has 2 values, expected 24",
    ),
    "long row": (lambda t: t.replace(" 13 14\n", " 13 14 15\n"), "has 25 values, expected 24"),
    "too few rows": (lambda t: t.replace("Frames: 3", "Frames: 4"), "'Frames: 4' but 3 frame rows"),
    "too many rows": (
        lambda t: t.replace("Frames: 3", "Frames: 2"),
        "more frame rows than 'Frames: 2'",
    ),
    "nan": (lambda t: t.replace(" 160 33", " nan 33"), "must be finite"),
    "not a number": (lambda t: t.replace(" 160 33", " 1,5 33"), "expected a number"),
    "bad frame time": (
        lambda t: t.replace("Frame Time: 0.0417083750417", "Frame Time: 0"),
        "Frame Time must be positive",
    ),
    "no motion": (lambda t: t[: t.index("MOTION")], "no MOTION"),
    "offset short": (lambda t: t.replace("OFFSET 4 0 0", "OFFSET 4 0"), "OFFSET needs 3 numbers"),
    "duplicate name": (lambda t: t.replace("JOINT RightArm", "JOINT LeftArm"), "defined twice"),
}


def line_of(text, fragment):
    return next(i for i, line in enumerate(text.split("\n"), 1) if fragment in line)


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_located(tmp_path, case):
    edit, message = BAD[case]
    text = edit(HAND_BVH)
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(k.FormatError) as caught:
        k.read_bvh(path)
    assert message in caught.value.message, caught.value.message
    assert caught.value.line is not None and 1 <= caught.value.line <= text.count("\n") + 1
    assert str(caught.value).startswith(f"{path}:{caught.value.line}: ")
    assert main(["info", str(path)]) == 2


@pytest.mark.parametrize(
    "case, fragment",
    [
        ("short row", "0 0\n"),
        ("long row", " 13 14 15"),
        ("nan", " nan 33"),
        ("channel count too big", "CHANNELS 4"),
        ("unknown channel", "Wrotation"),
        ("too many rows", "-45.5"),
        ("too few rows", "Frames:"),
        ("offset short", "OFFSET 4 0\n"),
    ],
)
def test_bad_input_line_numbers(tmp_path, case, fragment):
    text = BAD[case][0](HAND_BVH)
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(k.FormatError) as caught:
        k.read_bvh(path)
    expected = (
        line_of(text, fragment.strip("\n"))
        if fragment != "0 0\n"
        else line_of(text, "Frame Time") + 2
    )
    if case == "offset short":
        expected += 1  # the missing third value is looked for on the next line
    assert caught.value.line == expected


def test_cli_convert_both_ways_and_fk(tmp_path, assets, capsys):
    bvh = tmp_path / "walk.bvh"
    assert main(["convert", str(assets / "skeleton.asf"), str(assets / "walk.amc"), str(bvh)]) == 0
    assert main(["convert", str(bvh), str(tmp_path / "back.amc")]) == 0
    assert (tmp_path / "back.asf").is_file()
    assert main(["fk", str(bvh), "-o", str(tmp_path / "fk.npz"), "--frames", "1:10"]) == 0
    data = np.load(tmp_path / "fk.npz")
    skeleton, motion = k.read_bvh(bvh)
    assert list(data["joints"]) == list(skeleton.joint_names)
    assert data["positions"].shape == (10, len(skeleton.joint_names), 3)
    assert data["positions"].dtype == np.float64
    np.testing.assert_array_equal(data["frames"], np.arange(1, 11))
    np.testing.assert_array_equal(data["positions"], k.joint_positions(skeleton, motion)[:10])
    back = k.read_asf(tmp_path / "back.asf")
    amc = k.read_amc(tmp_path / "back.amc", back)
    np.testing.assert_allclose(
        k.forward_kinematics(back, amc).end, k.forward_kinematics(skeleton, motion).end, atol=1e-6
    )
    assert main(["info", str(bvh)]) == 0
    out = capsys.readouterr().out
    assert "360 frames (1..360) at 120 Hz" in out
    assert main(["convert", str(bvh), str(tmp_path / "x.txt")]) == 2
    assert main(["fk", str(assets / "skeleton.asf"), "-o", str(tmp_path / "y.npz")]) == 2
