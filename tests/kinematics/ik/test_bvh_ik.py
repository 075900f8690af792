"""IK on BVH skeletons: Mixamo joint names, joint-limit files, every solver, ik and study CLI."""

import json

import numpy as np
import pytest

import kinematics as k
from kinematics.cli.main import main
from kinematics.ik.options import SOLVER_NAMES

# Mixamo-like: "mixamorig:" names, centimetres, 6 channels on the hips, ZXY elsewhere.
MIXAMO_BVH = """HIERARCHY
ROOT mixamorig:Hips
{
  OFFSET 0 100 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT mixamorig:Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT mixamorig:LeftArm
    {
      OFFSET 15 30 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT mixamorig:LeftForeArm
      {
        OFFSET 28 0 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT mixamorig:LeftHand
        {
          OFFSET 25 0 0
          CHANNELS 3 Zrotation Xrotation Yrotation
          End Site
          {
            OFFSET 18 0 0
          }
        }
      }
    }
    JOINT mixamorig:RightArm
    {
      OFFSET -15 30 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET -50 0 0
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 95 2 0 5 0 3 0 0 -40 10 5 20 30 0 5 0 10 0 0 0
0 100 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
"""

ARM = "mixamorig:LeftArm:mixamorig:LeftHand"

LIMITS_JSON = """{
  "mixamorig:LeftArm": {"rz": [-30, 30], "rx": [-20, 20], "ry": [-45, 45]},
  "mixamorig:LeftForeArm": {
    "rz": [0, 0],
    "ry": [0, 140]
  }
}
"""

LIMITS_TOML = """# the same limits as LIMITS_JSON
["mixamorig:LeftArm"]
rz = [-30, 30]
rx = [-20, 20]
ry = [-45, 45]

["mixamorig:LeftForeArm"]
rz = [0, 0]
ry = [0, 140]
"""

LIMITED = {
    ("mixamorig:LeftArm", 2): (-30, 30),
    ("mixamorig:LeftArm", 0): (-20, 20),
    ("mixamorig:LeftArm", 1): (-45, 45),
    ("mixamorig:LeftForeArm", 2): (0, 0),
    ("mixamorig:LeftForeArm", 1): (0, 140),
}
"""(joint, axis index) -> degrees, as LIMITS_JSON gives them."""


@pytest.fixture
def mixamo(tmp_path):
    path = tmp_path / "mixamo.bvh"
    path.write_text(MIXAMO_BVH)
    return path


@pytest.fixture
def limits_file(tmp_path):
    path = tmp_path / "limits.json"
    path.write_text(LIMITS_JSON)
    return path


# --- chains named with ':' ----------------------------------------------------------------


def test_chain_parse_takes_the_split_naming_two_bones(mixamo):
    skeleton, _ = k.read_bvh(mixamo)
    chain = k.Chain.parse(skeleton, ARM)
    assert (chain.base, chain.effector) == ("mixamorig:LeftArm", "mixamorig:LeftHand")
    assert str(chain) == ARM
    assert k.Chain.parse(skeleton, str(chain)).dof_names == chain.dof_names
    assert k.Chain.parse(skeleton, " mixamorig:LeftArm : mixamorig:LeftHand ").base == (
        "mixamorig:LeftArm"
    )


def test_chain_parse_names_what_it_tried(mixamo):
    skeleton, _ = k.read_bvh(mixamo)
    with pytest.raises(ValueError) as caught:
        k.Chain.parse(skeleton, "mixamorig:LeftArm:mixamorig:Nose")
    message = str(caught.value)
    assert "no split" in message
    assert "'mixamorig' to 'LeftArm:mixamorig:Nose'" in message
    assert "'mixamorig:LeftArm:mixamorig' to 'Nose'" in message
    with pytest.raises(ValueError, match="BASE:EFFECTOR"):
        k.Chain.parse(skeleton, "mixamorig:")


