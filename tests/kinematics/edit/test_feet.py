"""Foot contacts on a synthetic walk with known contacts, and locking the feet on them."""

from __future__ import annotations

import numpy as np
import pytest

from kinematics import (
    Chain,
    IKOptions,
    Motion,
    Posture,
    forward_kinematics,
    read_amc,
    read_asf,
    read_bvh,
)
from kinematics.edit.contacts import (
    contact_intervals,
    default_feet,
    detect_contacts,
    point_paths,
    runs,
)
from kinematics.edit.feet import foot_skate, leg_base, lock_feet, plan_locks

STEPPER_ASF = """\
:version 1.10
:name stepper
:units
  mass 1.0
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 1 0
  orientation 0 0 0
:bonedata
"""
LEG = """\
  begin
    id {id}
    name {side}hip
    direction 0 -1 0
    length 0
    axis 0 0 0 XYZ
    dof tx ty tz
  end
  begin
    id {next}
    name {side}foot
    direction 0 -1 0
    length 1
    axis 0 0 0 XYZ
  end
"""
HIERARCHY = ":hierarchy\n  begin\n    root lhip rhip\n    lhip lfoot\n    rhip rfoot\n  end\n"
RATE = 120.0
STEP = 60  # frames per step; each foot stands for STANCE frames, then swings
STANCE = 36


