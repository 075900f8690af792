"""glTF 2.0 in and out: round trips keep every joint, the units and axes rule, what is read.

Positions are compared in glTF's space (metres, y up): the source's joint positions
scaled by the metres per unit the writer used and turned upright, to 1e-6 of the size of
the figure's motion at every frame.
"""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
from bvh_humanoid import write_humanoid

import kinematics as k
from kinematics.core.joints import up_turn
from kinematics.formats.gltf.animation import _Channel, _interpolate
from kinematics.formats.gltf.write import metres_per_file_unit, standing_posture


def in_gltf_space(skeleton, motion, conversion):
    """Joint positions (F, J, 3) of ``motion`` in metres, y up, as the writer converted them."""
    return (
        k.joint_positions(skeleton, motion)
        @ up_turn(conversion.up).T
        * (conversion.metres_per_unit)
    )


def size_of(positions) -> float:
    return float(np.ptp(positions.reshape(-1, 3), axis=0).max())


def assert_same_joints(positions, expected):
    size = size_of(expected)
    assert positions.shape == expected.shape
    worst = float(np.abs(positions - expected).max())
    assert worst <= 1e-6 * size, f"{worst / size:.2e} of the size"


def random_motion(skeleton, motion, seed: int, frames: int = 30):
    """A motion of ``frames`` frames with every rotational dof at random and the root wandering."""
    rng = np.random.default_rng(seed)
    count = skeleton.num_bones
    angles = np.where(skeleton.dof_mask, rng.uniform(-175, 175, (frames, count, 3)), 0.0)
    translation = np.repeat(motion.translation[:1], frames, axis=0)
    translation[:, 0] += np.cumsum(rng.normal(size=(frames, 3)), axis=0) * 3.0
    return k.Motion(
        angles, translation, np.zeros((frames, count)), True, motion.frame_rate,
        skeleton=skeleton, frame_time=motion.frame_time,
    )  # fmt: skip


@pytest.fixture
def walk(assets):
    skeleton = k.read_asf(assets / "skeleton.asf")
    return skeleton, k.read_amc(assets / "walk.amc", skeleton)


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_an_asf_motion_reads_back_with_every_joint_where_it_was(tmp_path, walk, suffix):
    skeleton, motion = walk
    path = tmp_path / f"walk{suffix}"
    conversion = k.write_gltf(path, skeleton, {"walk": motion}, mesh=True)
    assert conversion.up == "y"
    assert conversion.metres_per_unit == pytest.approx(0.0254 / skeleton.length_unit)
    read, motions = k.read_gltf(path)
    assert list(motions) == ["walk"]
    back = motions["walk"]
    assert read.joint_names == skeleton.joint_names
    assert back.num_frames == motion.num_frames and back.frame_rate == motion.frame_rate
    assert_same_joints(k.joint_positions(read, back), in_gltf_space(skeleton, motion, conversion))
    assert read.metres_per_unit == 1.0


def test_gltf_to_gltf_keeps_the_joints_the_skeleton_and_the_rate(tmp_path, walk):
    skeleton, motion = walk
    k.write_gltf(tmp_path / "one.glb", skeleton, random_motion(skeleton, motion, 1))
    first, motions = k.read_gltf(tmp_path / "one.glb")
    conversion = k.write_gltf(tmp_path / "two.glb", first, motions)
    assert conversion == (1.0, "y")
    second, again = k.read_gltf(tmp_path / "two.glb")
    assert second.bone_names == first.bone_names and second.dofs == first.dofs
    np.testing.assert_allclose(second.axis, first.axis, atol=1e-12)
    (a,), (b,) = motions.values(), again.values()
    assert b.frame_rate == a.frame_rate
    assert_same_joints(k.joint_positions(second, b), k.joint_positions(first, a))


