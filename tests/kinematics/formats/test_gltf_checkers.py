"""The glTF files the project writes, checked by others: the Khronos validator and Blender.

Every kind of file written (binary and JSON, with and without the capsule mesh, with no,
one and several animations, from an ASF/AMC and from a Z-up BVH in centimetres) gets no
error and no warning from the glTF-Validator. Blender's own glTF add-on imports them and
its pose bones stand where the project's forward kinematics puts the joints, in metres;
and a file Blender writes (an armature with an action) reads back with its bones where
Blender has them. All Blender work is one run (its start costs some seconds).
"""

from __future__ import annotations

import numpy as np
import pytest
from bvh_humanoid import write_humanoid
from gltf_tools import blender, validate

import kinematics as k
from kinematics.core.joints import up_turn

FRAMES_CHECKED = (0, 7, 33)


def random_motion(skeleton, motion, seed: int):
    """``motion`` with every rotational dof at random (+-120 degrees) and the root wandering."""
    rng = np.random.default_rng(seed)
    moved = motion.copy()
    moved.angles[:] = np.where(skeleton.dof_mask, rng.uniform(-120, 120, moved.angles.shape), 0)
    moved.translation[:, 0] += np.cumsum(rng.normal(size=(motion.num_frames, 3)), axis=0)
    return moved


@pytest.fixture(scope="module")
def written(tmp_path_factory, assets):
    """The files written, each with the joint positions (F, J, 3) it should hold in metres."""
    folder = tmp_path_factory.mktemp("gltf")
    skeleton = k.read_asf(assets / "skeleton.asf")
    walk = k.read_amc(assets / "walk.amc", skeleton)
    bvh = write_humanoid(folder, "humanoid.bvh", up="z", unit=0.01, frames=40, frame_time="0.04")
    bvh_skeleton, bvh_motion = k.read_bvh(bvh)
    bvh_motion = random_motion(bvh_skeleton, bvh_motion, 5)
    cases = {
        "walk.glb": (skeleton, {"walk": walk}, True),
        "walk.gltf": (skeleton, {"walk": walk}, False),
        "humanoid.gltf": (bvh_skeleton, {"dance": bvh_motion}, True),
        "humanoid.glb": (bvh_skeleton, {"dance": bvh_motion, "walk": walk_of(bvh_motion)}, False),
        "rest.glb": (skeleton, {}, True),
    }
    files = {}
    for name, (source, motions, mesh) in cases.items():
        conversion = k.write_gltf(folder / name, source, motions, mesh=mesh)
        turn = up_turn(conversion.up).T * conversion.metres_per_unit
        expected = {n: k.joint_positions(source, m) @ turn for n, m in motions.items()}
        height = float(np.ptp((k.joint_positions(source, k.Posture.rest(source)) @ turn)[:, 1]))
        files[name] = (folder / name, source, expected, height)
    return folder, files


def walk_of(motion):
    """A second motion of the same skeleton: the first one's frames backwards."""
    backwards = motion.copy()
    backwards.angles[:] = motion.angles[::-1]
    backwards.translation[:] = motion.translation[::-1]
    return backwards


def test_the_validator_finds_no_error_or_warning_in_any_file_written(written):
    folder, files = written
    reports = validate([path for path, *_ in files.values()])
    assert len(reports) == len(files)
    for report in reports:
        issues = report["issues"]
        found = [(m["code"], m.get("pointer")) for m in issues["messages"] if m["severity"] <= 1]
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, (report["uri"], found)
    assert {r["uri"] for r in reports} == set(files)


def test_blender_imports_the_files_and_writes_one_that_reads_back(written):
    folder, files = written
    imported = ("walk.glb", "humanoid.gltf")
    rates = {"walk.glb": 120, "humanoid.gltf": 25}
    spec = {
        "imports": [
            {"path": str(files[name][0]), "fps": rates[name], "frames": list(FRAMES_CHECKED)}
            for name in imported
        ],
        "export": {"path": str(folder / "blender.glb"), "fps": 30, "frames": 20},
    }
    result = blender(spec, folder)
    for name, heads in zip(imported, result["imports"], strict=True):
        _, source, expected, height = files[name]
        positions = next(iter(expected.values()))
        assert 1.5 < height < 1.9, f"{name}: a person stands {height} m tall"
        for frame in FRAMES_CHECKED:
            bones = heads[str(frame)]
            assert set(bones) == set(source.joint_names), name
            for joint, head in bones.items():
                where = positions[frame, source.joint_names.index(joint)]
                assert np.abs(np.array(head) - where).max() < 1e-4 * height, (name, frame, joint)

    skeleton, motions = k.read_gltf(folder / "blender.glb")
    (motion,) = motions.values()
    assert motion.num_frames == 20 and motion.frame_rate == 30.0
    positions = k.joint_positions(skeleton, motion)
    exported = result["export"]
    bones = set(exported["1"])
    assert bones == {"hips", "spine", "head", "upperarm.L", "forearm.L", "hand.L", "thigh.L",
                     "shin.L", "prop"}  # fmt: skip
    assert bones < set(skeleton.joint_names)
    for frame, heads in exported.items():
        for joint, head in heads.items():
            where = positions[int(frame) - 1, skeleton.joint_names.index(joint)]
            assert np.abs(np.array(head) - where).max() < 1e-5, (frame, joint)
    assert skeleton.dofs[skeleton.bone_index("spine")] == ("rx", "ry", "rz"), "no moves but roots"
