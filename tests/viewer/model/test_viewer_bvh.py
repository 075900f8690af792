"""BVH in the viewer without a window: opening, presets, IK, bake and save, scale and up axis.

The BVH files are the hand-made humanoid of ``bvh_humanoid.py`` under
Mixamo, CMU-BVH and LAFAN1 joint names, in centimetres, metres or CMU's
units, with y or z up.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from bvh_humanoid import HEIGHT, humanoid_bvh, joint_name, write_humanoid

import kinematics as k
from kinematics import FormatError
from viewer.app import main
from viewer.edit.bake_save import bake_selected, default_save_name, save_selected
from viewer.edit.commands import add_target, switch_scene
from viewer.model.figure import HUMAN_HEIGHT, MAX_BONE_RADIUS, MIN_BONE_RADIUS
from viewer.model.file_browser import FileBrowser
from viewer.model.presets import default_custom_chain, presets
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.render.frame import frame_camera, markers, update_ik
from viewer.render.picking import target_points
from viewer.window import open_files

ARM = "mixamorig:LeftArm:mixamorig:LeftHand"
WARMTH = 30  # red minus blue, 8-bit: the skeleton is orange, sky and floor are cool greys
CMU_UNIT = 0.0254 / 0.45  # metres per unit of CMU's ASF (and of its BVH conversions)


def opened(*paths, up: str | None = None) -> ViewerState:
    state = ViewerState()
    switch_scene(state, load_files(list(paths), None, up), "opened")
    state.playback.playing = False
    return state


@pytest.fixture
def mixamo(tmp_path):
    """A Mixamo-like BVH in centimetres, y up."""
    return write_humanoid(tmp_path, "run.bvh", frames=6)


# -- opening ------------------------------------------------------------------


def test_a_bvh_opens_with_its_joint_names_and_frame_rate(tmp_path):
    path = write_humanoid(tmp_path, "film.bvh", frame_time="0.0417083750417", frames=30)
    state = opened(path)
    scene = state.scene
    assert scene.source == "bvh" and scene.name == "film.bvh"
    assert [m.name for m in scene.motions] == ["film.bvh"]
    skeleton = scene.skeleton
    shown = [skeleton.bone_names[b] for b in skeleton.visible_bones]
    assert shown[:3] == ["mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine1"]
    assert not any(">" in name for name in shown), "helper bones are not shown"
    assert len(shown) == 21
    assert state.frame_rate() == pytest.approx(23.976, abs=1e-3)
    assert state.first_frame() == 1 and state.last_frame() == 30
    state.playback.playing = True
    state.playback.advance(0.5, state.frame_rate(), state.num_frames())
    assert state.playback.frame == 11, "half a second of 23.976 fps"


def test_the_drop_path_opens_a_bvh_and_a_bad_one_keeps_the_scene(tmp_path, assets):
    state = opened(assets / "skeleton.asf", assets / "walk.amc")
    good = write_humanoid(tmp_path, "run.bvh")
    assert open_files(state, [str(good)])
    assert state.scene.source == "bvh" and state.message == "opened run.bvh"
    broken = tmp_path / "broken.bvh"
    broken.write_text(humanoid_bvh().replace("Frames: 3", "Frames: 4"))
    scene = state.scene
    assert not open_files(state, [str(broken)])
    assert state.scene is scene and state.message_is_error
    assert state.message.startswith(f"{broken}:")
    assert not open_files(state, [str(good), str(assets / "walk.amc")])
    assert "apart from ASF/AMC" in state.message and state.scene is scene


def test_a_file_that_breaks_the_reader_keeps_the_scene_and_says_so(tmp_path, assets):
    """Not only the reader's own errors: whatever reading raises, the session goes on."""
    state = opened(assets / "skeleton.asf", assets / "walk.amc")
    scene = state.scene
    huge = tmp_path / "huge.bvh"
    huge.write_text(humanoid_bvh().replace("Frames: 3", "Frames: 1000000000000"))
    assert not open_files(state, [str(huge)])
    assert state.scene is scene and state.message_is_error
    assert "huge.bvh" in state.message and len(state.message) <= 200