@pytest.mark.parametrize(
    "options",
    [
        {"up": "z", "unit": 0.01},
        {"up": "y", "unit": 1.0, "positions": True},
        {"up": "y", "unit": 0.0254, "scheme": "cmu", "frame_time": "0.0333333"},
    ],
    ids=["z-up-cm", "positions-m", "inches"],
)
def test_bvh_to_gltf_to_bvh_keeps_every_joint_at_every_frame(tmp_path, options):
    source = write_humanoid(tmp_path, "source.bvh", frames=3, **options)
    skeleton, motion = k.read_bvh(source)
    motion = random_motion(skeleton, motion, 2)
    k.write_bvh(tmp_path / "moving.bvh", skeleton, motion)
    skeleton, motion = k.read_bvh(tmp_path / "moving.bvh")
    conversion = k.write_gltf(tmp_path / "moving.glb", skeleton, motion)
    assert conversion.up == options["up"] and conversion.metres_per_unit == options["unit"]
    read, motions = k.read_gltf(tmp_path / "moving.glb")
    k.write_bvh(tmp_path / "back.bvh", read, motions["moving"])
    back_skeleton, back = k.read_bvh(tmp_path / "back.bvh")
    assert back_skeleton.joint_names == skeleton.joint_names
    assert back.frame_time == motion.frame_time
    assert_same_joints(
        k.joint_positions(back_skeleton, back), in_gltf_space(skeleton, motion, conversion)
    )


def test_the_unit_is_the_asf_s_or_else_the_one_that_makes_a_person(tmp_path, walk):
    skeleton, _ = walk
    assert skeleton.metres_per_unit == pytest.approx(0.0254 / 0.45)
    rest = k.Posture.rest(skeleton)
    assert metres_per_file_unit(skeleton, rest, "y") == skeleton.metres_per_unit
    for unit in (1.0, 0.01, 0.0254, 0.001):
        bvh = write_humanoid(tmp_path, f"{unit}.bvh", unit=unit, up="z")
        found, motion = k.read_bvh(bvh)
        assert found.metres_per_unit is None
        assert metres_per_file_unit(found, standing_posture(found, motion), "z") == unit


def test_a_given_unit_and_up_axis_are_used(tmp_path, walk):
    skeleton, motion = walk
    conversion = k.write_gltf(tmp_path / "w.glb", skeleton, motion, metres_per_unit=2.0, up="z")
    assert conversion == (2.0, "z")
    read, motions = k.read_gltf(tmp_path / "w.glb")
    assert_same_joints(
        k.joint_positions(read, motions["w"]), in_gltf_space(skeleton, motion, conversion)
    )


def test_several_motions_are_several_animations_in_order(tmp_path, walk):
    skeleton, motion = walk
    motions = {"slow": motion, "random": random_motion(skeleton, motion, 3, frames=7)}
    k.write_gltf(tmp_path / "two.glb", skeleton, motions)
    read, back = k.read_gltf(tmp_path / "two.glb")
    assert list(back) == ["slow", "random"]
    assert back["random"].num_frames == 7
    k.write_gltf(tmp_path / "none.glb", skeleton)
    rest_skeleton, none = k.read_gltf(tmp_path / "none.glb")
    assert none == {} and rest_skeleton.joint_names == skeleton.joint_names


def test_bad_motions_and_paths_are_refused_before_anything_is_written(tmp_path, walk):
    skeleton, motion = walk
    with pytest.raises(ValueError, match="ends in .glb or .gltf"):
        k.write_gltf(tmp_path / "w.fbx", skeleton, motion)
    broken = motion.copy()
    broken.angles[4, 3, 0] = np.nan
    with pytest.raises(ValueError, match="frame 4"):
        k.write_gltf(tmp_path / "w.glb", skeleton, broken)
    with pytest.raises(ValueError, match="metres_per_unit"):
        k.write_gltf(tmp_path / "w.glb", skeleton, motion, metres_per_unit=0.0)
    assert not list(tmp_path.iterdir())


def edit_gltf(tmp_path, skeleton, motion, change, name="edited.gltf"):
    """Write ``motion`` as .gltf, let ``change`` edit its JSON (a dict), write it back."""
    path = tmp_path / name
    conversion = k.write_gltf(path, skeleton, {"m": motion})
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))
    return path, in_gltf_space(skeleton, motion, conversion)


def test_joints_below_a_scaled_moved_armature_node_read_where_they_stand(tmp_path, walk):
    skeleton, motion = walk

    def armature(document):
        document["nodes"].append(
            {"name": "Armature", "children": [0], "scale": [0.01] * 3, "translation": [1, 2, 3]}
        )
        document["scenes"][0]["nodes"][0] = len(document["nodes"]) - 1

    path, expected = edit_gltf(tmp_path, skeleton, motion, armature)
    read, motions = k.read_gltf(path)
    assert read.bone_names[0] == skeleton.bone_names[0]
    assert_same_joints(k.joint_positions(read, motions["m"]), 0.01 * expected + [1, 2, 3])


