"""``kinematics ik`` with --pin, --priority, --translate-root and --balance on CMU subject 01."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from kinematics import center_of_mass, forward_kinematics, read_amc, read_asf
from kinematics.cli.main import main


@pytest.fixture
def posing(mocap, tmp_path):
    """The argv of a full-body solve at frame 500 of 01_01, and the skeleton and start posture."""
    skeleton = read_asf(mocap / "01.asf")
    posture = read_amc(mocap / "01_01.amc", skeleton).posture(499)
    hand = forward_kinematics(skeleton, posture).end[skeleton.bone_index("lhand")]
    target = ",".join(f"{v:.6f}" for v in hand + [3.0, 2.0, 1.0])
    argv = ["ik", str(mocap / "01.asf"), str(mocap / "01_01.amc"), "--frame", "500"]
    argv += ["--chain", "root:lhand", "--target", target, "-o", str(tmp_path / "out.amc")]
    return argv, skeleton, posture, tmp_path / "out.amc"


def test_pins_translate_root_and_balance_hold_and_are_reported(posing, capsys):
    argv, skeleton, posture, out = posing
    argv += ["--pin", "lfoot", "--pin", "rfoot", "--translate-root", "--balance"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] and summary["effectors"][0]["distance"] < 1e-3
    size = float(skeleton.length.sum())
    for bone in ("lfoot", "rfoot"):
        assert summary["pins"][bone]["distance"] <= 1e-6 * size
        assert summary["pins"][bone]["orientation_error"] <= 1e-3
    start, end = (np.array(summary["center_of_mass"][key]) for key in ("start", "end"))
    np.testing.assert_allclose(start, center_of_mass(skeleton, posture), atol=1e-9)
    assert np.hypot(*(end - start)[[0, 2]]) <= 1e-3 * size
    solved = read_amc(out, skeleton).posture(0)
    assert not np.array_equal(solved.translation[0], posture.translation[0])  # the hips moved
    np.testing.assert_allclose(center_of_mass(skeleton, solved), end, atol=1e-6)


def test_priorities_go_with_their_chains_in_order(posing, capsys):
    argv, skeleton, posture, _ = posing
    feet = forward_kinematics(skeleton, posture).end[skeleton.bone_index("rfoot")]
    argv += ["--chain", "root:rfoot", "--target", ",".join(map(str, feet))]
    argv += ["--priority", "1", "--priority", "0", "--on-failure", "keep"]
    main(argv)
    summary = json.loads(capsys.readouterr().out)
    assert [e["chain"] for e in summary["effectors"]] == ["root:lhand", "root:rfoot"]
    assert summary["effectors"][1]["distance"] < 1e-6 * float(skeleton.length.sum())
    assert "pins" not in summary


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--priority", "0", "--priority", "1"], "got 1 --chain but 2 --priority"),
        (["--pin", "nose"], "unknown bone 'nose' to pin"),
        (["--pin", "lfoot", "--pin", "lfoot"], "--pin lfoot given more than once"),
        (["--pin", "lfoot", "--solver", "ccd"], "solved by pinv or dls"),
        (["--priority", "-1"], "a priority is an integer 0 or more"),
    ],
)
def test_bad_posing_options_are_named_with_exit_status_2(posing, extra, message):
    argv, *_ = posing
    run = subprocess.run(
        [sys.executable, "-m", "kinematics", *argv, *extra], capture_output=True, text=True
    )
    assert run.returncode == 2
    assert message in run.stderr and "Traceback" not in run.stderr
