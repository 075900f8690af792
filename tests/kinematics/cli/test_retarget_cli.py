"""``kinematics retarget``: what it writes, the map it shows and takes, and its errors (exit 2)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from bvh_humanoid import humanoid_bvh
from rigs import mixamo_rig

from kinematics import (
    find_retarget_map,
    forward_kinematics,
    read_amc,
    read_asf,
    read_bvh,
    retarget,
)
from kinematics.cli.main import main


@pytest.fixture
def files(assets, tmp_path):
    """The bundled skeleton and walk, and the Mixamo-named rig to put the walk on."""
    return assets / "skeleton.asf", assets / "walk.amc", mixamo_rig(tmp_path)


def test_retarget_writes_the_motion_on_the_target_skeleton(files, tmp_path, capsys):
    asf, amc, rig = files
    out = tmp_path / "walk-mixamo.bvh"
    assert main(["retarget", str(asf), str(amc), "--to", str(rig), "-o", str(out)]) == 0
    said = capsys.readouterr().out
    assert f"wrote 360 frames of {amc} on mixamo.bvh" in said and "feet locked" in said
    target, written = read_bvh(out)
    source = read_asf(asf)
    expected = retarget(source, read_amc(amc, source), read_bvh(rig)[0])
    assert target.bone_names == expected.skeleton.bone_names
    ends = forward_kinematics(target, written).end - forward_kinematics(target, expected).end
    assert np.abs(ends).max() < 1e-6


def test_retarget_writes_an_amc_with_its_asf_beside_for_a_bvh_target(files, tmp_path, capsys):
    asf, amc, rig = files
    out = tmp_path / "walk-mixamo.amc"
    argv = ["retarget", str(asf), str(amc), "--to", str(rig), "-o", str(out), "--no-feet"]
    assert main(argv) == 0
    said = capsys.readouterr().out
    assert "feet not locked" in said and "walk-mixamo.asf" in said
    skeleton = read_asf(tmp_path / "walk-mixamo.asf")
    assert read_amc(out, skeleton).num_frames == 360


def test_a_bvh_source_onto_an_asf_target_writes_an_amc_alone(assets, tmp_path, capsys):
    source = tmp_path / "humanoid.bvh"
    source.write_text(humanoid_bvh(scheme="cmu", frames=4))
    out = tmp_path / "arms-down.amc"
    argv = ["retarget", str(source), "--to", str(assets / "skeleton.asf"), "-o", str(out)]
    assert main(argv) == 0
    assert not (tmp_path / "arms-down.asf").exists(), "the target's own ASF is the skeleton"
    motion = read_amc(out, read_asf(assets / "skeleton.asf"))
    assert motion.num_frames == 4


def test_map_alone_prints_the_map_and_a_map_file_is_taken(files, tmp_path, capsys):
    asf, amc, rig = files
    assert main(["retarget", str(asf), str(amc), "--to", str(rig), "--map"]) == 0
    shown = json.loads(capsys.readouterr().out)
    expected = find_retarget_map(read_asf(asf), read_bvh(rig)[0])
    assert [[g["source"], g["target"]] for g in shown["groups"]] == [
        [list(s), list(t)] for s, t in expected.groups
    ]
    legs = {
        "groups": [g for g in shown["groups"] if "Leg" in g["target"][0] or g["source"] == ["root"]]
    }
    (tmp_path / "legs.json").write_text(json.dumps(legs))
    out = tmp_path / "legs.bvh"
    argv = ["retarget", str(asf), str(amc), "--to", str(rig), "--map", str(tmp_path / "legs.json")]
    assert main(argv + ["-o", str(out)]) == 0
    target, written = read_bvh(out)
    arm = target.bone_index("mixamorig:LeftArm")
    assert (
        not written.angles[:, arm].any()
        and written.angles[:, target.bone_index("mixamorig:LeftUpLeg")].any()
    )


@pytest.mark.parametrize(
    ("extra", "said"),
    [
        ([], "give the file to write, -o OUT.amc, OUT.bvh or OUT.glb"),
        (["--map", "-o", "OUT.bvh"], "--map without a file prints the map only"),
        (
            ["-o", "out.txt"],
            "the motion is written as BVH (.bvh), AMC (.amc) or glTF (.glb, .gltf)",
        ),
    ],
)
def test_bad_arguments_exit_2_saying_why(files, capsys, extra, said):
    asf, amc, rig = files
    assert main(["retarget", str(asf), str(amc), "--to", str(rig), *extra]) == 2
    error = capsys.readouterr().err
    assert said in error and "Traceback" not in error


def test_a_bad_map_file_exits_2_with_its_file_and_line(files, tmp_path, capsys):
    asf, amc, rig = files
    bad = tmp_path / "bad.json"
    bad.write_text('{"groups": [\n  {"source": ["lhumerus"], "target": ["mixamorig:LeftArmm"]}\n]}')
    argv = ["retarget", str(asf), str(amc), "--to", str(rig), "--map", str(bad), "-o", "x.bvh"]
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"{bad}:2: group 1: target bone 'mixamorig:LeftArmm' is not a joint")
    assert "did you mean mixamorig:LeftArm" in error
    assert not (tmp_path / "x.bvh").exists()


def test_a_bad_target_file_exits_2_with_its_file_and_line(files, tmp_path, capsys):
    asf, amc, _ = files
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    argv = ["retarget", str(asf), str(amc), "--to", str(bad), "-o", str(tmp_path / "x.bvh")]
    assert main(argv) == 2
    assert capsys.readouterr().err.startswith(f"{bad}:4:")