@pytest.mark.parametrize(
    "failure", [MemoryError("Unable to allocate 131. TiB"), RecursionError(), KeyError("x")]
)
def test_any_failure_while_opening_is_reported_and_the_scene_stays(
    tmp_path, assets, monkeypatch, failure
):
    state = opened(assets / "skeleton.asf", assets / "walk.amc")
    scene = state.scene

    def breaks(*_args, **_kwargs):
        raise failure

    monkeypatch.setattr("viewer.window.load_files", breaks)
    assert not open_files(state, [str(assets / "wave.amc")])
    assert state.scene is scene and state.message_is_error
    assert state.message.startswith("wave.amc: could not be read (")
    assert type(failure).__name__ in state.message


def test_a_bvh_of_the_same_skeleton_joins_another_replaces(tmp_path):
    first = write_humanoid(tmp_path, "walk.bvh")
    second = write_humanoid(tmp_path, "run.bvh", frames=5)
    other = write_humanoid(tmp_path, "lafan.bvh", scheme="lafan")
    state = opened(first)
    skeleton = state.scene.skeleton
    add_target(state, ARM)
    switch_scene(state, load_files([second], state.scene), "opened")
    assert [m.name for m in state.scene.motions] == ["walk.bvh", "run.bvh"]
    assert state.scene.skeleton is skeleton and len(state.ik.targets) == 1, "targets stay"
    assert state.motion().name == "run.bvh" and state.num_frames() == 5
    switch_scene(state, load_files([other], state.scene), "opened")
    assert [m.name for m in state.scene.motions] == ["lafan.bvh"]
    assert state.scene.name == "lafan.bvh" and not state.ik.targets
    with pytest.raises(k.FormatError, match="its skeleton is not that of walk.bvh"):
        load_files([first, other], None)
    both = load_files([first, second], None)
    assert [m.name for m in both.motions] == ["walk.bvh", "run.bvh"]


def test_an_amc_does_not_join_a_bvh_skeleton(tmp_path, assets):
    state = opened(write_humanoid(tmp_path, "run.bvh"))
    with pytest.raises(k.FormatError, match="open its ASF first"):
        load_files([assets / "walk.amc"], state.scene)


def test_the_file_browser_shows_bvh_files(tmp_path):
    for name in ("a.asf", "b.amc", "c.BVH", "d.txt"):
        (tmp_path / name).write_text("")
    assert FileBrowser(tmp_path).entries() == ([], ["a.asf", "b.amc", "c.BVH"])


# -- display scale, floor and camera --------------------------------------------


@pytest.mark.parametrize("unit", [0.01, 1.0, CMU_UNIT], ids=["centimetres", "metres", "cmu-units"])
def test_a_bvh_is_shown_human_sized_whatever_its_unit(tmp_path, unit):
    state = opened(write_humanoid(tmp_path, "x.bvh", unit=unit))
    scene = state.scene
    assert scene.scale == pytest.approx(HUMAN_HEIGHT / HEIGHT * unit)
    end = state.scene.display_points(state.posture()).end
    assert np.ptp(end[:, 1]) == pytest.approx(HUMAN_HEIGHT)
    assert MIN_BONE_RADIUS <= scene.bone_radius.min() <= scene.bone_radius.max() <= MAX_BONE_RADIUS
    lowest = end[:, 1] - scene.joint_radius
    assert state.floor_height() == pytest.approx(lowest.min()), "the floor touches the feet"
    frame_camera(state)
    assert 2.0 < state.camera.distance < 5.0, "the camera frames a 1.7 m figure"
    np.testing.assert_allclose(state.camera.target[1], (end[:, 1].min() + end[:, 1].max()) / 2)