def test_chain_parse_refuses_an_ambiguous_split(tmp_path):
    text = MIXAMO_BVH.replace("mixamorig:Spine", "a").replace("mixamorig:LeftArm", "a:b")
    text = text.replace("mixamorig:LeftForeArm", "b:c").replace("mixamorig:LeftHand", "c")
    path = tmp_path / "colons.bvh"
    path.write_text(text)
    skeleton, _ = k.read_bvh(path)
    with pytest.raises(ValueError, match=r"ambiguous.*'a' to 'b:c'.*'a:b' to 'c'"):
        k.Chain.parse(skeleton, "a:b:c")
    assert k.Chain.parse(skeleton, "a:b:b:c").effector == "b:c"


# --- joint-limit files --------------------------------------------------------------------


@pytest.mark.parametrize("suffix, text", [(".json", LIMITS_JSON), (".toml", LIMITS_TOML)])
def test_read_joint_limits(tmp_path, mixamo, suffix, text):
    path = tmp_path / f"limits{suffix}"
    path.write_text(text)
    skeleton, _ = k.read_bvh(mixamo)
    limited = k.read_joint_limits(path, skeleton)
    assert np.isinf(skeleton.limits).all()  # a BVH holds no limits; the input is not changed
    expected = np.tile([-np.inf, np.inf], (skeleton.num_bones, 3, 1))
    for (joint, axis), degrees in LIMITED.items():
        expected[skeleton.bone_index(joint), axis] = np.radians(degrees)
    np.testing.assert_array_equal(limited.limits, expected)
    fore = skeleton.bone_index("mixamorig:LeftForeArm")
    assert skeleton.dofs[fore] == ("ry", "rx", "rz")
    assert limited.dof_limits[fore] == ((0.0, 140.0), (-np.inf, np.inf), (0.0, 0.0))
    assert limited.bone_names == skeleton.bone_names
    np.testing.assert_array_equal(k.Chain.parse(limited, ARM).dof_limits[0], np.radians([-45, 45]))


def test_joint_limits_survive_writing_an_asf(tmp_path, mixamo, limits_file):
    skeleton = k.read_joint_limits(limits_file, k.read_bvh(mixamo)[0])
    k.write_asf(tmp_path / "limited.asf", skeleton)
    np.testing.assert_array_equal(k.read_asf(tmp_path / "limited.asf").limits, skeleton.limits)


BAD_LIMITS = {
    "unknown joint": (
        '{\n  "mixamorig:LeftArm": {"rx": [0, 1]},\n  "mixamorig:LeftFoot": {"rx": [0, 1]}\n}',
        3,
        "unknown joint 'mixamorig:LeftFoot'; did you mean",
    ),
    "unknown dof": ('{"mixamorig:LeftArm":\n {"rw": [0, 1]}}', 2, "unknown dof 'rw'"),
    "translation dof": ('{"mixamorig:Hips":\n {"tx": [0, 1]}}', 2, "unknown dof 'tx'"),
    "lower above upper": (
        '{"mixamorig:LeftArm": {\n"rx": [0, 1],\n"ry": [10, -10]}}',
        3,
        "lower limit 10 is above upper limit -10",
    ),
    "not a number": ('{"mixamorig:LeftArm": {"rx": [0, "90"]}}', 1, "expected a number"),
    "a boolean": ('{"mixamorig:LeftArm": {"rx": [0, true]}}', 1, "expected a number"),
    "nan": ('{"mixamorig:LeftArm": {"rx": [NaN, 1]}}', 1, "NaN"),
    "three numbers": ('{"mixamorig:LeftArm": {"rx": [0, 1, 2]}}', 1, "expected [lower, upper]"),
    "not json": ('{"mixamorig:LeftArm":\n {"rx": [0, 1]}', 2, "not valid JSON"),
    "not an object": ("[1, 2]", 1, "expected an object of joint names"),
    "dofs not an object": ('{"mixamorig:LeftArm": [0, 1]}', 1, "expected an object of dofs"),
}


