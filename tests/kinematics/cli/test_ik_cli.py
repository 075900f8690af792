"""The ``kinematics ik`` and ``kinematics study`` commands."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SYNTHETIC_ASF
from PIL import Image

from kinematics import Posture, forward_kinematics, read_amc, read_asf, write_amc
from kinematics.cli.main import main
from kinematics.ik.chain import Chain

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
    assert lines[-1] == f"wrote {plot}"


def test_study_rejects_unknown_solver(sample, capsys):
    asf, amc = sample
    assert (
        main(["study", str(asf), str(amc), "--chain", "lowerback:rfingers", "--solvers", "magic"])
        == 2
    )
    assert "unknown solver" in capsys.readouterr().err


def synthetic_files(tmp_path):
    """An ASF skeleton and a one-frame AMC posture of it, and the ``spine:hand`` effector there."""
    asf, amc = tmp_path / "s.asf", tmp_path / "s.amc"
    asf.write_text(SYNTHETIC_ASF)
    skeleton = read_asf(asf)
    posture = Posture.rest(skeleton)
    posture.angles[skeleton.dof_mask] = 10.0
    write_amc(amc, posture, skeleton)
    return asf, amc


@pytest.mark.parametrize(
    "target",
    [
        ["-1.5,2.5,-0.5"],
        ["-1.5", "2.5", "-0.5"],
        ["-1.5,2.5,-0.5"],
        ["--target=-1.5,2.5,-0.5"],
        ["-1.5 2.5 -0.5"],
        ["-1.5e0", "2.5", "-5e-1"],
    ],
)
def test_ik_target_is_x_y_z_or_x_comma_y_comma_z_also_negative(tmp_path, capsys, target):
    asf, amc = synthetic_files(tmp_path)
    option = [] if target[0].startswith("--target=") else ["--target"]
    argv = ["ik", str(asf), str(amc), "--chain", "spine:hand", *option, *target]
    assert main([*argv, "--solver", "ccd", "-o", str(tmp_path / "out.amc")]) in (0, 1)
    summary = json.loads(capsys.readouterr().out)
    assert summary["effectors"][0]["target"] == [-1.5, 2.5, -0.5]


@pytest.mark.parametrize(
    "target, message",
    [
        (["nan,1,2"], "a point's coordinates must be finite; got 'nan,1,2'"),
        (["1", "inf", "2"], "must be finite"),
        (["1,2"], "a point is three numbers X,Y,Z or X Y Z"),
        (["1,2,3,4"], "a point is three numbers"),
        (["-1,2"], "expected one argument"),
        ([], "expected one argument"),
    ],
)
def test_ik_bad_target_is_one_line_exit_2(tmp_path, capsys, target, message):
    asf, amc = synthetic_files(tmp_path)
    argv = ["ik", str(asf), str(amc), "--chain", "spine:hand", "-o", str(tmp_path / "out.amc")]
    assert main([*argv, "--target", *target]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out.amc").exists()


def test_ik_output_checked_before_solving(tmp_path, capsys, monkeypatch):
    import kinematics.cli.ik

    monkeypatch.setattr(kinematics.cli.ik, "solve_ik", None)  # calling it would fail
    asf, amc = synthetic_files(tmp_path)
    argv = ["ik", str(asf), str(amc), "--chain", "spine:hand", "--target", "1", "2", "0"]
    assert main([*argv, "-o", str(tmp_path / "no" / "out.amc")]) == 2
    assert capsys.readouterr().err == (
        f"kinematics ik: error: cannot write {tmp_path / 'no' / 'out.amc'}: "
        f"the folder {tmp_path / 'no'} does not exist\n"
    )


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--spread", "-10"], "--spread must be between 0 and 180 degrees (0 excluded); got -10"),
        (["--spread", "0"], "--spread must be between 0 and 180 degrees"),
        (["--spread", "181"], "--spread must be between 0 and 180 degrees"),
        (["--spread", "nan"], "--spread must be between 0 and 180 degrees"),
        (["--spread", "inf"], "--spread must be between 0 and 180 degrees"),
        (["--reachable", "-1"], "--reachable must be a number of targets, 0 or more; got -1"),
        (["--unreachable", "-3"], "--unreachable must be a number of targets, 0 or more"),
        (["--reachable", "0", "--unreachable", "0"], "the study needs a target"),
        (["--plot", "p.txt"], "the plot is written as .png, .pdf, .svg"),
        (["--plot", "{tmp}/missing/p.png"], "cannot write {tmp}/missing/p.png: the folder"),
        (["--plot", "{tmp}"], "the plot is written as"),
        (["--plot", "{tmp}/folder.png"], "cannot write {tmp}/folder.png: it is a directory"),
        (["--steps", "0.1,-1"], "--steps: each value must be finite and > 0"),
        (["--epsilons", "0"], "--epsilons: each value must be finite and > 0"),
        (["--max-iterations", "0"], "--max-iterations: each value must be an integer >= 1"),
        (["--epsilons", ","], "expected comma-separated numbers"),
        (["--solvers", "pinv,magic"], "unknown solver 'magic'"),
        (["--damping", "-1"], "--damping must be finite and > 0"),
    ],
)
def test_study_checks_its_options_before_the_run(tmp_path, capsys, monkeypatch, extra, message):
    import kinematics.cli.ik

    def no_study(*args, **kwargs):
        raise AssertionError("the study ran")

    monkeypatch.setattr(kinematics.cli.ik, "run_study", no_study)
    (tmp_path / "folder.png").mkdir()
    asf, amc = synthetic_files(tmp_path)
    argv = ["study", str(asf), str(amc), "--chain", "spine:hand"]
    assert main([*argv, *(word.format(tmp=tmp_path) for word in extra)]) == 2
    err = capsys.readouterr().err
    assert message.format(tmp=tmp_path) in err, err
    assert "Traceback" not in err and len(err.splitlines()) == 1


def test_study_help_gives_every_grid_option_a_default(capsys):
    assert main(["study", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for expected in (
        "--steps STEPS step values, comma-separated (default 0.05,0.1,0.2,0.5,1)",
        "--epsilons EPSILONS convergence distances, length units, comma-separated "
        "(default 0.01,0.001,0.0001)",
        "--max-iterations MAX_ITERATIONS iteration budgets, comma-separated (default 100,1000)",
        "(default pinv,dls,transpose,ccd,sdls)",
        "--damping DAMPING damped least squares lambda",
        ".png, .pdf, .svg",
    ):
        assert expected in text


@pytest.mark.parametrize("extension", [".png", ".pdf", ".svg"])
def test_study_plot_in_each_format(tmp_path, capsys, extension):
    asf, amc = synthetic_files(tmp_path)
    plot = tmp_path / f"study{extension}"
    argv = ["study", str(asf), str(amc), "--chain", "spine:hand", "--solvers", "pinv,dls"]
    argv += ["--steps", "0.5", "--epsilons", "0.01", "--max-iterations", "50"]
    assert main([*argv, "--reachable", "2", "--unreachable", "1", "--plot", str(plot)]) == 0
    start = plot.read_bytes()[:8]
    assert {".png": start == b"\x89PNG\r\n\x1a\n", ".pdf": start.startswith(b"%PDF")}.get(
        extension, b"<svg" in plot.read_bytes()[:2000] or b"<?xml" in start
    )
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
