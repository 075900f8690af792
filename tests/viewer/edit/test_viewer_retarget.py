"""The viewer's "Retarget onto...": the undoable step, the figure beside the character and what is
drawn of it, and the errors it reports (no window)."""

from __future__ import annotations

import numpy as np
import pytest
from rigs import mixamo_rig, smpl_rig

from kinematics import read_bvh, retarget
from viewer.edit.commands import retarget_onto, switch_scene
from viewer.edit.undo import redo, undo
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import upload_points


@pytest.fixture
def state(assets):
    """The bundled skeleton with its walk and wave, the wave shown at frame 40."""
    state = ViewerState()
    files = [assets / "skeleton.asf", assets / "walk.amc", assets / "wave.amc"]
    switch_scene(state, load_files(files, None), "opened")
    state.playback.seek(40, state.num_frames())
    return state


class Recorder:
    """Takes what :func:`upload_points` gives a renderer."""

    def update_markers(self, *arrays) -> None:
        self.markers = arrays

    def update_pose(self, start, end, radius, joint_radius, floor, color=None) -> None:
        self.pose = start, end, radius, joint_radius, floor, color


def test_retarget_onto_shows_the_motion_beside_as_an_undoable_step(state, tmp_path):
    rig = mixamo_rig(tmp_path)
    shown = state.motion()
    assert retarget_onto(state, rig)
    assert state.message == "retargeted wave.amc onto mixamo.bvh, shown beside it"
    assert state.history.undo_names == ["Retarget onto mixamo.bvh"]
    assert state.motion() is shown and state.playback.frame == 40, "the motion and frame stay"
    (figure,) = state.scene.beside_of(shown)
    assert figure.name == "wave.amc on mixamo.bvh"
    skeleton = read_bvh(rig)[0]
    expected = retarget(state.scene.skeleton, shown.motion, skeleton)
    assert np.allclose(figure.scene.motions[0].motion.angles, expected.angles)
    assert figure.shift > 0.5, "to the side, clear of the character"
    floor = state.floor_height()
    low = min(
        figure.points(f, floor).end[:, 1].min() for f in range(0, shown.motion.num_frames, 10)
    )
    assert low == pytest.approx(floor + figure.scene.joint_radius.min(), abs=0.05), "on the floor"
    state.select(0)  # the walk: the figure was made from the wave
    assert state.scene.beside_of(state.motion()) == []
    state.select(1)
    assert retarget_onto(state, smpl_rig(tmp_path))
    first, second = state.scene.beside_of(state.motion())
    assert second.shift > first.shift + 0.3, "each new figure further to the side"
    undo(state)
    assert [f.name for f in state.scene.beside] == ["wave.amc on mixamo.bvh"]
    redo(state)
    assert len(state.scene.beside) == 2


def test_the_figure_beside_is_drawn_at_the_frame_shown(state, tmp_path):
    drawn = Recorder()
    upload_points(drawn, state, state.scene.display_points(state.posture()))
    alone = len(drawn.pose[0])
    assert retarget_onto(state, mixamo_rig(tmp_path))
    (figure,) = state.scene.beside_of(state.motion())
    upload_points(drawn, state, state.scene.display_points(state.posture()))
    start, end = drawn.pose[0], drawn.pose[1]
    assert len(start) == alone + figure.scene.skeleton.num_bones
    expected = figure.points(40, state.floor_height())
    assert np.allclose(start[alone:], expected.start) and np.allclose(end[alone:], expected.end)
    state.ik.enabled = True
    state.ik.add(state.scene.skeleton, "lhumerus:lhand", state.posture())
    upload_points(drawn, state, state.scene.display_points(state.posture()))
    assert drawn.pose[5].shape == (len(drawn.pose[0]), 3), "a colour for every bone drawn"


def test_what_cannot_be_retargeted_is_said_under_the_files(state, tmp_path, assets):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    assert not retarget_onto(state, bad)
    assert state.message.startswith(f"{bad}:4:") and state.message_is_error
    assert not retarget_onto(state, assets / "walk.amc")
    assert "an AMC holds a motion: choose a skeleton (ASF, BVH)" in state.message
    plain = tmp_path / "plain.bvh"
    plain.write_text(
        "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
        " JOINT b\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
        "  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0\n"
    )
    assert not retarget_onto(state, plain)
    assert state.message.startswith("cannot retarget onto plain.bvh: no joints")
    assert state.scene.beside == () and state.history.undo_names == []
    empty = ViewerState()
    switch_scene(empty, load_files([assets / "skeleton.asf"], None), "opened")
    assert not retarget_onto(empty, tmp_path / "any.bvh")
    assert empty.message == "open a motion before retargeting it"
