"""The kinematics command line: info and fk, ``python -m kinematics``, --version, output errors."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kinematics import forward_kinematics, read_amc, read_asf
from kinematics.cli.main import main


def test_info_skeleton_and_motion(mocap, capsys):
    assert main(["info", str(mocap / "01.asf"), str(mocap / "01_01.amc")]) == 0
    out = capsys.readouterr().out
    assert "31 bones, 59 rotational dofs" in out
    assert "lfemur" in out and "(-160 20) (-70 70) (-60 70)" in out
    assert "2751 frames (1..2751) at 120 Hz, 22.925 s" in out


def test_info_frame_rate_option(assets, capsys):
    assert (
        main(["info", str(assets / "skeleton.asf"), str(assets / "walk.amc"), "--frame-rate", "60"])
        == 0
    )
    assert "360 frames (1..360) at 60 Hz, 6.000 s" in capsys.readouterr().out


def test_fk_npz(mocap, tmp_path):
    out = tmp_path / "fk.npz"
    assert (
        main(
            [
                "fk",
                str(mocap / "skeleton.asf"),
                str(mocap / "walk.amc"),
                "-o",
                str(out),
                "--frames",
                "11:20:3",
            ]
        )
        == 0
    )
    skeleton = read_asf(mocap / "skeleton.asf")
    pose = forward_kinematics(skeleton, read_amc(mocap / "walk.amc", skeleton))
    with np.load(out) as data:
        assert data["bones"].tolist() == list(skeleton.bone_names)
        assert data["frames"].tolist() == [11, 14, 17, 20]
        assert data["start"].dtype == data["end"].dtype == np.float64
        np.testing.assert_array_equal(data["start"], pose.start[10:20:3])
        np.testing.assert_array_equal(data["end"], pose.end[10:20:3])


@pytest.mark.parametrize(
    "frames, numbers",
    [
        ("1:5", [1, 2, 3, 4, 5]),
        ("50", [50]),
        ("1:360:100", [1, 101, 201, 301]),
        ("358:", [358, 359, 360]),
        (":2", [1, 2]),
        ("360", [360]),
    ],
)
def test_fk_frames_are_amc_frame_numbers_last_included(assets, tmp_path, frames, numbers):
    out = tmp_path / "fk.npz"
    argv = ["fk", str(assets / "skeleton.asf"), str(assets / "walk.amc"), "-o", str(out)]
    assert main([*argv, "--frames", frames]) == 0
    skeleton = read_asf(assets / "skeleton.asf")
    pose = forward_kinematics(skeleton, read_amc(assets / "walk.amc", skeleton))
    with np.load(out) as data:
        assert data["frames"].tolist() == numbers
        np.testing.assert_array_equal(data["end"], pose.end[np.subtract(numbers, 1)])


def test_fk_help_describes_the_files_frame_numbers(capsys):
    assert main(["fk", "--help"]) == 0
    assert "frame numbers as in the file" in capsys.readouterr().out


def test_fk_csv(assets, tmp_path):
    out = tmp_path / "fk.csv"
    assert (
        main(
            ["fk", str(assets / "skeleton.asf"), str(assets / "rest.amc"), "-o", str(out), "--csv"]
        )
        == 0
    )
    rows = out.read_text().splitlines()
    assert rows[0] == "frame,bone,start_x,start_y,start_z,end_x,end_y,end_z"
    assert len(rows) == 1 + 31
    frame, bone, *values = rows[2].split(",")
    skeleton = read_asf(assets / "skeleton.asf")
    pose = forward_kinematics(skeleton, read_amc(assets / "rest.amc", skeleton))
    assert (frame, bone) == ("1", "lhipjoint")
    np.testing.assert_array_equal([float(v) for v in values], [*pose.start[0, 1], *pose.end[0, 1]])


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "500:600"],
            "frame 500 is not in {amc}, which holds frames 1..360",
        ),
        (
            ["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "0:10"],
            "frame 0 is not in {amc}, which holds frames 1..360",
        ),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "361"], "holds frames 1..360"),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "20:10"], "comes after the last"),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "a:b"], "must be integers"),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "::0"], "step must be 1 or more"),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "1:2:3:4"], "FIRST:LAST[:STEP]"),
        (
            ["fk", "{asf}", "{amc}", "-o", "/nonexistent/dir/out.npz"],
            "cannot write /nonexistent/dir/out.npz: the folder /nonexistent/dir does not exist",
        ),
        (["fk", "{asf}", "{amc}", "-o", "{tmp}"], "cannot write {tmp}: it is a directory"),
        (["info", "{missing}"], "cannot read file"),
        (["fk", "{asf}", "{amc}"], "the following arguments are required: -o/--output"),
    ],
)
def test_bad_arguments_exit_2(assets, tmp_path, capsys, args, message):
    names = {
        "asf": assets / "skeleton.asf",
        "amc": assets / "walk.amc",
        "out": tmp_path / "out.npz",
        "missing": tmp_path / "missing.asf",
        "tmp": tmp_path,
    }
    assert main([a.format(**names) for a in args]) == 2
    err = capsys.readouterr().err
    assert message.format(**names) in err and "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert sorted(tmp_path.iterdir()) == []  # no output, no temporary file


def test_output_cut_short_by_the_reader_is_quiet(assets):
    command = (
        f"{sys.executable} -m kinematics.cli.main study {assets / 'skeleton.asf'} "
        f"{assets / 'rest.amc'} --chain lhumerus:lhand | head -1"
    )
    run = subprocess.run(["bash", "-c", command], capture_output=True, text=True)
    assert run.stdout.startswith("chain lhumerus:lhand")
    assert run.stderr == ""


ROOT = Path(__file__).resolve().parents[3]


def run_module(*args: str, cwd=None) -> subprocess.CompletedProcess:
    """``python -m kinematics ARGS`` as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "kinematics", *args], capture_output=True, text=True, cwd=cwd
    )


