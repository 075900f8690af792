"""Reading ASF skeletons: the real CMU files, the project's own, and format variants."""

import numpy as np
import pytest

from kinematics import read_asf
from kinematics.core.rotations import axis_rotation

CMU_BONES = (
    "root lhipjoint lfemur ltibia lfoot ltoes rhipjoint rfemur rtibia rfoot rtoes lowerback "
    "upperback thorax lowerneck upperneck head lclavicle lhumerus lradius lwrist lhand lfingers "
    "lthumb rclavicle rhumerus rradius rwrist rhand rfingers rthumb"
).split()


def check_topological(skeleton):
    assert skeleton.bone_names[0] == "root"
    assert skeleton.parent[0] == -1
    assert all(0 <= skeleton.parent[b] < b for b in range(1, skeleton.num_bones))


@pytest.mark.parametrize("name", ["01.asf", "skeleton.asf"])
def test_reads_cmu_skeletons(mocap, name):
    skeleton = read_asf(mocap / name)
    assert skeleton.bone_names == tuple(CMU_BONES)
    check_topological(skeleton)
    assert skeleton.num_rotation_dofs == 59
    np.testing.assert_allclose(np.linalg.norm(skeleton.direction[1:], axis=1), 1.0)
    for b in range(skeleton.num_bones):
        np.testing.assert_allclose(skeleton.axis[b] @ skeleton.axis[b].T, np.eye(3), atol=1e-12)


def test_cmu_bone_fields(mocap):
    skeleton = read_asf(mocap / "01.asf")
    femur = skeleton.bone_index("lfemur")
    assert skeleton.length[femur] == pytest.approx(7.1578)
    np.testing.assert_allclose(skeleton.direction[femur], [0.34202, -0.939693, 0], atol=1e-6)
    np.testing.assert_allclose(skeleton.axis[femur], axis_rotation(2, np.radians(20)), atol=1e-12)
    assert skeleton.dofs[femur] == ("rx", "ry", "rz")
    np.testing.assert_allclose(
        np.degrees(skeleton.limits[femur]), [[-160, 20], [-70, 70], [-60, 70]], atol=1e-12
    )
    clavicle = skeleton.bone_index("lclavicle")
    assert skeleton.dofs[clavicle] == ("ry", "rz")
    assert skeleton.dof_mask[clavicle].tolist() == [False, True, True]
    assert np.isinf(skeleton.limits[clavicle, 0]).all()
    assert skeleton.dofs[0] == ("tx", "ty", "tz", "rx", "ry", "rz")
    assert skeleton.length_unit == 0.45 and skeleton.degrees
    assert skeleton.bone_names[skeleton.parent[skeleton.bone_index("lhand")]] == "lwrist"


def test_reads_project_skeleton(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    assert skeleton.bone_names == tuple(CMU_BONES)
    check_topological(skeleton)
    path = [skeleton.bone_names[b] for b in skeleton.ancestors(skeleton.bone_index("lhand"))]
    assert path[:4] == ["lhand", "lwrist", "lradius", "lhumerus"]


def test_tiny_skeleton(tiny_asf):
    skeleton = read_asf(tiny_asf)
    assert skeleton.bone_names == ("root", "upper", "lower")
    np.testing.assert_allclose(skeleton.axis[0], axis_rotation(2, np.pi / 2), atol=1e-12)
    assert skeleton.limits[2, 2].tolist() == [-np.inf, np.inf]
    assert skeleton.children(1) == [2]


VARIANT = """\
:hierarchy
\tbegin
\t\troot chest   # comment after a line
\t\tchest arm
\tend
# sections may come in any order
:root\r
   order RZ RY RX TX TY TZ
   axis ZYX
   position 1 2 3
   orientation 0 0 0
:units
   angle rad
:bonedata
  begin
    name arm
    direction 0 0 2
    length 1.5
    axis 0.1 0.2 0.3 ZYX
    dof rz tx rx
    limits (-1.0 1.0)
           ( -inf  inf )
           (-0.5 0.5)
  end
  begin
    name chest
    direction 0 1 0
    length 1
    axis 0 0 0 XYZ
    dof RY
    limits (-inf 0.25)
  end
"""


def test_format_variants(tmp_path):
    path = tmp_path / "variant.asf"
    path.write_bytes(VARIANT.replace("\n", "\r\n").encode())
    skeleton = read_asf(path)
    assert skeleton.bone_names == ("root", "chest", "arm")
    assert skeleton.dofs[0] == ("rz", "ry", "rx", "tx", "ty", "tz")
    assert skeleton.rotation_order[0].tolist() == [2, 1, 0]
    np.testing.assert_allclose(skeleton.root_position, [1, 2, 3])
    arm = skeleton.bone_index("arm")
    assert skeleton.dofs[arm] == ("rz", "tx", "rx")
    assert skeleton.rotation_order[arm].tolist() == [2, 0, 1]
    assert skeleton.dof_mask[arm].tolist() == [True, False, True]
    np.testing.assert_allclose(skeleton.limits[arm, 2], [-1.0, 1.0])
    np.testing.assert_allclose(skeleton.limits[arm, 0], [-0.5, 0.5])
    np.testing.assert_allclose(skeleton.direction[arm], [0, 0, 1])
    expected = axis_rotation(0, 0.1) @ axis_rotation(1, 0.2) @ axis_rotation(2, 0.3)
    np.testing.assert_allclose(skeleton.axis[arm], expected, atol=1e-12)
    assert skeleton.limits[1, 1].tolist() == [-np.inf, 0.25]
    assert not skeleton.degrees
