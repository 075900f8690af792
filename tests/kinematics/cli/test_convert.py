"""``kinematics convert`` between BVH and ASF/AMC: the root's position and the frame rate."""

import re

import numpy as np
from bvh_humanoid import write_humanoid

import kinematics as k
from kinematics.cli.main import main

# The root's ASF ``position`` is an offset: FK puts the root at position + the AMC translation.
OFFSET_ASF = """\
:version 1.10
:name offset
:units
  mass 1.0
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 100 200 300
  orientation 0 0 0
:bonedata
  begin
    id 1
    name a
    direction 0 1 0
    length 2
    axis 0 0 0 XYZ
    dof rx
  end
:hierarchy
  begin
    root a
  end
"""
OFFSET_AMC = """\
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 0 0 0
a 0
2
root 4 5 6 0 0 0
a 90
"""


def convert_to_amc(tmp_path, bvh, capsys):
    """Run ``convert bvh OUT.amc``; the ASF and AMC paths and what it printed."""
    amc = tmp_path / "out.amc"
    assert main(["convert", str(bvh), str(amc)]) == 0
    return amc.with_suffix(".asf"), amc, capsys.readouterr().out


def test_asf_position_is_an_offset_of_the_root(tmp_path):
    (tmp_path / "offset.asf").write_text(OFFSET_ASF)
    (tmp_path / "offset.amc").write_text(OFFSET_AMC)
    skeleton = k.read_asf(tmp_path / "offset.asf")
    motion = k.read_amc(tmp_path / "offset.amc", skeleton)
    pose = k.forward_kinematics(skeleton, motion)
    np.testing.assert_array_equal(pose.start[:, 0], [[101, 202, 303], [104, 205, 306]])
    np.testing.assert_allclose(pose.end[:, 1], [[101, 204, 303], [104, 205, 308]], atol=1e-12)


def test_bvh_to_asf_writes_position_zero_and_absolute_root_positions(tmp_path, capsys):
    bvh = write_humanoid(tmp_path, "offset.bvh", scheme="lafan", unit=0.01)
    skeleton, motion = k.read_bvh(bvh)
    assert skeleton.rest_translation[0].tolist() == [0.0, 100.0, 0.0]  # the root's OFFSET
    asf, amc, _ = convert_to_amc(tmp_path, bvh, capsys)
    assert "  position 0.0 0.0 0.0\n" in asf.read_text()
    back = k.read_asf(asf)
    again = k.read_amc(amc, back)
    np.testing.assert_array_equal(again.translation[:, 0], motion.translation[:, 0])
    a, b = k.forward_kinematics(skeleton, motion), k.forward_kinematics(back, again)
    np.testing.assert_allclose(b.start, a.start, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.end, a.end, rtol=0, atol=1e-9)


def test_bvh_to_asf_amc_to_bvh_keeps_fk(tmp_path, capsys):
    bvh = write_humanoid(tmp_path, "in.bvh", scheme="cmu", frames=4)
    skeleton, motion = k.read_bvh(bvh)
    asf, amc, _ = convert_to_amc(tmp_path, bvh, capsys)
    back = tmp_path / "back.bvh"
    assert main(["convert", str(asf), str(amc), str(back)]) == 0
    again, again_motion = k.read_bvh(back)
    # The helper bones of joints with several children come back as joints of their own,
    # and the root is called root.
    names = [name for name in skeleton.joint_names if not name.endswith("_end")]
    renamed = ["root" if name == "Hips" else name for name in names]
    before = k.joint_positions(skeleton, motion)[:, [skeleton.joint_names.index(n) for n in names]]
    after = k.joint_positions(again, again_motion)[:, [again.joint_names.index(n) for n in renamed]]
    np.testing.assert_allclose(after, before, rtol=0, atol=1e-9)


def test_the_frame_rate_suggested_for_the_amc_gives_the_same_frame_time(tmp_path, capsys):
    bvh = write_humanoid(tmp_path, "in.bvh", frame_time="0.0333333")
    motion = k.read_bvh(bvh)[1]
    asf, amc, out = convert_to_amc(tmp_path, bvh, capsys)
    rate = re.search(r"--frame-rate (\S+?)\)", out).group(1)
    assert float(rate) == motion.frame_rate
    back = tmp_path / "back.bvh"
    assert main(["convert", str(asf), str(amc), str(back), "--frame-rate", rate]) == 0
    assert "Frame Time: 0.0333333\n" in back.read_text()
    assert k.read_bvh(back)[1].frame_time == 0.0333333


def test_a_root_without_position_channels_keeps_its_offset_as_position(tmp_path, capsys):
    text = write_humanoid(tmp_path, "still.bvh").read_text()
    text = text.replace("CHANNELS 6 Xposition Yposition Zposition", "CHANNELS 3", 1)
    values = [line.split() for line in text.split("Frame Time: 0.0333333\n")[1].splitlines()]
    rows = "".join(" ".join(row[3:]) + "\n" for row in values)
    bvh = tmp_path / "still.bvh"
    bvh.write_text(text.split("Frame Time: 0.0333333\n")[0] + "Frame Time: 0.0333333\n" + rows)
    skeleton, motion = k.read_bvh(bvh)
    asf, amc, _ = convert_to_amc(tmp_path, bvh, capsys)
    back = k.read_asf(asf)
    a = k.forward_kinematics(skeleton, motion)
    b = k.forward_kinematics(back, k.read_amc(amc, back))
    np.testing.assert_allclose(b.end, a.end, rtol=0, atol=1e-9)
