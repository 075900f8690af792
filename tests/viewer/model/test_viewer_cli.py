"""The viewer's command line: bad input is one line and exit 2, checked before any work."""

import subprocess
import sys

import pytest

from kinematics.cli.options import target_arguments
from viewer.app import MSAA_SAMPLES, build_parser, offscreen_max_samples


def viewer(*args: str, cwd=None) -> subprocess.CompletedProcess:
    """``python -m viewer ARGS`` as a user runs it (``kinematics-viewer``)."""
    return subprocess.run(
        [sys.executable, "-m", "viewer", *args], capture_output=True, text=True, cwd=cwd
    )


def assert_one_line_exit_2(run: subprocess.CompletedProcess, message: str) -> None:
    assert run.returncode == 2, run.stderr
    assert message in run.stderr, run.stderr
    assert len(run.stderr.splitlines()) == 1 and "Traceback" not in run.stderr


# A missing skeleton is given too: the argument is refused before any file is read.
@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--headless", "--screenshot", "/nonexistent/a.png"],
            "kinematics-viewer: error: cannot write /nonexistent/a.png: "
            "the folder /nonexistent does not exist",
        ),
        (
            ["--screenshot", "{tmp}"],
            "kinematics-viewer: error: cannot write {tmp}: it is a directory",
        ),
        (
            ["--headless", "--screenshot", "o.png", "--msaa", "3"],
            "argument --msaa: the sample counts that work are 0, 2, 4, 8, 16 (0: off); got '3'",
        ),
        (["--size", "100000x100000"], "argument --size: the largest size is 16384x16384"),
        (["--size", "16385x10"], "the largest size is 16384x16384"),
        (["--target", "nan,1,2"], "argument --target: a point's coordinates must be finite"),
        (["--target", "1", "inf", "2"], "a point's coordinates must be finite"),
        (["--target", "1,2"], "a point is three numbers X,Y,Z or X Y Z"),
        (["--headless"], "--headless needs --screenshot OUT.png"),
        (["--trace", "/nonexistent/t.jsonl"], "cannot write /nonexistent/t.jsonl: the folder"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, args, message):
    run = viewer(
        *(a.format(tmp=tmp_path) for a in args), str(tmp_path / "missing.asf"), cwd=tmp_path
    )
    assert_one_line_exit_2(run, message.format(tmp=tmp_path))
    assert list(tmp_path.iterdir()) == []


def test_more_samples_than_the_renderer_has_is_refused(tmp_path):
    try:
        most = offscreen_max_samples()
    except Exception as error:  # any failure to get a context
        pytest.skip(f"no offscreen OpenGL context: {error}")
    above = [n for n in MSAA_SAMPLES if n > most]
    if not above:
        pytest.skip(f"the renderer takes every sample count ({most} at most)")
    shot = tmp_path / "o.png"
    run = viewer("--headless", "--screenshot", str(shot), "--msaa", str(above[0]))
    assert_one_line_exit_2(
        run, f"--msaa {above[0]}: this renderer supports at most {most} samples per pixel"
    )
    assert not shot.exists()


@pytest.mark.parametrize(
    "words",
    [
        ["--target", "-2,1,3"],
        ["--target", "-2", "1", "3"],
        ["--target=-2,1,3"],
        ["--target", "-2 1 3"],
    ],
)
def test_a_target_is_x_y_z_or_x_comma_y_comma_z_also_negative(words):
    args = build_parser().parse_args(target_arguments(["--chain", "lhumerus:lhand", *words]))
    assert args.target == [[-2.0, 1.0, 3.0]]


def test_negative_targets_of_several_chains():
    argv = [
        "--chain",
        "a:b",
        "--target",
        "-2,-1,-3",
        "--chain",
        "c:d",
        "--target",
        "-1e3",
        "0",
        "-5",
    ]
    args = build_parser().parse_args(target_arguments(argv))
    assert args.target == [[-2.0, -1.0, -3.0], [-1000.0, 0.0, -5.0]]
    assert args.chain == ["a:b", "c:d"]


def test_negative_target_through_the_program(assets, tmp_path):
    shot = tmp_path / "shot.png"
    files = [str(assets / "skeleton.asf"), str(assets / "rest.amc")]
    run = viewer(
        "--headless",
        "--screenshot",
        str(shot),
        "--size",
        "64x48",
        "--chain",
        "lhumerus:lhand",
        "--target",
        "-2,1,3",
        *files,
    )
    if run.returncode != 0 and "context" in run.stderr.lower():
        pytest.skip(f"no offscreen OpenGL context: {run.stderr}")
    assert run.returncode == 0, run.stderr
    assert shot.is_file()
