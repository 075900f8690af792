"""The viewer opens glTF files (their animations as motions) and saves motions as glTF by name."""

from __future__ import annotations

import numpy as np
import pytest
from bvh_humanoid import write_humanoid

import kinematics as k
from kinematics import FormatError
from viewer.edit.bake_save import bake_selected, default_save_name, save_selected
from viewer.edit.commands import add_target, switch_scene
from viewer.model.file_browser import FileBrowser
from viewer.model.presets import presets
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import update_ik


def opened(*paths) -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files(list(paths), None), "opened")
    state.playback.playing = False
    return state


@pytest.fixture
def dance(tmp_path):
    """A Mixamo-named glTF file with two animations, from a Z-up BVH in centimetres."""
    skeleton, motion = k.read_bvh(write_humanoid(tmp_path, "mixamo.bvh", up="z", frames=6))
    backwards = motion.copy()
    backwards.angles[:] = motion.angles[::-1]
    path = tmp_path / "dance.glb"
    k.write_gltf(path, skeleton, {"Walk": motion, "Back": backwards})
    return path


def test_a_gltf_file_opens_with_its_animations_in_metres_y_up(dance, assets):
    state = opened(dance)
    scene = state.scene
    assert scene.source == "gltf" and scene.up == "y" and scene.scale == 1.0
    assert [m.name for m in scene.motions] == ["dance-Walk.glb", "dance-Back.glb"]
    assert presets(scene.skeleton)["left arm"].startswith("mixamorig:LeftShoulder:")
    joined = load_files([dance], scene)
    assert len(joined.motions) == 4, "the same skeleton joins the scene"
    with pytest.raises(FormatError, match="the skeleton shown is a GLTF's"):
        load_files([assets / "walk.amc"], scene)
    with pytest.raises(FormatError, match="apart from ASF/AMC"):
        load_files([dance, assets / "skeleton.asf"], None)
    assert "dance.glb" in FileBrowser(dance.parent).entries()[1]


def test_a_baked_motion_saves_as_gltf_by_its_name(dance, tmp_path):
    assert default_save_name("dance-Walk.glb") == "dance-Walk-ik.glb"
    state = opened(dance)
    target = add_target(state, "mixamorig:LeftArm:mixamorig:LeftHand")
    target.position = target.position + [-0.1, 0.25, 0.15]
    update_ik(state)
    state.ik_controls.bake_range = [1, 6]
    bake_selected(state)
    assert save_selected(state)
    path = tmp_path / default_save_name(state.motion().name)
    assert path.suffix == ".glb"
    assert state.messages["bake"].text == f"saved {path}"
    skeleton, motions = k.read_gltf(path)
    (again,) = motions.values()
    expected = k.joint_positions(state.scene.skeleton, state.motion().motion)
    np.testing.assert_allclose(k.joint_positions(skeleton, again), expected, atol=1e-6)
    state.ik_controls.save_path = str(tmp_path / "as.amc")
    bake_selected(state)
    assert save_selected(state) and (tmp_path / "as.asf").is_file(), "an AMC needs its ASF"