def test_python_m_kinematics_works_like_the_console_script(assets):
    run = run_module("info", str(assets / "skeleton.asf"))
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith(f"skeleton {assets / 'skeleton.asf'}: ")
    bad = run_module("info", str(assets / "missing.asf"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert len(bad.stderr.splitlines()) == 1


def test_version_of_both_programs():
    declared = re.search(r'^version = "(.+)"$', (ROOT / "pyproject.toml").read_text(), re.M)
    run = run_module("--version")
    assert run.returncode == 0 and run.stdout == f"kinematics {declared.group(1)}\n"
    viewer = subprocess.run(
        [sys.executable, "-m", "viewer", "--version"], capture_output=True, text=True
    )
    assert viewer.returncode == 0 and viewer.stdout == f"kinematics-viewer {declared.group(1)}\n"


def test_a_bad_argument_is_one_line(capsys):
    assert main(["fk", "--frames"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kinematics fk: error: argument --frames: expected one argument")
    assert len(err.splitlines()) == 1


def test_output_error_names_the_users_path_not_a_temporary_file(assets, tmp_path):
    folder = tmp_path / "out.npz"
    folder.mkdir()
    run = run_module(
        "fk", str(assets / "skeleton.asf"), str(assets / "rest.amc"), "-o", str(folder)
    )
    assert run.returncode == 2
    assert run.stderr == f"kinematics fk: error: cannot write {folder}: it is a directory\n"
    assert ".tmp" not in run.stderr and list(folder.iterdir()) == []


def test_counts_are_singular_for_one(tmp_path, tiny_asf, capsys):
    amc = tmp_path / "one.amc"
    skeleton = read_asf(tiny_asf)
    from kinematics import Posture, write_amc

    write_amc(amc, Posture.rest(skeleton), skeleton)
    assert main(["info", str(tiny_asf), str(amc)]) == 0
    out = capsys.readouterr().out
    assert ": 1 frame (1..1) at 120 Hz" in out
    assert "1 frames" not in out
    out_path = tmp_path / "fk.npz"
    assert main(["fk", str(tiny_asf), str(amc), "-o", str(out_path)]) == 0
    assert capsys.readouterr().out.startswith("wrote 1 frame x ")


def test_readme_says_how_to_run_the_commands_and_shows_real_syntax():
    text = (ROOT / "README.md").read_text()
    quick_start = re.search(r"## Quick start\n\n```sh\n(.*?)```", text, re.S).group(1)
    assert [line.split()[:2] for line in quick_start.splitlines()] == [
        ["make", "run"],
        ["make", "test"],
    ]
    assert "source .venv/bin/activate" in text and ".venv/bin/kinematics" in text
    from kinematics.cli.main import build_parser

    skeleton, motion = "assets/skeleton.asf", "assets/rest.amc"
    study = ["study", skeleton, motion, "--chain", "lhumerus:lhand"]
    synopsis = re.search(r"\nkinematics study (.*?)```", text, re.S).group(1)
    for option in ("--solvers", "--steps", "--epsilons", "--max-iterations"):
        values = re.findall(rf"{option} ([^\s\]`]+)", synopsis)
        assert values, option
        for value in values:
            build_parser().parse_args([*study, option, value])
    from kinematics.ik.options import SOLVER_NAMES

    for value in re.findall(r"--solvers ([^\s\]`]+)", text):
        assert set(value.split(",")) <= set(SOLVER_NAMES), value


def test_version_and_the_commands_start_without_what_they_do_not_use():
    """``--version`` imports neither numba nor matplotlib; no command imports matplotlib
    until ``study`` draws (the start-up time is measured in benchmarks/bench_startup.py)."""
    code = (
        "import sys; from kinematics.cli import main; main(['--version']); "
        "print(sorted(m for m in ('numba', 'matplotlib') if m in sys.modules)); "
        "import kinematics.cli.main; print('matplotlib' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    version, loaded, plotting = result.stdout.splitlines()
    assert version.startswith("kinematics ") and loaded == "[]" and plotting == "False"