def test_the_floor_is_under_the_lowest_frame(tmp_path):
    text = humanoid_bvh(frames=3).splitlines()
    row = text[-1].split()
    row[1] = "80"  # the hips 20 cm lower in the last frame
    path = tmp_path / "crouch.bvh"
    path.write_text("\n".join([*text[:-1], " ".join(row)]) + "\n")
    state = opened(path)
    scene, motion = state.scene, state.motion().motion
    ends = [scene.display_points(motion.posture(f)).end for f in range(3)]
    lowest = min(float((end[:, 1] - scene.joint_radius).min()) for end in ends)
    assert state.floor_height() == pytest.approx(lowest)
    assert state.floor_height() < float((ends[0][:, 1] - scene.joint_radius).min()) - 0.1


# -- presets --------------------------------------------------------------------

OLD_ASF_PRESETS = {
    "left arm": "lclavicle:lhand@character",
    "left arm from shoulder": "lhumerus:lhand@character",
    "right arm": "rclavicle:rhand@character",
    "right arm from shoulder": "rhumerus:rhand@character",
    "left leg": "lfemur:lfoot@world",
    "right leg": "rfemur:rfoot@world",
    "spine to right fingers": "lowerback:rfingers@character",
}


def test_presets_of_the_asf_skeleton_are_the_course_chains(assets):
    assert presets(k.read_asf(assets / "skeleton.asf")) == OLD_ASF_PRESETS


@pytest.mark.parametrize("scheme", ["mixamo", "cmu", "lafan"])
def test_presets_are_found_by_joint_names(tmp_path, scheme):
    state = opened(write_humanoid(tmp_path, f"{scheme}.bvh", scheme=scheme))

    def name(role):
        return joint_name(role, scheme)

    expected = {
        "left arm": f"{name('lclavicle')}:{name('lhand')}@character",
        "left arm from shoulder": f"{name('larm')}:{name('lhand')}@character",
        "right arm": f"{name('rclavicle')}:{name('rhand')}@character",
        "right arm from shoulder": f"{name('rarm')}:{name('rhand')}@character",
        "left leg": f"{name('lthigh')}:{name('lfoot')}@world",
        "right leg": f"{name('rthigh')}:{name('rfoot')}@world",
        "spine to right hand": f"{name('spine')}:{name('rhand')}@character",
    }
    found = presets(state.scene.skeleton)
    assert found == expected
    if scheme == "mixamo":
        assert found["left arm"] == "mixamorig:LeftShoulder:mixamorig:LeftHand@character"
    if scheme == "cmu":
        assert found["spine to right hand"] == "LowerBack:RightHand@character"
    for text in found.values():
        target = add_target(state, text)
        assert target.reference == text.partition("@")[2]


def renamed(words: dict[str, str], form: str) -> str:
    """The LAFAN1-named humanoid with each ``LeftArm``-like joint renamed by ``form``."""
    text = humanoid_bvh(scheme="lafan")
    for side, letter in (("Left", "L"), ("Right", "R")):
        for part, word in words.items():
            text = re.sub(rf"\b{side}{part}\b", form.format(word=word, letter=letter), text)
    return text


def test_presets_of_blender_and_smpl_names(tmp_path):
    blender = {"Shoulder": "shoulder", "Arm": "upperarm", "ForeArm": "forearm", "Hand": "hand"}
    blender |= {"UpLeg": "thigh", "Leg": "shin", "Foot": "foot", "Toe": "toe"}
    (tmp_path / "blender.bvh").write_text(renamed(blender, "{word}.{letter}"))
    found = presets(opened(tmp_path / "blender.bvh").scene.skeleton)
    assert found["left arm"] == "shoulder.L:hand.L@character"
    assert found["right arm from shoulder"] == "upperarm.R:hand.R@character"
    assert found["left leg"] == "thigh.L:foot.L@world"
    smpl = {"Shoulder": "Collar", "Arm": "Shoulder", "ForeArm": "Elbow", "Hand": "Wrist"}
    smpl |= {"UpLeg": "Hip", "Leg": "Knee", "Foot": "Ankle", "Toe": "Foot"}
    (tmp_path / "smpl.bvh").write_text(renamed(smpl, "{letter}_{word}"))
    found = presets(opened(tmp_path / "smpl.bvh").scene.skeleton)
    assert found["left arm"] == "L_Collar:L_Wrist@character"
    assert found["left arm from shoulder"] == "L_Shoulder:L_Wrist@character"
    assert found["right leg"] == "R_Hip:R_Foot@world", "SMPL's foot is the toe joint"


