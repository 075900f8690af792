"""``kinematics ik --rotation`` and ``--keep-rotation``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinematics import forward_kinematics, read_amc, read_asf
from kinematics.cli.main import main
from kinematics.cli.options import target_arguments
from kinematics.core.rotations import euler_rotation
from kinematics.ik.chain import Chain


@pytest.fixture(scope="module")
def sample(mocap):
    return mocap / "skeleton.asf", mocap / "ik_pose.amc"


def solved(asf, amc, chain_text):
    skeleton = read_asf(asf)
    chain = Chain.parse(skeleton, chain_text)
    pose = forward_kinematics(skeleton, read_amc(amc, skeleton).posture(0))
    return pose.end[chain.effector_index], pose.rotation[chain.effector_index]


def test_rotation_with_negative_angles_is_reached_and_reported(sample, tmp_path, capsys):
    asf, amc = sample
    out = tmp_path / "out.amc"
    argv = ["ik", str(asf), str(amc), "--chain", "lowerback:rfingers"]
    argv += ["--target", "-5", "14", "-12", "--rotation", "-10", "20", "-30", "-o", str(out)]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    reached = summary["effectors"][0]
    assert summary["converged"] and reached["distance"] < 1e-3
    assert 0.0 <= reached["orientation_error"] < 0.5
    point, rotation = solved(asf, out, "lowerback:rfingers")
    np.testing.assert_allclose(point, [-5, 14, -12], atol=2e-3)
    turn = rotation @ euler_rotation([-10, 20, -30]).T
    assert np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))) < 0.5 + 1e-6


def test_keep_rotation_holds_the_start_orientation_per_chain(sample, tmp_path, capsys):
    asf, amc = sample
    out = tmp_path / "out.amc"
    point, rotation = solved(asf, amc, "lclavicle:lhand")
    target = point + [0.5, -0.5, 0.3]
    argv = ["ik", str(asf), str(amc), "--chain", "lclavicle:lhand", "--chain", "rfemur:rfoot"]
    argv += [
        "--target",
        *map(str, target),
        "--target",
        *map(str, solved(asf, amc, "rfemur:rfoot")[0]),
    ]
    argv += ["--keep-rotation", "--angle-tolerance", "1", "-o", str(out)]
    main(argv)
    summary = json.loads(capsys.readouterr().out)
    hand, foot = summary["effectors"]
    assert hand["orientation_error"] is not None and foot["orientation_error"] is None
    assert summary["converged"] and hand["orientation_error"] < 1.0
    turn = solved(asf, out, "lclavicle:lhand")[1] @ rotation.T
    assert np.degrees(np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))) < 1.0 + 1e-6


@pytest.mark.parametrize(
    "extra, message",
    [
        (
            ["--keep-rotation", "--keep-rotation"],
            "got 1 --chain but 2 --rotation or --keep-rotation",
        ),
        (["--rotation", "1", "2"], "a rotation is three numbers RX,RY,RZ or RX RY RZ"),
        (["--rotation", "nan,0,0"], "a rotation's angles must be finite"),
        (["--angle-tolerance", "0"], "--angle-tolerance must be finite and > 0"),
    ],
)
def test_bad_rotation_options_exit_with_status_2(sample, tmp_path, capsys, extra, message):
    asf, amc = sample
    argv = ["ik", str(asf), str(amc), "--chain", "lowerback:rfingers", "--target", "0,0,0"]
    with pytest.raises(SystemExit) as raised:
        status = main(argv + extra + ["-o", str(tmp_path / "out.amc")])
        raise SystemExit(status)
    assert raised.value.code == 2
    assert message in capsys.readouterr().err


def test_rotation_angles_are_joined_like_target_points():
    argv = ["--rotation", "-90", "0", "-1e1", "--target", "-1", "2", "3", "--rotation", "5,-6,7"]
    assert target_arguments(argv) == [
        "--rotation=-90,0,-1e1",
        "--target=-1,2,3",
        "--rotation=5,-6,7",
    ]