@pytest.mark.parametrize("case", sorted(BAD_LIMITS))
def test_bad_joint_limits_are_located(tmp_path, mixamo, case):
    text, line, message = BAD_LIMITS[case]
    path = tmp_path / "bad.json"
    path.write_text(text)
    skeleton, _ = k.read_bvh(mixamo)
    with pytest.raises(k.FormatError) as caught:
        k.read_joint_limits(path, skeleton)
    assert message in caught.value.message
    assert str(caught.value).startswith(f"{path}:{line}: ")
    assert main(["ik", str(mixamo), "--chain", ARM, "--target", "0,0,0", "-o", "x.bvh",
                 "--joint-limits", str(path)]) == 2  # fmt: skip


def test_bad_toml_limits_are_located(tmp_path, mixamo):
    skeleton, _ = k.read_bvh(mixamo)
    path = tmp_path / "bad.toml"
    path.write_text('["mixamorig:LeftArm"]\nrx = [0, 1]\nry = [0 1]\n')
    with pytest.raises(k.FormatError, match=r"bad.toml:3: not valid TOML"):
        k.read_joint_limits(path, skeleton)
    path.write_text('["mixamorig:LeftArm"]\nrx = [0, 1]\n\n[Nose]\nrx = [0, 1]\n')
    with pytest.raises(k.FormatError, match=r"bad.toml:4: unknown joint 'Nose'"):
        k.read_joint_limits(path, skeleton)


def test_a_joint_without_that_dof(tmp_path):
    head = MIXAMO_BVH[: MIXAMO_BVH.index("MOTION")].replace(
        "CHANNELS 3 Zrotation Xrotation Yrotation\n      End", "CHANNELS 1 Zrotation\n      End"
    )
    path = tmp_path / "one.bvh"
    path.write_text(head + "MOTION\nFrames: 1\nFrame Time: 0.0333333\n" + " 0" * 19 + "\n")
    skeleton, _ = k.read_bvh(path)
    limits = tmp_path / "limits.json"
    limits.write_text('{"mixamorig:RightArm": {"rx": [0, 1]}}')
    with pytest.raises(k.FormatError, match="mixamorig:RightArm has no rx dof .*: rz"):
        k.read_joint_limits(limits, skeleton)


# --- IK with every solver -----------------------------------------------------------------


TURN = np.array([12.0, 6.0, -5.0, 20.0, 7.0, 0.0, 11.0, 9.0, -2.0])
"""Degrees added to each dof of the chain (LeftArm ry rx rz, LeftForeArm ry rx rz, LeftHand ...)
for a reachable target: within LIMITED from the rest pose."""


def reachable_target(skeleton, posture, chain, degrees=TURN):
    """The effector position after turning every chain dof by ``degrees`` from ``posture``."""
    moved = posture.copy()
    moved.angles[chain.dof_bone, chain.dof_axis] += degrees
    return k.forward_kinematics(skeleton, moved).end[chain.effector_index]


@pytest.mark.parametrize("solver", SOLVER_NAMES)
@pytest.mark.parametrize("limited", [False, True])
def test_ik_on_a_bvh_chain_with_every_solver(mixamo, limits_file, solver, limited):
    skeleton, motion = k.read_bvh(mixamo)
    if limited:
        skeleton = k.read_joint_limits(limits_file, skeleton)
    posture = motion.posture(1)  # the rest pose: inside every limit
    chain = k.Chain.parse(skeleton, ARM)
    assert chain.dof_names[3:6] == [f"mixamorig:LeftForeArm.r{a}" for a in "yxz"]
    target = reachable_target(skeleton, posture, chain)
    result = k.solve_ik(
        skeleton, posture, [(chain, target)], solver=solver, max_iterations=20000, step=0.5
    )
    reached = k.forward_kinematics(skeleton, result.posture).end[chain.effector_index]
    assert result.converged, (solver, limited, result.error)
    assert np.linalg.norm(reached - target) < k.IKOptions().epsilon
    if limited:
        for (joint, axis), (low, high) in LIMITED.items():
            angle = result.posture.angles[skeleton.bone_index(joint), axis]
            assert low - 1e-9 <= angle <= high + 1e-9, (joint, axis, angle)