def stepper(tmp_path, up="y"):
    """A two-footed skeleton whose foot ends are set directly, walking with known contacts."""
    text = STEPPER_ASF + LEG.format(id=1, next=2, side="l") + LEG.format(id=3, next=4, side="r")
    if up == "z":
        text = text.replace("position 0 1 0", "position 0 0 1").replace("0 -1 0", "0 0 -1")
    path = tmp_path / "stepper.asf"
    path.write_text(text + HIERARCHY)
    skeleton = read_asf(path)
    frames = 4 * STEP
    rest = Posture.rest(skeleton)
    translation = np.repeat(rest.translation[None], frames, axis=0)
    known = {}
    rng = np.random.default_rng(0)
    for side, phase in (("l", 0), ("r", STEP // 2)):
        hip = skeleton.bone_index(f"{side}hip")
        position = np.zeros((frames, 3))
        x, stances = 0.0, []
        for t in range(frames):
            u = (t + phase) % STEP
            if u < STANCE:
                if u == 0 or t == 0:
                    stances.append([t, t])
                else:
                    stances[-1][1] = t
                position[t] = (x, 0.001 * rng.random(), 0.2 if side == "l" else -0.2)
            else:
                s = (u - STANCE) / (STEP - STANCE)
                position[t] = (x + s, 0.3 * np.sin(np.pi * s), 0.2 if side == "l" else -0.2)
                if u == STEP - 1:
                    x += 1.0
        translation[:, hip] = position if up == "y" else position[:, [0, 2, 1]]
        known[f"{side}foot"] = stances
    motion = Motion(
        np.zeros((frames, skeleton.num_bones, 3)),
        translation,
        np.zeros((frames, skeleton.num_bones)),
        frame_rate=RATE,
        skeleton=skeleton,
    )
    return skeleton, motion, known


@pytest.mark.parametrize("up", ["y", "z"])
def test_contacts_of_a_synthetic_walk_are_the_stances(tmp_path, up):
    skeleton, motion, known = stepper(tmp_path, up)
    paths = point_paths(skeleton, motion, ["lfoot", "rfoot"])
    axis = {"y": 1, "z": 2}[up]
    assert paths[:, :, axis].min() >= 0.0 and paths[:, :, axis].max() > 0.25
    contacts = detect_contacts(skeleton, motion, [["lfoot"], ["rfoot"]], ground=0.0, up=up)
    for bone, stances in known.items():
        found = contacts.intervals[bone].tolist()
        assert len(found) == len(stances), (bone, found, stances)
        for (first, last), (start, end) in zip(found, stances, strict=True):
            assert abs(first - start) <= 2 and abs(last - end) <= 2, (bone, found, stances)
        assert contacts.mask(bone).sum() == sum(b - a + 1 for a, b in found)


def test_the_ground_and_thresholds_default_from_the_motion_and_skeleton(tmp_path):
    skeleton, motion, _ = stepper(tmp_path)
    contacts = detect_contacts(skeleton, motion, feet=[["lfoot"], ["rfoot"]])
    settings = contacts.settings
    assert 0.0 <= settings.ground < 0.002
    assert settings.height == pytest.approx(0.05 * 1.0) and settings.speed == pytest.approx(0.25)
    assert settings.min_frames == 6
    faster = detect_contacts(skeleton, motion, feet=[["lfoot"]], speed=1000.0, height=10.0)
    assert faster.intervals["lfoot"].tolist() == [[0, motion.num_frames - 1]]


def test_hysteresis_and_minimum_duration_stop_flicker():
    begins = np.zeros(40, dtype=bool)
    lasts = np.zeros(40, dtype=bool)
    lasts[2:20] = True
    begins[5:8] = True  # enters at 5, stays while loose: to 19
    lasts[21:30] = True
    begins[21] = True  # a gap of one frame at 20: closed
    lasts[36:38] = True
    begins[36] = True  # two frames: too short
    lasts[30] = True  # loose but never strict: no contact of its own, none extended
    assert contact_intervals(begins, lasts, 4).tolist() == [[5, 30]]
    assert contact_intervals(begins, lasts, 1).tolist() == [[5, 19], [21, 30], [36, 37]]
    assert contact_intervals(np.zeros(5, bool), np.ones(5, bool), 1).shape == (0, 2)


def leg_bvh(side: str, x: float) -> str:
    joints = ["UpLeg", "Leg", "Foot", "ToeBase"]
    offsets = [f"{x} 0 0", "0 -4 0", "0 -4 0", "0 -1 1"]
    text = ""
    for joint, offset in zip(joints, offsets, strict=True):
        text += (
            f"JOINT mixamorig:{side}{joint}\n{{\nOFFSET {offset}\n"
            "CHANNELS 3 Zrotation Xrotation Yrotation\n"
        )
    return text + "End Site\n{\nOFFSET 0 0 1\n}\n" + "}\n" * len(joints)


def test_feet_are_found_by_name_in_asf_and_bvh_skeletons(assets, tmp_path):
    skeleton = read_asf(assets / "skeleton.asf")
    assert default_feet(skeleton) == [("lfoot", "ltoes"), ("rfoot", "rtoes")]
    assert leg_base(skeleton, "ltoes") == "lfemur"
    bvh = tmp_path / "mixamo.bvh"
    bvh.write_text(
        "HIERARCHY\nROOT mixamorig:Hips\n{\nOFFSET 0 9 0\n"
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        + leg_bvh("Left", 1)
        + leg_bvh("Right", -1)
        + "}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n"
        + (" ".join(["0"] * 30) + "\n") * 2
    )
    skeleton, motion = read_bvh(bvh)
    feet = default_feet(skeleton)
    assert feet == [
        ("mixamorig:LeftFoot", "mixamorig:LeftToeBase"),
        ("mixamorig:RightFoot", "mixamorig:RightToeBase"),
    ]
    assert leg_base(skeleton, "mixamorig:LeftToeBase") == "mixamorig:LeftUpLeg"
    assert set(detect_contacts(skeleton, motion).intervals) == {b for foot in feet for b in foot}
    with pytest.raises(ValueError, match="root"):
        leg_base(skeleton, skeleton.bone_names[0])


def test_bad_contact_arguments_are_refused(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    motion = read_amc(assets / "walk.amc", skeleton)
    with pytest.raises(ValueError, match="unknown foot bone"):
        detect_contacts(skeleton, motion, feet=[["nose"]])
    with pytest.raises(ValueError, match="height"):
        detect_contacts(skeleton, motion, height=0.0)
    with pytest.raises(ValueError, match="speed"):
        detect_contacts(skeleton, motion, speed=float("nan"))
    with pytest.raises(ValueError, match="min_frames"):
        detect_contacts(skeleton, motion, min_frames=0)


@pytest.fixture(scope="module")
def locked(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    motion = read_amc(assets / "walk.amc", skeleton)
    contacts = detect_contacts(skeleton, motion)
    locks = plan_locks(skeleton, motion, contacts)
    return skeleton, motion, locks, lock_feet(skeleton, motion, locks, blend=6)


def test_pinned_points_stay_within_epsilon_of_their_pin(locked):
    skeleton, motion, locks, result = locked
    assert locks and all(len(frames) == 0 for frames in result.unreached.values())
    ends = forward_kinematics(skeleton, result.motion).end
    epsilon = IKOptions().epsilon
    for lock in locks:
        points = ends[lock.first : lock.last + 1, skeleton.bone_index(lock.bone)]
        assert (np.linalg.norm(points - lock.pin, axis=1) < epsilon).all(), lock
        assert lock.pin[1] >= -1e-9  # never below the ground of this walk (0)
    assert result.skate_after["all"] < 0.05 * result.skate_before["all"]
    assert foot_skate(skeleton, result.motion, locks) == result.skate_after


def test_only_the_legs_change_and_only_near_contacts(locked):
    skeleton, motion, locks, result = locked
    legs = np.zeros(skeleton.num_bones, dtype=bool)
    for base in ("lhipjoint", "rhipjoint"):
        below = skeleton.ancestry[:, skeleton.bone_index(base)] > 0
        legs |= below
    assert result.motion.angles[:, ~legs].tobytes() == motion.angles[:, ~legs].tobytes()
    assert result.motion.translation.tobytes() == motion.translation.tobytes()
    near = np.zeros(motion.num_frames, dtype=bool)
    for lock in locks:
        near[max(lock.first - 6, 0) : lock.last + 7] = True
    assert result.motion.angles[~near].tobytes() == motion.angles[~near].tobytes()
    assert not np.array_equal(result.motion.angles[near], motion.angles[near])
    steps = np.abs(np.diff(result.motion.angles, axis=0)).max()
    assert steps < np.abs(np.diff(motion.angles, axis=0)).max() + 10.0  # eased, no pop


def test_an_unreachable_pin_is_reported_per_frame(locked):
    skeleton, motion, locks, _ = locked
    lock = locks[0]
    far = type(lock)(lock.bone, lock.first, lock.last, lock.pin + [0.0, 50.0, 0.0])
    result = lock_feet(skeleton, motion, [far], blend=2)
    assert result.unreached[lock.bone].tolist() == list(range(lock.first, lock.last + 1))
    with pytest.raises(ValueError, match="overlap"):
        lock_feet(skeleton, motion, [lock, lock])
    with pytest.raises(ValueError, match="inside"):
        lock_feet(skeleton, motion, [type(lock)(lock.bone, 0, motion.num_frames, lock.pin)])


def largest_leg_steps(skeleton, motion, result, bone, edge, reach):
    """The largest per-frame change of the leg dofs of ``bone`` within ``reach`` frames of
    frame ``edge``, in the result and in the input (the motion's unit)."""
    chain = Chain(skeleton, result.legs[bone], bone)
    rows = slice(max(edge - reach - 1, 0), min(edge + reach + 1, motion.num_frames))

    def steps(angles):
        return np.abs(np.diff(angles[rows][:, chain.dof_bone, chain.dof_axis], axis=0)).max()

    return steps(result.motion.angles), steps(motion.angles)


def test_legs_ease_into_and_out_of_frames_whose_pin_is_out_of_reach(mocap):
    # On 01_01 the right toes' second contact pins them where the leg cannot also keep the
    # ball of the foot on its pin: its frames 2111-2206 are out of reach (the leg jumped
    # 17.5 degrees in one frame into them, where the input moves 1.4 degrees at most).
    skeleton = read_asf(mocap / "01.asf")
    motion = read_amc(mocap / "01_01.amc", skeleton)
    locks = plan_locks(skeleton, motion, detect_contacts(skeleton, motion))
    blend = 12
    result = lock_feet(skeleton, motion, locks, blend=blend)
    pinned = {bone: np.zeros(motion.num_frames, dtype=bool) for bone in result.unreached}
    for lock in locks:
        pinned[lock.bone][lock.first : lock.last + 1] = True
    edges = []
    for bone, frames in result.unreached.items():
        missed = np.zeros(motion.num_frames, dtype=bool)
        missed[frames] = True
        for start, end in runs(missed).tolist():
            # Edges inside a contact, between frames that reach the pin and frames that miss it.
            inside = [edge for edge in (start, end + 1) if pinned[bone][edge - 1 : edge + 1].all()]
            edges += [(bone, edge) for edge in inside]
    assert edges, "01_01 has pinned frames out of reach inside a contact"
    for bone, edge in edges:
        locked_step, input_step = largest_leg_steps(skeleton, motion, result, bone, edge, blend)
        assert locked_step <= 2.0 * input_step, (bone, edge, locked_step, input_step)