def test_a_node_given_by_its_matrix_reads_as_its_translation_and_rotation(tmp_path, walk):
    skeleton, motion = walk

    def as_matrix(document):
        for node in document["nodes"][1:]:
            if "rotation" in node or "translation" in node:
                x, y, z, w = node.pop("rotation", [0, 0, 0, 1])
                turn = k.core.rotations.quaternion_to_matrix([w, x, y, z])
                matrix = np.eye(4)
                matrix[:3, :3], matrix[:3, 3] = turn, node.pop("translation", [0, 0, 0])
                node["matrix"] = matrix.T.reshape(-1).tolist()

    path, expected = edit_gltf(tmp_path, skeleton, motion, as_matrix)
    read, motions = k.read_gltf(path)
    assert_same_joints(k.joint_positions(read, motions["m"]), expected)


def test_step_keys_at_a_given_rate_hold_each_key_to_the_next(tmp_path, walk):
    skeleton, motion = walk
    motion = random_motion(skeleton, motion, 4, frames=6)

    def step(document):
        for sampler in document["animations"][0]["samplers"]:
            sampler["interpolation"] = "STEP"

    path, expected = edit_gltf(tmp_path, skeleton, motion, step)
    read, motions = k.read_gltf(path, frame_rate=2 * motion.frame_rate)
    doubled = motions["m"]
    assert doubled.num_frames == 11 and doubled.frame_rate == 2 * motion.frame_rate
    assert_same_joints(k.joint_positions(read, doubled)[1::2], expected[:-1])


def test_cubic_spline_keys_pass_through_their_values_with_their_tangents():
    keys = np.array([0.0, 1.0, 3.0])
    values = np.array([[0.0], [1.0], [5.0]])
    tangents = np.array([[0.0], [2.0], [0.0]])
    output = np.concatenate([tangents, values, tangents], axis=1).reshape(-1, 1)
    channel = _Channel(0, "translation", keys, output, "CUBICSPLINE")
    at = np.array([-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 4.0])
    sampled = _interpolate(channel, at)[:, 0]
    # Hermite on [0, 1]: s=0.5 gives (0 + 1) / 2 + (0 - 2) / 8 * 1; on [1, 3] at its middle
    # (1 + 5) / 2 + (2 - 0) / 8 * 2.
    np.testing.assert_allclose(sampled, [0.0, 0.0, 0.25, 1.0, 3.5, 5.0, 5.0])
    step = _interpolate(_Channel(0, "translation", keys, values, "STEP"), at)[:, 0]
    np.testing.assert_allclose(step, [0.0, 0.0, 0.0, 1.0, 1.0, 5.0, 5.0])


def test_unevenly_spaced_keys_are_sampled_at_their_shortest_interval(tmp_path, walk):
    skeleton, motion = walk
    motion = random_motion(skeleton, motion, 6, frames=4)

    def uneven(document):
        times = document["accessors"][document["animations"][0]["samplers"][0]["input"]]
        view = document["bufferViews"][times["bufferView"]]
        data = bytearray(base64.b64decode(document["buffers"][0]["uri"].split(",", 1)[1]))
        keys = np.array([0.0, 0.1, 0.2, 0.4], dtype="<f4")
        data[view["byteOffset"] : view["byteOffset"] + 16] = keys.tobytes()
        times["min"], times["max"] = [0.0], [0.4]
        encoded = base64.b64encode(bytes(data)).decode()
        document["buffers"][0]["uri"] = "data:application/octet-stream;base64," + encoded
        document["animations"][0].pop("extras")

    path, expected = edit_gltf(tmp_path, skeleton, motion, uneven)
    read, motions = k.read_gltf(path)
    sampled = motions["m"]
    assert sampled.frame_rate == pytest.approx(10.0)
    assert sampled.num_frames == 5
    positions = k.joint_positions(read, sampled)
    assert_same_joints(positions[[0, 1, 2, 4]], expected)
