"""Skeleton topology: the bones below a bone, the bones that can start a chain, limb ends."""

import kinematics as k

# The root has two children: the BVH reader adds a helper bone for each.
FORKED_BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
\tJOINT LeftUpLeg
\t{
\t\tOFFSET 1 0 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tJOINT LeftLeg
\t\t{
\t\t\tOFFSET 0 -2 0
\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 0 -2 0
\t\t\t}
\t\t}
\t}
}
MOTION
Frames: 1
Frame Time: 0.1
0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
"""


def test_descendants_are_depth_first_below_the_bone(assets):
    skeleton = k.read_asf(assets / "skeleton.asf")
    names = skeleton.bone_names
    below = [names[b] for b in skeleton.descendants(skeleton.bone_index("lhumerus"))]
    assert below[:3] == ["lradius", "lwrist", "lhand"]
    for bone in range(skeleton.num_bones):
        found = skeleton.descendants(bone)
        assert bone not in found and all(bone in skeleton.ancestors(b) for b in found)
        assert sorted(found) == sorted(
            b for b in range(skeleton.num_bones) if b != bone and bone in skeleton.ancestors(b)
        )
        for index, other in enumerate(found):  # each before the bones below it
            assert all(b in found[index + 1 :] for b in skeleton.descendants(other))


def test_chain_bases_and_limb_ends(assets):
    skeleton = k.read_asf(assets / "skeleton.asf")
    names = skeleton.bone_names
    leaves = {b for b in range(skeleton.num_bones) if not skeleton.children(b)}
    assert set(skeleton.chain_bases) == set(range(skeleton.num_bones)) - leaves
    assert names[skeleton.limb_end(skeleton.bone_index("lhumerus"))] in ("lhand", "lfingers")
    leaf = next(iter(leaves))
    assert skeleton.limb_end(leaf) == leaf and skeleton.descendants(leaf) == ()


def test_helper_bones_are_left_out(tmp_path):
    path = tmp_path / "forked.bvh"
    path.write_text(FORKED_BVH)
    skeleton, _ = k.read_bvh(path)
    assert skeleton.helper.any()
    hips = skeleton.bone_index("Hips")
    names = [skeleton.bone_names[b] for b in skeleton.descendants(hips)]
    assert "Spine" in names and "LeftLeg" in names
    assert not any(skeleton.helper[b] for b in skeleton.descendants(hips))
    assert not any(skeleton.helper[b] for b in skeleton.chain_bases)
    assert not skeleton.helper[skeleton.limb_end(hips)]
