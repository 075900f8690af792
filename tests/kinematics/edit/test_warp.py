"""Displacement keys (motion warping): smooth, local, exact where they do not reach."""

from __future__ import annotations

import numpy as np
import pytest

from kinematics import read_amc, read_asf
from kinematics.edit.warp import (
    EASE_SLOPE,
    DisplacementKeys,
    Key,
    angle_difference,
    apply_keys,
    ease,
    key_from_posture,
    key_weights,
)


@pytest.fixture(scope="module")
def walk(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


def random_keys(skeleton, motion, rng, count, largest_falloff=40) -> DisplacementKeys:
    frames = rng.choice(motion.num_frames, size=count, replace=False)
    return DisplacementKeys(
        tuple(
            Key(
                int(f),
                rng.normal(scale=20.0, size=(skeleton.num_bones, 3)) * skeleton.dof_mask,
                rng.normal(size=3),
                int(rng.integers(0, largest_falloff)),
            )
            for f in frames
        )
    )


def reach(keys: DisplacementKeys, num_frames: int) -> np.ndarray:
    """Frames within some key's falloff (by the definition, not the code)."""
    near = np.zeros(num_frames, dtype=bool)
    for key in keys:
        near[max(key.frame - key.falloff, 0) : key.frame + key.falloff + 1] = True
    return near


@pytest.mark.parametrize("seed", range(6))
def test_frames_outside_every_falloff_are_unchanged_bit_for_bit(walk, seed):
    skeleton, motion = walk
    rng = np.random.default_rng(seed)
    motion = motion.copy()
    motion.angles[rng.random(motion.angles.shape) < 0.05] = -0.0  # signed zeros stay signed
    keys = random_keys(skeleton, motion, rng, 1 + seed)
    warped = apply_keys(motion, keys)
    far = ~reach(keys, motion.num_frames)
    assert far.any()
    for name in ("angles", "translation", "stretch"):
        assert getattr(warped, name)[far].tobytes() == getattr(motion, name)[far].tobytes()
    untouched = ~np.stack([k.angles for k in keys]).any(axis=0)
    assert warped.angles[:, untouched].tobytes() == motion.angles[:, untouched].tobytes()
    rows, _ = key_weights(keys, motion.num_frames)
    assert set(rows.tolist()) <= set(np.flatnonzero(~far).tolist())


@pytest.mark.parametrize("seed", range(6))
def test_keyed_frames_take_their_displacement_exactly(walk, seed):
    skeleton, motion = walk
    keys = random_keys(skeleton, motion, np.random.default_rng(seed), 5)
    warped = apply_keys(motion, keys)
    for key in keys:
        np.testing.assert_array_equal(
            warped.angles[key.frame], motion.angles[key.frame] + key.angles
        )
        np.testing.assert_array_equal(
            warped.translation[key.frame, 0], motion.translation[key.frame, 0] + key.root
        )


def slope_bound(keys: DisplacementKeys) -> float:
    """The most the keys can add to a frame-to-frame change: the ease curve's slope per step."""
    listed, bound = list(keys), 0.0
    for k, key in enumerate(listed):
        bound = max(bound, EASE_SLOPE * np.abs(key.angles).max() / (key.falloff + 1))
        if k + 1 < len(listed):
            after = listed[k + 1]
            if after.frame - key.frame <= key.falloff + after.falloff:
                jump = np.abs(after.angles - key.angles).max()
                bound = max(bound, EASE_SLOPE * jump / (after.frame - key.frame))
    return bound


@pytest.mark.parametrize("seed", range(8))
def test_the_largest_frame_to_frame_change_grows_by_at_most_the_ease_slope(walk, seed):
    skeleton, motion = walk
    keys = random_keys(skeleton, motion, np.random.default_rng(100 + seed), 1 + seed % 4, 60)
    warped = apply_keys(motion, keys)
    original = np.abs(np.diff(motion.angles, axis=0))
    edited = np.abs(np.diff(warped.angles, axis=0))
    assert (edited <= original + slope_bound(keys) + 1e-9).all()


def test_ease_is_c1_with_zero_slope_at_the_ends():
    u = np.linspace(0, 1, 10001)
    values = ease(u)
    assert values[0] == 0.0 and values[-1] == 1.0
    slopes = np.gradient(values, u)
    assert abs(slopes[0]) < 1e-3 and abs(slopes[-1]) < 1e-3
    assert slopes.max() == pytest.approx(EASE_SLOPE, rel=1e-6)


def test_weights_join_neighbouring_keys_and_fall_off_alone():
    shape = (2, 3)
    near = DisplacementKeys(
        (Key(10, np.ones(shape), np.zeros(3), 5), Key(18, np.ones(shape), np.zeros(3), 5))
    )
    rows, weights = key_weights(near, 40)
    assert rows.tolist() == list(range(5, 24))
    np.testing.assert_allclose(weights.sum(axis=1)[5:14], 1.0)  # frames 10..18: a partition
    apart = DisplacementKeys(
        (Key(10, np.ones(shape), np.zeros(3), 3), Key(30, np.ones(shape), np.zeros(3), 3))
    )
    rows, weights = key_weights(apart, 40)
    assert rows.tolist() == [*range(7, 14), *range(27, 34)]
    assert weights[rows.tolist().index(13), 0] == ease(1 - 3 / 4)
    single = DisplacementKeys((Key(0, np.ones(shape), np.zeros(3), 0),))
    assert key_weights(single, 5)[0].tolist() == [0]


def test_angles_take_the_shortest_way_round(walk):
    skeleton, motion = walk
    assert angle_difference(-179.0, 179.0, True) == pytest.approx(2.0)
    assert angle_difference(179.0, -179.0, True) == pytest.approx(-2.0)
    assert angle_difference(np.pi - 0.1, -np.pi + 0.1, False) == pytest.approx(-0.2)
    posture = motion.posture(30)
    posture.angles[0, 1] = motion.angles[30, 0, 1] + 358.0  # the same direction, turned once more
    posture.angles[2, 0] += 10.0
    key = key_from_posture(motion, 30, posture, 10)
    assert key.angles[0, 1] == pytest.approx(-2.0) and key.angles[2, 0] == pytest.approx(10.0)
    warped = apply_keys(motion, DisplacementKeys((key,)))
    assert (
        np.abs(np.diff(warped.angles[:, 0, 1])).max()
        < np.abs(np.diff(motion.angles[:, 0, 1])).max() + 1.0
    )
    radians = posture.copy()
    radians.angles, radians.degrees = np.radians(posture.angles), False
    np.testing.assert_allclose(
        key_from_posture(motion, 30, radians, 10).angles, key.angles, atol=1e-9
    )


def test_key_sets_add_replace_move_and_remove():
    shape = (2, 3)
    a, b = Key(5, np.ones(shape), np.zeros(3), 2), Key(9, np.zeros(shape), np.ones(3), 4)
    keys = DisplacementKeys((b, a))
    assert keys.frames == (5, 9) and keys.at(9) == b and keys.at(7) is None
    replaced = keys.with_key(Key(5, 2 * np.ones(shape), np.zeros(3), 2))
    assert len(replaced) == 2 and replaced.at(5).angles[0, 0] == 2.0 and keys.at(5) == a
    moved = keys.moved(9, 20)
    assert moved.frames == (5, 20) and moved.at(20).root.tolist() == [1.0, 1.0, 1.0]
    assert keys.without(5).frames == (9,)
    with pytest.raises(KeyError):
        keys.without(6)
    with pytest.raises(ValueError, match="same frame"):
        DisplacementKeys((a, a))
    with pytest.raises(ValueError, match="falloff"):
        Key(1, np.ones(shape), np.zeros(3), -1)
    with pytest.raises(ValueError, match="non-finite"):
        Key(1, np.full(shape, np.nan), np.zeros(3), 1)
    with pytest.raises(ValueError):
        a.angles[0, 0] = 3.0  # keys are immutable


def test_apply_keys_refuses_keys_that_do_not_fit(walk):
    skeleton, motion = walk
    beyond = Key(motion.num_frames, np.zeros((skeleton.num_bones, 3)), np.zeros(3), 1)
    with pytest.raises(ValueError, match="does not fit"):
        apply_keys(motion, DisplacementKeys((beyond,)))
    other = Key(0, np.zeros((3, 3)), np.zeros(3), 1)
    with pytest.raises(ValueError, match="does not fit"):
        apply_keys(motion, DisplacementKeys((other,)))
    unchanged = apply_keys(motion, DisplacementKeys())
    assert unchanged is not motion and unchanged.angles.tobytes() == motion.angles.tobytes()