def test_no_presets_without_known_names_but_the_custom_chain_works(tmp_path):
    text = humanoid_bvh(scheme="lafan")
    for number, name in enumerate(sorted(set(re.findall(r"JOINT (\S+)|ROOT (\S+)", text)))):
        joint = name[0] or name[1]
        text = re.sub(rf"\b{joint}\b", f"bone{number}", text)
    (tmp_path / "plain.bvh").write_text(text)
    state = opened(tmp_path / "plain.bvh")
    skeleton = state.scene.skeleton
    assert presets(skeleton) == {}
    base, effector = default_custom_chain(skeleton)
    assert effector in skeleton.descendants(base)
    add_target(state, f"{skeleton.bone_names[base]}:{skeleton.bone_names[effector]}")


def test_the_custom_chain_lists_show_joints_only(mixamo):
    skeleton = opened(mixamo).scene.skeleton
    names = skeleton.bone_names
    bases = skeleton.chain_bases
    assert all(not skeleton.helper[b] for b in bases)
    assert names[bases[0]] == "mixamorig:Hips"
    below = [names[b] for b in skeleton.descendants(skeleton.bone_index("mixamorig:Spine1"))]
    assert below[:2] == ["mixamorig:Neck", "mixamorig:Head"] and not any(">" in n for n in below)
    base, effector = default_custom_chain(skeleton)
    assert (names[base], names[effector]) == ("mixamorig:LeftArm", "mixamorig:LeftHand")


# -- IK, bake and save -----------------------------------------------------------


def test_ik_moves_a_bvh_chain_to_its_target(mixamo):
    state = opened(mixamo)
    target = add_target(state, ARM)
    assert target.reference == "character"
    start = target.position.copy()
    target.position = start + [-10.0, 25.0, 15.0]  # centimetres, the file's unit
    for _ in range(3):
        update_ik(state)
    assert target.error() < state.ik.options.epsilon
    end = k.forward_kinematics(state.scene.skeleton, state.shown_posture()).end
    np.testing.assert_allclose(end[target.chain.effector_index], target.position, atol=1e-3)
    centre, _, _ = markers(state, state.scene.display_points(state.shown_posture()))
    np.testing.assert_allclose(centre[0], state.scene.to_display(target.position))
    np.testing.assert_allclose(centre[0], target_points(state.ik.targets, state.scene)[0])


def test_bake_and_save_as_bvh_then_as_amc(mixamo, tmp_path):
    state = opened(mixamo)
    target = add_target(state, ARM)
    target.position = target.position + [-10.0, 25.0, 15.0]
    update_ik(state)
    state.ik_controls.bake_range = [1, 6]
    bake_selected(state)
    baked = state.motion().motion
    assert state.unsaved() == ["run.bvh"]
    assert save_selected(state) and not state.unsaved()
    path = tmp_path / "run-ik.bvh"
    assert state.messages["bake"].text == f"saved {path}"
    skeleton, again = k.read_bvh(path)
    assert again.frame_time == baked.frame_time and again.num_frames == 6
    np.testing.assert_allclose(again.angles, baked.angles, atol=1e-9)
    positions = k.joint_positions(state.scene.skeleton, baked)
    np.testing.assert_allclose(k.joint_positions(skeleton, again), positions, atol=1e-6)
    effector = k.forward_kinematics(skeleton, again).end[:, target.chain.effector_index]
    held = effector - again.translation[:, 0]  # the hand moves with the walking character
    assert np.linalg.norm(held - held[0], axis=1).max() < 2e-3
    assert np.linalg.norm(effector[0] - target.position) < 1e-3

    bake_selected(state)
    state.ik_controls.save_path = str(tmp_path / "out" / "run.amc")
    (tmp_path / "out").mkdir()
    assert save_selected(state)
    asf, amc = tmp_path / "out" / "run.asf", tmp_path / "out" / "run.amc"
    assert state.messages["bake"].text == f"saved {amc} and its skeleton {asf}"
    read_back = k.read_asf(asf)
    motion = k.read_amc(amc, read_back)
    ends = k.forward_kinematics(state.scene.skeleton, state.motion().motion).end
    np.testing.assert_allclose(k.forward_kinematics(read_back, motion).end, ends, atol=1e-6)


