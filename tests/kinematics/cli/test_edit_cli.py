"""``kinematics feet`` and ``kinematics ik --blend``: exit codes, strict JSON, outputs read back."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kinematics import forward_kinematics, read_amc, read_asf, read_bvh, write_bvh
from kinematics.cli.main import main
from kinematics.edit.sidecar import read_sidecar, sidecar_path


def strict(text: str) -> dict:
    return json.loads(text, parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))


@pytest.fixture(scope="module")
def walk(assets):
    return assets / "skeleton.asf", assets / "walk.amc"


def test_feet_locks_the_feet_and_prints_the_contacts(walk, tmp_path, capsys):
    asf, amc = walk
    out = tmp_path / "locked.amc"
    assert main(["feet", str(asf), str(amc), "-o", str(out), "--blend", "4", "--sidecar"]) == 0
    summary = strict(capsys.readouterr().out)
    skeleton = read_asf(asf)
    motion, locked = read_amc(amc, skeleton), read_amc(out, skeleton)
    assert locked.num_frames == motion.num_frames and summary["frames"] == [1, 360]
    assert set(summary["contacts"]) == {"lfoot", "ltoes", "rfoot", "rtoes"}
    for bone, intervals in summary["contacts"].items():
        assert intervals and all(1 <= a <= b <= 360 for a, b in intervals), bone
    assert summary["skate_after"]["all"] < summary["skate_before"]["all"] / 10
    assert summary["unreached"] == {bone: [] for bone in summary["contacts"]}
    assert summary["legs"]["ltoes"] == "lfemur" and summary["seconds"] > 0
    first, last = summary["contacts"]["lfoot"][0]
    ends = forward_kinematics(skeleton, locked).end[first - 1 : last, skeleton.bone_index("lfoot")]
    assert np.ptp(ends, axis=0).max() < 2e-3  # held in place (AMC keeps 6 decimals)
    edits = read_sidecar(sidecar_path(out), skeleton, locked)
    assert [(lock.first + 1, lock.last + 1) for lock in edits.locks if lock.bone == "lfoot"] == [
        tuple(pair) for pair in summary["contacts"]["lfoot"]
    ]


def test_feet_takes_named_bones_and_thresholds(walk, tmp_path, capsys):
    asf, amc = walk
    out = tmp_path / "locked.amc"
    argv = ["feet", str(asf), str(amc), "-o", str(out), "--feet", "ltoes", "--feet", "rtoes"]
    assert (
        main(argv + ["--height", "2", "--speed", "20", "--ground", "0", "--min-frames", "3"]) == 0
    )
    summary = strict(capsys.readouterr().out)
    assert set(summary["contacts"]) == {"ltoes", "rtoes"}
    assert (summary["ground"], summary["height"], summary["speed"]) == (0.0, 2.0, 20.0)


def test_feet_on_a_bvh_writes_a_bvh(walk, tmp_path, capsys):
    asf, amc = walk
    skeleton = read_asf(asf)
    bvh = tmp_path / "walk.bvh"
    write_bvh(bvh, skeleton, read_amc(amc, skeleton))
    out = tmp_path / "locked.bvh"
    assert main(["feet", str(bvh), "-o", str(out)]) in (0, 1)
    summary = strict(capsys.readouterr().out)
    _, locked = read_bvh(out)
    assert (
        locked.num_frames == 360 and summary["skate_after"]["all"] < summary["skate_before"]["all"]
    )


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--feet", "nose"], "unknown foot bone 'nose'"),
        (["--height", "-1"], "height must be"),
        (["--blend", "-2"], "--blend"),
    ],
)
def test_feet_bad_input_is_one_line_and_status_2(walk, tmp_path, capsys, extra, message):
    asf, amc = walk
    out = tmp_path / "locked.amc"
    assert main(["feet", str(asf), str(amc), "-o", str(out), *extra]) == 2
    error = capsys.readouterr().err
    assert message in error and "Traceback" not in error and len(error.strip().splitlines()) == 1
    assert not out.exists()


def test_feet_needs_the_motion_after_an_asf(walk, tmp_path, capsys):
    asf, _ = walk
    assert main(["feet", str(asf), "-o", str(tmp_path / "x.amc")]) == 2
    assert "needs the AMC motion" in capsys.readouterr().err


def test_ik_blend_writes_the_whole_motion_with_the_edit_eased_in_and_out(walk, tmp_path, capsys):
    asf, amc = walk
    skeleton = read_asf(asf)
    motion = read_amc(amc, skeleton)
    hand = skeleton.bone_index("lhand")
    target = forward_kinematics(skeleton, motion.posture(99)).end[hand] + [0.0, 1.0, 0.5]
    out = tmp_path / "edited.amc"
    argv = ["ik", str(asf), str(amc), "--frame", "100", "--chain", "lhumerus:lhand"]
    argv += ["--target", *map(str, target), "--blend", "20", "-o", str(out)]
    assert main(argv) == 0
    assert strict(capsys.readouterr().out)["converged"]
    edited = read_amc(out, skeleton)
    assert edited.num_frames == motion.num_frames
    reached = forward_kinematics(skeleton, edited.posture(99)).end[hand]
    assert np.linalg.norm(reached - target) < 2e-3
    changed = np.flatnonzero(np.abs(edited.angles - motion.angles).max(axis=(1, 2)) > 1e-9)
    assert changed.min() >= 99 - 20 and changed.max() <= 99 + 20 and len(changed) > 30
    one = tmp_path / "one.amc"
    assert main([*argv[:-4], "-o", str(one)]) == 0  # without --blend: the one frame
    assert read_amc(one, skeleton).num_frames == 1


def test_ik_blend_must_be_a_number_of_frames(walk, tmp_path, capsys):
    asf, amc = walk
    argv = ["ik", str(asf), str(amc), "--chain", "lhumerus:lhand", "--target", "0,0,0"]
    assert main([*argv, "--blend", "-1", "-o", str(tmp_path / "x.amc")]) == 2
    assert "--blend" in capsys.readouterr().err


def test_feet_exits_1_and_names_the_frames_a_leg_cannot_reach(walk, tmp_path, capsys):
    asf, amc = walk
    out = tmp_path / "locked.amc"
    argv = ["feet", str(asf), str(amc), "-o", str(out), "--feet", "lfoot", "--ground", "6"]
    assert main(argv + ["--height", "8"]) == 1  # pins lifted to a floor 6 units up
    summary = strict(capsys.readouterr().out)
    missed = summary["unreached"]["lfoot"]
    contacts = summary["contacts"]["lfoot"]
    assert missed and all(any(a <= f <= b for a, b in contacts) for f in missed)
    assert read_amc(out, read_asf(asf)).num_frames == 360