def test_ik_respects_limits_on_an_unreachable_target(mixamo, limits_file):
    skeleton = k.read_joint_limits(limits_file, k.read_bvh(mixamo)[0])
    posture = k.read_bvh(mixamo)[1].posture(1)
    chain = k.Chain.parse(skeleton, ARM)
    shoulder = k.forward_kinematics(skeleton, posture).start[chain.bones[0]]
    for solver in SOLVER_NAMES:
        result = k.solve_ik(
            skeleton, posture, [(chain, shoulder + [0, 0, 500.0])], solver=solver, on_failure="keep"
        )
        assert not result.converged
        for (joint, axis), (low, high) in LIMITED.items():
            angle = result.posture.angles[skeleton.bone_index(joint), axis]
            assert low - 1e-9 <= angle <= high + 1e-9, (solver, joint, axis, angle)


# --- the command line ---------------------------------------------------------------------


def run_ik(capsys, *arguments):
    status = main(["ik", *map(str, arguments)])
    captured = capsys.readouterr()
    return status, (json.loads(captured.out) if status in (0, 1) else captured.err)


@pytest.mark.parametrize("with_limits", [False, True])
def test_cli_ik_on_a_bvh_writes_the_solved_frame(
    tmp_path, capsys, mixamo, limits_file, with_limits
):
    skeleton, motion = k.read_bvh(mixamo)
    chain = k.Chain.parse(skeleton, ARM)
    frame = 2 if with_limits else 1  # frame 2 is the rest pose, inside the limits
    target = reachable_target(skeleton, motion.posture(frame - 1), chain)
    out = tmp_path / "solved.bvh"
    extra = ["--joint-limits", limits_file, "--frame", frame] if with_limits else []
    status, summary = run_ik(
        capsys, mixamo, "--chain", ARM, "--target", *target, "-o", out,
        "--max-iterations", 20000, *extra,
    )  # fmt: skip
    assert status == 0 and summary["converged"]
    solved_skeleton, solved = k.read_bvh(out)
    assert solved.num_frames == 1 and solved.frame_time == motion.frame_time
    assert solved_skeleton.bone_names == skeleton.bone_names
    assert summary["effectors"][0]["chain"] == ARM
    hand = k.forward_kinematics(solved_skeleton, solved).end[0, chain.effector_index]
    np.testing.assert_allclose(hand, summary["effectors"][0]["position"], atol=1e-9)
    assert np.linalg.norm(hand - target) < k.IKOptions().epsilon
    for joint in ("mixamorig:Hips", "mixamorig:Spine", "mixamorig:RightArm"):
        bone = skeleton.bone_index(joint)  # bones off the chain keep the frame's values
        np.testing.assert_array_equal(solved.angles[0, bone], motion.angles[frame - 1, bone])
    np.testing.assert_array_equal(solved.translation[0], motion.translation[frame - 1])
    if with_limits:
        for (joint, axis), (low, high) in LIMITED.items():
            angle = solved.angles[0, skeleton.bone_index(joint), axis]
            assert low - 1e-9 <= angle <= high + 1e-9


def test_cli_ik_bvh_to_amc_writes_the_asf_beside(tmp_path, capsys, mixamo):
    skeleton, motion = k.read_bvh(mixamo)
    chain = k.Chain.parse(skeleton, ARM)
    target = reachable_target(skeleton, motion.posture(0), chain, -5.0)
    out = tmp_path / "solved.amc"
    status, summary = run_ik(capsys, mixamo, "--chain", ARM, "--target", *target, "-o", out)
    assert status == 0
    asf = k.read_asf(tmp_path / "solved.asf")
    amc = k.read_amc(out, asf)
    hand = k.forward_kinematics(asf, amc).end[0, asf.bone_index("mixamorig:LeftHand")]
    np.testing.assert_allclose(hand, summary["effectors"][0]["position"], atol=1e-6)