def test_save_names_and_refusals(mixamo, tmp_path, assets):
    assert default_save_name("walk.amc") == "walk-ik.amc"
    assert default_save_name("run.BVH") == "run-ik.BVH"
    assert default_save_name("take") == "take-ik.amc"
    state = opened(mixamo)
    add_target(state, ARM)
    bake_selected(state)
    state.ik_controls.save_path = str(tmp_path / "run.txt")
    assert not save_selected(state) and state.message_is_error
    assert "saved as AMC (.amc), BVH (.bvh) or glTF (.glb, .gltf)" in state.messages["bake"].text
    assert state.unsaved() == ["run.bvh"] and not (tmp_path / "run.txt").exists()


def test_an_asf_motion_saves_as_bvh(assets, tmp_path):
    state = opened(assets / "skeleton.asf", assets / "walk.amc")
    target = add_target(state, "lhumerus:lhand")
    target.position = target.position + [0.5, 1.0, 0.0]
    state.ik_controls.bake_range = [1, 3]
    bake_selected(state)
    state.ik_controls.save_path = str(tmp_path / "walk.bvh")
    assert save_selected(state) and state.messages["bake"].text == f"saved {tmp_path / 'walk.bvh'}"
    assert not (tmp_path / "walk.asf").exists()
    skeleton, again = k.read_bvh(tmp_path / "walk.bvh")
    positions = k.joint_positions(state.scene.skeleton, state.motion().motion)
    np.testing.assert_allclose(k.joint_positions(skeleton, again), positions, atol=1e-6)


# -- up axis ------------------------------------------------------------------------


def test_a_z_up_file_turned_upright_matches_the_y_up_one(tmp_path):
    upright = opened(write_humanoid(tmp_path, "y.bvh", unit=1.0))
    turned = opened(write_humanoid(tmp_path, "z.bvh", unit=1.0, up="z"), up="z")
    lying = opened(tmp_path / "z.bvh", up="y")
    for frame in range(3):
        posture = upright.motion().motion.posture(frame)
        expected = upright.scene.display_points(posture)
        shown = turned.scene.display_points(turned.motion().motion.posture(frame))
        np.testing.assert_allclose(shown.end, expected.end, atol=1e-9)
        np.testing.assert_allclose(shown.start, expected.start, atol=1e-9)
    assert turned.floor_height() == pytest.approx(upright.floor_height())
    end = lying.scene.display_points(lying.posture()).end
    assert np.ptp(end[:, 1]) < 0.3, "with --up y the figure lies on the floor"


def test_the_up_switch_keeps_targets_and_maps_them(tmp_path):
    state = opened(write_humanoid(tmp_path, "z.bvh", up="z"), up="y")
    target = add_target(state, ARM)
    state.ik_controls.bake_range = [1, 1]
    bake_selected(state)
    skeleton, loaded = state.scene.skeleton, state.motion()
    state.scene = state.scene.with_up("z")
    assert state.scene.skeleton is skeleton and state.ik.targets == [target]
    assert state.motion().modified and state.motion().motion is loaded.motion
    assert state.motion().path == loaded.path
    point = np.array([3.0, -40.0, 150.0])  # file units, z up
    display = state.scene.to_display(point)
    np.testing.assert_allclose(display, np.array([3.0, 150.0, 40.0]) * state.scene.scale)
    np.testing.assert_allclose(state.scene.from_display(display), point)
    with pytest.raises(ValueError, match="up axis"):
        state.scene.with_up("x")


def warm_box(image: np.ndarray) -> tuple[int, int, int, int]:
    """The bounding box (left, top, width, height) of the skeleton's orange pixels."""
    pixels = image.astype(int)
    ys, xs = np.nonzero(pixels[..., 0] - pixels[..., 2] > WARMTH)
    assert len(xs) > 200, "the skeleton is visible"
    return xs.min(), ys.min(), xs.max() - xs.min(), ys.max() - ys.min()


