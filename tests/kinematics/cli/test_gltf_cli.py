"""The commands with glTF files: convert to and from them, info, fk, ik and feet on them."""

from __future__ import annotations

import json

import numpy as np
import pytest
from bvh_humanoid import write_humanoid

import kinematics as k
from kinematics.cli.main import main
from kinematics.core.joints import up_turn


def test_convert_asf_amc_to_glb_and_back_to_bvh_and_amc(tmp_path, assets, capsys):
    out = tmp_path / "walk.glb"
    assert main(["convert", str(assets / "skeleton.asf"), str(assets / "walk.amc"), str(out),
                 "--mesh"]) == 0  # fmt: skip
    said = capsys.readouterr().out
    assert "1 animation" in said and "metres, 0.0564444 per file unit" in said
    assert "with capsules" in said
    skeleton = k.read_asf(assets / "skeleton.asf")
    walk = k.read_amc(assets / "walk.amc", skeleton)
    expected = k.joint_positions(skeleton, walk) * skeleton.metres_per_unit
    read, motions = k.read_gltf(out)
    assert list(motions) == ["walk"]
    for target in ("back.bvh", "back.amc"):
        assert main(["convert", str(out), str(tmp_path / target)]) == 0
    back_skeleton, back = k.read_bvh(tmp_path / "back.bvh")
    np.testing.assert_allclose(k.joint_positions(back_skeleton, back), expected, atol=1e-5)
    amc_skeleton = k.read_asf(tmp_path / "back.asf")
    amc = k.read_amc(tmp_path / "back.amc", amc_skeleton)
    # The ASF holds the glTF skeleton's helper bones as bones: compare the joints by name.
    named = [amc_skeleton.joint_names.index(name) for name in skeleton.joint_names]
    positions = k.joint_positions(amc_skeleton, amc)[:, named]
    np.testing.assert_allclose(positions, expected, atol=1e-5)


def test_convert_a_z_up_bvh_in_centimetres_to_gltf(tmp_path, capsys):
    bvh = write_humanoid(tmp_path, "mixamo.bvh", up="z", unit=0.01)
    out = tmp_path / "mixamo.gltf"
    assert main(["convert", str(bvh), str(out)]) == 0
    assert "0.01 per file unit, z up turned to y" in capsys.readouterr().out
    skeleton, motion = k.read_bvh(bvh)
    read, motions = k.read_gltf(out)
    expected = k.joint_positions(skeleton, motion) @ up_turn("z").T * 0.01
    np.testing.assert_allclose(k.joint_positions(read, motions["mixamo"]), expected, atol=1e-6)
    rest = k.joint_positions(read, k.Posture.rest(read))
    assert np.ptp(rest[:, 1]) == pytest.approx(1.72, abs=0.01), "stands 1.72 m tall, y up"
    assert main(["convert", str(bvh), str(tmp_path / "big.glb"), "--metres-per-unit", "1"]) == 0
    assert main(["convert", str(bvh), str(tmp_path / "x.bvh"), "--mesh"]) == 2
    assert "are for glTF output" in capsys.readouterr().err


def test_info_fk_ik_and_feet_take_a_gltf_file(tmp_path, assets, capsys):
    skeleton = k.read_asf(assets / "skeleton.asf")
    walk = k.read_amc(assets / "walk.amc", skeleton)
    path = tmp_path / "two.glb"
    k.write_gltf(path, skeleton, {"walk": walk, "still": walk.copy()})
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert f"[walk]: {walk.num_frames} frames" in text and "[still]" in text
    assert main(["fk", str(path), "-o", str(tmp_path / "fk.npz"), "--frames", "2:5"]) == 0
    capsys.readouterr()
    saved = np.load(tmp_path / "fk.npz")
    assert list(saved["joints"]) == list(skeleton.joint_names)
    np.testing.assert_array_equal(saved["frames"], [2, 3, 4, 5])
    expected = k.joint_positions(skeleton, walk)[1:5] * skeleton.metres_per_unit
    np.testing.assert_allclose(saved["positions"], expected, atol=1e-6)

    read, motions = k.read_gltf(path)
    hand = k.joint_positions(read, motions["walk"].posture(0))[read.joint_names.index("lhand")]
    target = [str(v) for v in hand + [0.02, 0.03, 0.0]]
    status = main(["ik", str(path), "--chain", "lhumerus:lhand", "--target", *target,
                   "--epsilon", "0.001", "-o", str(tmp_path / "ik.glb")])  # fmt: skip
    assert status == 0, capsys.readouterr()
    assert json.loads(capsys.readouterr().out)["converged"]
    ik_skeleton, solved = k.read_gltf(tmp_path / "ik.glb")
    assert list(solved) == ["ik"] and ik_skeleton.joint_names == read.joint_names
    assert main(["feet", str(path), "-o", str(tmp_path / "feet.glb")]) in (0, 1)
    assert k.read_gltf(tmp_path / "feet.glb")[1]["feet"].num_frames == walk.num_frames
    assert main(["fk", str(path), str(assets / "walk.amc"), "-o", str(tmp_path / "x.npz")]) == 2
    assert "a glTF file holds its motions" in capsys.readouterr().err
