"""The ``kinematics ik`` and ``kinematics study`` commands."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SYNTHETIC_ASF
from PIL import Image

from kinematics import Posture, forward_kinematics, read_amc, read_asf, write_amc
from kinematics.chain import Chain
from kinematics.cli import main

LOCAL_MINIMUM = ("3.679503629655755", "17.203190007215124", "-11.60200489911459")
"""Correctness target 83 of test_ik (lhumerus:lwrist), where one pinv descent sticks."""


@pytest.fixture(scope="module")
def sample(mocap):
    """Paths of the course framework's skeleton and IK posture (skips without them)."""
    return mocap / "skeleton.asf", mocap / "ik_pose.amc"


def effector(asf, amc, chain_text, frame=0):
    skeleton = read_asf(asf)
    chain = Chain.parse(skeleton, chain_text)
    return forward_kinematics(skeleton, read_amc(amc, skeleton).posture(frame)).end[
        chain.effector_index
    ]


def test_ik_on_a_synthetic_skeleton(tmp_path, capsys):
    asf, amc, out = tmp_path / "s.asf", tmp_path / "s.amc", tmp_path / "out.amc"
    asf.write_text(SYNTHETIC_ASF)
    skeleton = read_asf(asf)
    posture = Posture.rest(skeleton)
    posture.angles[skeleton.dof_mask] = 10.0
    write_amc(amc, posture, skeleton)
    argv = ["ik", str(asf), str(amc), "--chain", "spine:hand", "--target", "1.5", "2.5", "0.5"]
    assert main(argv + ["--solver", "ccd", "-o", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] and summary["effectors"][0]["distance"] < 1e-3
    np.testing.assert_allclose(effector(asf, out, "spine:hand"), [1.5, 2.5, 0.5], atol=1e-3)


def test_ik_writes_the_solved_posture_and_prints_json(sample, tmp_path, capsys):
    asf, amc = sample
    target = effector(asf, amc, "lowerback:rfingers") + np.array([1.0, -1.0, 0.5])
    out = tmp_path / "solved.amc"
    status = main(
        [
            "ik",
            str(asf),
            str(amc),
            "--chain",
            "lowerback:rfingers",
            "--target",
            *map(str, target),
            "-o",
            str(out),
        ]
    )
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] is True and summary["error"] < 1e-3 and summary["iterations"] > 0
    assert summary["effectors"][0]["chain"] == "lowerback:rfingers"
    np.testing.assert_allclose(summary["effectors"][0]["position"], target, atol=1e-3)
    np.testing.assert_allclose(effector(asf, out, "lowerback:rfingers"), target, atol=1e-3)


def test_ik_several_chains_and_options(sample, tmp_path, capsys):
    asf, amc = sample
    hand = effector(asf, amc, "lowerback:rfingers") + np.array([0.5, 0.5, 0.5])
    foot = effector(asf, amc, "rfemur:rfoot")
    out = tmp_path / "solved.amc"
    argv = [
        "ik",
        str(asf),
        str(amc),
        "--frame",
        "1",
        "--solver",
        "dls",
        "--step",
        "0.2",
        "--epsilon",
        "0.01",
    ]
    argv += ["--chain", "lowerback:rfingers", "--target", *map(str, hand)]
    argv += ["--chain", "rfemur:rfoot", "--target", *map(str, foot)]
    argv += ["--limits", "clamp", "--on-failure", "keep", "--max-iterations", "500", "-o", str(out)]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [e["chain"] for e in summary["effectors"]] == ["lowerback:rfingers", "rfemur:rfoot"]
    assert all(e["distance"] < 0.01 for e in summary["effectors"])


def test_ik_unreachable_reverts_and_exits_1(sample, tmp_path, capsys):
    asf, amc = sample
    out = tmp_path / "solved.amc"
    argv = ["ik", str(asf), str(amc), "--chain", "rclavicle:rfingers", "--target", "100", "0", "0"]
    assert main(argv + ["--max-iterations", "50", "-o", str(out)]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] is False and summary["iterations"] == 50
    assert summary["restarts"] == 2  # a stalled descent takes 20 iterations to tell
    skeleton = read_asf(asf)
    np.testing.assert_allclose(
        read_amc(out, skeleton).angles, read_amc(amc, skeleton).angles, atol=1e-9
    )


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--chain", "lowerback:nosuchbone", "--target", "0", "0", "0"], "unknown effector"),
        (["--chain", "rfemur:rfingers", "--target", "0", "0", "0"], "not an ancestor"),
        (["--chain", "lowerback", "--target", "0", "0", "0"], "BASE:EFFECTOR"),
        (
            ["--chain", "lowerback:rfingers", "--chain", "rfemur:rfoot", "--target", "0", "0", "0"],
            "one each",
        ),
        (["--chain", "lowerback:rfingers", "--target", "0", "0", "0", "--step", "0"], "step"),
        (["--chain", "lowerback:rfingers", "--target", "0", "0", "0", "--frame", "7"], "frame 7"),
        (
            ["--chain", "lowerback:rfingers", "--target", "0", "0", "0", "--restarts", "-1"],
            "restarts must be an integer >= 0",
        ),
    ],
)
def test_ik_bad_input_exits_2_with_a_message(sample, tmp_path, capsys, extra, message):
    asf, amc = sample
    status = main(["ik", str(asf), str(amc), *extra, "-o", str(tmp_path / "out.amc")])
    assert status == 2
    error = capsys.readouterr().err
    assert message in error and "Traceback" not in error
    assert not (tmp_path / "out.amc").exists()


def test_ik_restarts_leave_a_constrained_local_minimum(sample, tmp_path, capsys):
    """The correctness target the course method's single descent misses (see test_restarts)."""
    asf, amc = sample
    out = tmp_path / "solved.amc"
    argv = ["ik", str(asf), str(amc), "--chain", "lhumerus:lwrist", "--target", *LOCAL_MINIMUM]
    assert main(argv + ["--restarts", "0", "-o", str(out)]) == 1
    assert json.loads(capsys.readouterr().out)["restarts"] == 0
    assert main(argv + ["-o", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] and summary["restarts"] >= 1
    assert summary["effectors"][0]["distance"] < 1e-3


def test_study_prints_a_table_and_writes_a_png(sample, tmp_path, capsys):
    asf, amc = sample
    plot = tmp_path / "study.png"
    argv = ["study", str(asf), str(amc), "--chain", "lowerback:rfingers", "--solvers", "pinv,ccd"]
    argv += ["--steps", "0.1,0.5", "--epsilons", "0.01,0.001", "--max-iterations", "300"]
    argv += ["--reachable", "3", "--unreachable", "2", "--plot", str(plot)]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("chain lowerback:rfingers: 3 reachable, 2 unreachable")
    header, rows = lines[1].split(), [line.split() for line in lines[2:10]]
    assert header[:4] == ["solver", "step", "epsilon", "max_it"]
    assert len(rows) == 8 and {row[0] for row in rows} == {"pinv", "ccd"}
    assert all(float(row[5]) == 0.0 for row in rows)  # no unreachable target converges
    assert Image.open(plot).size == (1100, 460)


def test_study_rejects_unknown_solver(sample, capsys):
    asf, amc = sample
    assert (
        main(["study", str(asf), str(amc), "--chain", "lowerback:rfingers", "--solvers", "magic"])
        == 2
    )
    assert "unknown solver" in capsys.readouterr().err
