"""The kinematics command line: info and fk."""

import subprocess
import sys

import numpy as np
import pytest

from kinematics import forward_kinematics, read_amc, read_asf
from kinematics.cli import main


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
                "10:20:3",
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
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "500:600"], "selects no frame"),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "a:b"], "must be integers"),
        (["fk", "{asf}", "{amc}", "-o", "{out}", "--frames", "::0"], "step must not be 0"),
        (["fk", "{asf}", "{amc}", "-o", "/nonexistent/dir/out.npz"], "No such file"),
        (["info", "{missing}"], "cannot read file"),
    ],
)
def test_bad_arguments_exit_2(assets, tmp_path, capsys, args, message):
    names = {
        "asf": assets / "skeleton.asf",
        "amc": assets / "walk.amc",
        "out": tmp_path / "out.npz",
        "missing": tmp_path / "missing.asf",
    }
    assert main([a.format(**names) for a in args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "out.npz").exists()


def test_output_cut_short_by_the_reader_is_quiet(assets):
    command = (
        f"{sys.executable} -m kinematics.cli study {assets / 'skeleton.asf'} "
        f"{assets / 'rest.amc'} --chain lhumerus:lhand | head -1"
    )
    run = subprocess.run(["bash", "-c", command], capture_output=True, text=True)
    assert run.stdout.startswith("chain lhumerus:lhand")
    assert run.stderr == ""
