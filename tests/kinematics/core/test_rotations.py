"""Property tests of the rotation helpers."""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from kinematics.core.rotations import (
    axis_rotation,
    euler_to_matrix,
    matrices_to_quaternions,
    matrix_to_euler,
    matrix_to_quaternion,
    order_from_letters,
    quaternions_to_matrices,
    rotation_between,
    rotation_power,
)

ORDERS = list(itertools.permutations(range(3)))
angles = st.floats(-10.0, 10.0, allow_nan=False)
triples = arrays(np.float64, (3,), elements=angles)


@given(axis=st.integers(0, 2), angle=angles)
def test_axis_rotation_is_a_proper_rotation_fixing_its_axis(axis, angle):
    rotation = axis_rotation(axis, angle)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    unit = np.eye(3)[axis]
    np.testing.assert_allclose(rotation @ unit, unit, atol=1e-12)


@given(axis=st.integers(0, 2), angle=angles)
def test_axis_rotation_turns_the_next_axis_towards_the_one_after(axis, angle):
    # Right-handed: Rz(a) e_x = (cos a, sin a, 0), and cyclically.
    rotation = axis_rotation(axis, angle)
    following, after = np.eye(3)[(axis + 1) % 3], np.eye(3)[(axis + 2) % 3]
    expected = np.cos(angle) * following + np.sin(angle) * after
    np.testing.assert_allclose(rotation @ following, expected, atol=1e-12)


@given(values=triples, order=st.sampled_from(ORDERS))
def test_euler_applies_first_listed_axis_first(values, order):
    expected = np.eye(3)
    for axis in order:
        expected = axis_rotation(axis, values[axis]) @ expected
    np.testing.assert_allclose(euler_to_matrix(values[None], order)[0], expected, atol=1e-12)


@given(values=triples, order=st.sampled_from(ORDERS))
def test_matrix_to_euler_recovers_the_rotation(values, order):
    rotation = euler_to_matrix(values[None], order)[0]
    recovered = matrix_to_euler(rotation, order)
    np.testing.assert_allclose(euler_to_matrix(recovered[None], order)[0], rotation, atol=1e-9)
    assert abs(recovered[order[1]]) <= np.pi / 2 + 1e-12


@pytest.mark.parametrize("order", ORDERS)
def test_matrix_to_euler_in_gimbal_lock(order):
    values = np.zeros(3)
    values[order[0]], values[order[1]], values[order[2]] = 0.3, np.pi / 2, -0.2
    rotation = euler_to_matrix(values[None], order)[0]
    recovered = matrix_to_euler(rotation, order)
    np.testing.assert_allclose(euler_to_matrix(recovered[None], order)[0], rotation, atol=1e-7)


@given(batch=arrays(np.float64, (4, 5, 3), elements=angles))
def test_euler_batches_with_one_order_per_item(batch):
    order = np.array(ORDERS[:5])
    result = euler_to_matrix(batch, order)
    for f, b in itertools.product(range(4), range(5)):
        np.testing.assert_allclose(result[f, b], euler_to_matrix(batch[f, b][None], order[b])[0])


def test_order_from_letters():
    assert order_from_letters("XYZ") == (0, 1, 2)
    assert order_from_letters("zyx") == (2, 1, 0)
    for bad in ("XXY", "XY", "ABC", "XYZW"):
        with pytest.raises(ValueError, match="permutation"):
            order_from_letters(bad)


@pytest.mark.parametrize("seed", range(3))
def test_rotation_between_turns_one_direction_onto_the_other_by_the_least(seed):
    rng = np.random.default_rng(seed)
    start, end = rng.normal(size=(200, 3)), rng.normal(size=(200, 3))
    end[:5] = -3.0 * start[:5]  # opposite: a half turn about an axis across
    end[5:10] = 2.0 * start[5:10]  # the same way: no turn
    rotation = rotation_between(start, end)
    unit = end / np.linalg.norm(end, axis=1, keepdims=True)
    turned = np.einsum("fij,fj->fi", rotation, start / np.linalg.norm(start, axis=1)[:, None])
    assert np.allclose(turned, unit, atol=1e-9)
    assert np.allclose(rotation @ np.swapaxes(rotation, 1, 2), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(rotation), 1.0)
    assert np.allclose(rotation[5:10], np.eye(3), atol=1e-12)
    cosine = (
        np.sum(start * end, axis=1) / np.linalg.norm(start, axis=1) / np.linalg.norm(end, axis=1)
    )
    angle = np.arccos(np.clip((np.trace(rotation, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert np.allclose(angle, np.arccos(np.clip(cosine, -1, 1)), atol=1e-6), "the least turn"
    assert np.array_equal(rotation_between(np.zeros(3), end[0]), np.eye(3))


def test_rotation_power_takes_a_share_of_the_angle_about_the_same_axis():
    rng = np.random.default_rng(4)
    rotation = euler_to_matrix(rng.uniform(-3, 3, size=(100, 1, 3)), (0, 1, 2))[:, 0]
    half = rotation_power(rotation, 0.5)
    assert np.allclose(half @ half, rotation, atol=1e-12)
    third = rotation_power(rotation, 1 / 3)
    assert np.allclose(third @ third @ third, rotation, atol=1e-12)
    assert np.allclose(rotation_power(rotation, 0.0), np.eye(3))
    assert np.allclose(rotation_power(rotation, 1.0), rotation, atol=1e-12)
    quaternions = matrices_to_quaternions(rotation)
    assert np.allclose(quaternions_to_matrices(quaternions), rotation, atol=1e-12)
    assert all(
        np.allclose(quaternions[i], matrix_to_quaternion(rotation[i]), atol=1e-12)
        for i in range(10)
    )