def test_cli_ik_asf_to_bvh(tmp_path, capsys, assets):
    out = tmp_path / "solved.bvh"
    asf, amc = assets / "skeleton.asf", assets / "rest.amc"
    status, summary = run_ik(
        capsys, asf, amc, "--chain", "lhumerus:lhand", "--target", "0,0,0", "-o", out
    )
    assert status in (0, 1)
    skeleton, solved = k.read_bvh(out)
    fingers = k.joint_positions(skeleton, solved)[0, skeleton.joint_names.index("lfingers")]
    np.testing.assert_allclose(fingers, summary["effectors"][0]["position"], atol=1e-6)


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["{bvh}", "{bvh}", "--chain", ARM], "a BVH file holds its motion"),
        (["{asf}", "--chain", "lhumerus:lhand"], "needs the AMC motion"),
        (["{bvh}", "--chain", "LeftArm:LeftHand"], "unknown base bone 'LeftArm'"),
        (["{bvh}", "--chain", ARM, "--frame", "3"], "frame 3 is not in"),
        (["{bvh}", "--chain", ARM, "--joint-limits", "{missing}"], "cannot read file"),
    ],
)
def test_cli_ik_bad_arguments(tmp_path, capsys, mixamo, assets, arguments, message):
    names = {"bvh": mixamo, "asf": assets / "skeleton.asf", "missing": tmp_path / "no.json"}
    arguments = [a.format(**names) for a in arguments]
    status = main(["ik", *arguments, "--target", "0,0,0", "-o", str(tmp_path / "out.bvh")])
    assert status == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out.bvh").exists()


def test_cli_ik_output_must_be_bvh_or_amc(tmp_path, capsys, mixamo):
    out = tmp_path / "out.txt"
    assert main(["ik", str(mixamo), "--chain", ARM, "--target", "0,0,0", "-o", str(out)]) == 2
    assert ".bvh" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("with_limits", [False, True])
def test_cli_study_on_a_bvh(capsys, mixamo, limits_file, with_limits):
    extra = ["--joint-limits", str(limits_file)] if with_limits else []
    status = main(
        ["study", str(mixamo), "--chain", ARM, "--reachable", "2", "--unreachable", "1",
         "--steps", "0.5", "--epsilons", "0.01", "--max-iterations", "200", *extra]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0
    assert f"chain {ARM}: 2 reachable, 1 unreachable targets" in out
    for solver in SOLVER_NAMES:
        assert solver in out


def test_cli_ik_clamps_to_the_joint_limits_file(tmp_path, capsys, mixamo, limits_file):
    skeleton, motion = k.read_bvh(mixamo)
    out = tmp_path / "stretched.bvh"
    arguments = [mixamo, "--chain", ARM, "--target", "0,130,500", "-o", out, "--on-failure", "keep"]
    status, summary = run_ik(capsys, *arguments, "--frame", 2, "--joint-limits", limits_file)
    assert status == 1 and not summary["converged"]
    solved = k.read_bvh(out)[1]
    for (joint, axis), (low, high) in LIMITED.items():
        angle = solved.angles[0, skeleton.bone_index(joint), axis]
        assert low - 1e-9 <= angle <= high + 1e-9, (joint, axis, angle)
    status, _ = run_ik(capsys, *arguments, "--frame", 2)  # without limits, the arm goes there
    arm = skeleton.bone_index("mixamorig:LeftArm")
    assert status == 1 and abs(k.read_bvh(out)[1].angles[0, arm]).max() > 45