def screenshot(tmp_path, *args) -> np.ndarray:
    from PIL import Image

    out = tmp_path / "shot.png"
    assert main(["--headless", "--screenshot", str(out), "--size", "400x300", *args]) == 0
    return np.asarray(Image.open(out).convert("RGB"))


@pytest.mark.parametrize(
    "options, up",
    [({"unit": 0.01}, "y"), ({"unit": 1.0, "scheme": "lafan"}, "y"), ({"up": "z"}, "z")],
    ids=["mixamo-centimetres", "lafan-metres", "z-up"],
)
def test_headless_screenshot_of_a_bvh_frames_the_figure(tmp_path, options, up):
    pytest.importorskip("moderngl")
    path = write_humanoid(tmp_path, "figure.bvh", **options)
    try:
        image = screenshot(tmp_path, "--up", up, "--frame", "2", str(path))
    except Exception as error:  # no EGL driver on this machine
        pytest.skip(f"no offscreen OpenGL context: {error}")
    left, top, width, height = warm_box(image)
    assert left > 10 and top > 10 and left + width < 390 and top + height < 290, "in the frame"
    assert height > 150, "the figure fills much of the image height"
    assert height > 1.8 * width, "standing upright, arms down"


def test_up_z_on_the_command_line_stands_a_z_up_file_upright(tmp_path):
    path = write_humanoid(tmp_path, "z.bvh", up="z")
    try:
        lying = screenshot(tmp_path, "--up", "y", "--frame", "2", str(path))
    except Exception as error:
        pytest.skip(f"no offscreen OpenGL context: {error}")
    _, _, width, height = warm_box(lying)
    assert width > height, "--up y: the z-up figure lies"
    _, _, width, height = warm_box(screenshot(tmp_path, "--up", "z", "--frame", "2", str(path)))
    assert height > 1.8 * width, "--up z: it stands"
    _, _, width, height = warm_box(screenshot(tmp_path, "--frame", "2", str(path)))
    assert height > 1.8 * width, "found Z up: it stands"


def test_a_bad_up_axis_is_an_error(capsys):
    with pytest.raises(SystemExit) as stopped:
        main(["--up", "x"])
    assert stopped.value.code == 2
    assert "--up" in capsys.readouterr().err


def test_joint_limits_files_open_with_a_bvh_and_keep_the_targets(tmp_path):
    import json

    from viewer.app import build_parser, initial_state

    path = tmp_path / "mixamo.bvh"
    path.write_text(humanoid_bvh(scheme="mixamo"))
    limits = tmp_path / "limits.json"
    limits.write_text(
        json.dumps({"mixamorig:LeftForeArm": {"rx": [0, 5], "ry": [0, 5], "rz": [0, 5]}})
    )
    state = initial_state([path])
    text = next(t for t in presets(state.scene.skeleton).values() if "LeftHand" in t)
    target = add_target(state, text)
    target.position = target.position + [0.0, 20.0, 0.0]
    switch_scene(state, load_files([limits], state.scene), "opened limits.json")
    assert state.ik.targets == [target], "the targets stay, on the limited skeleton"
    forearm = state.scene.skeleton.bone_index("mixamorig:LeftForeArm")
    assert np.degrees(state.scene.skeleton.limits[forearm, :, 1]).max() == pytest.approx(5.0)
    on_forearm = target.chain.dof_limits[target.chain.dof_bone == forearm]
    assert on_forearm.size and np.allclose(on_forearm, np.radians([0.0, 5.0]))
    update_ik(state)
    angles = state.shown_posture().angles[forearm]
    assert (angles <= 5.0).all() and (angles >= 0.0).all()
    args = build_parser().parse_args([str(path), "--joint-limits", str(limits)])
    limited = initial_state(args.files + args.joint_limits)
    assert limited.scene.skeleton.limits[forearm, 0, 1] == pytest.approx(np.radians(5.0))
    with pytest.raises(FormatError, match="open a skeleton"):
        load_files([limits], None)
