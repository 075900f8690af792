"""Helpers shared by the IK tests: chains to test, random postures, finite differences."""

from __future__ import annotations

import numpy as np

from kinematics import Posture, forward_kinematics
from kinematics.ik.chain import Chain
from kinematics.ik.options import SOLVER_NAMES as SOLVERS

__all__ = ["SOLVERS"]

SYNTHETIC_CHAINS = [
    ("spine", "hand"),
    ("arm", "forearm"),
    ("joint", "stub"),
    ("root", "hand"),
    ("leg", "shin"),
    ("hand", "hand"),
]
SAMPLE_CHAINS = [
    ("lowerback", "rfingers"),
    ("lclavicle", "lhand"),
    ("rfemur", "rfoot"),
    ("lhumerus", "lwrist"),
]


def effector_end(skeleton, posture, chain) -> np.ndarray:
    return forward_kinematics(skeleton, posture).end[chain.effector_index]


def random_posture(skeleton, posture, chain, rng, spread=30.0) -> Posture:
    """The posture with the chain's dofs turned by up to ``spread`` degrees, within limits."""
    moved = posture.copy()
    lower = np.degrees(skeleton.limits[chain.dof_bone, chain.dof_axis, 0])
    upper = np.degrees(skeleton.limits[chain.dof_bone, chain.dof_axis, 1])
    values = moved.angles[chain.dof_bone, chain.dof_axis] + rng.uniform(
        -spread, spread, chain.num_dofs
    )
    moved.angles[chain.dof_bone, chain.dof_axis] = np.clip(values, lower, upper)
    return moved


def finite_difference_jacobian(skeleton, posture, chain, h=1e-6) -> np.ndarray:
    columns = []
    for bone, axis in zip(chain.dof_bone, chain.dof_axis, strict=True):
        plus, minus = posture.copy(), posture.copy()
        plus.angles[bone, axis] += np.degrees(h)
        minus.angles[bone, axis] -= np.degrees(h)
        columns.append(
            (effector_end(skeleton, plus, chain) - effector_end(skeleton, minus, chain)) / (2 * h)
        )
    return np.array(columns).T.reshape(3, -1)


def assert_within_limits(skeleton, posture, chain) -> None:
    angles = posture.radians()[chain.dof_bone, chain.dof_axis]
    limits = skeleton.limits[chain.dof_bone, chain.dof_axis]
    assert np.all(angles >= limits[:, 0] - 1e-12) and np.all(angles <= limits[:, 1] + 1e-12)


def straight_posture(skeleton) -> Posture:
    """All dofs zero: the synthetic arm lies along one line."""
    return Posture.rest(skeleton)


def correctness_targets(skeleton, posture, per_chain=25, random_seed=2024):
    """(chain, target) pairs, ``per_chain`` for each of SAMPLE_CHAINS, reachable within limits."""
    rng = np.random.default_rng(random_seed)
    for base, effector in SAMPLE_CHAINS:
        chain = Chain(skeleton, base, effector)
        for _ in range(per_chain):
            yield (
                chain,
                effector_end(skeleton, random_posture(skeleton, posture, chain, rng), chain),
            )


def limits_as_written(skeleton, posture, chain) -> np.ndarray:
    """Limits of the chain's dofs, shape (D, 2), in the posture's unit: the ASF's numbers when
    the units agree (so 90 degrees is 90.0, not a radian limit converted back)."""
    if posture.degrees != skeleton.degrees:
        limits = skeleton.limits[chain.dof_bone, chain.dof_axis]
        return np.degrees(limits) if posture.degrees else limits
    rows = []
    for bone, axis in zip(chain.dof_bone, chain.dof_axis, strict=True):
        written = skeleton.dof_limits[bone]
        rows.append(
            written[skeleton.dofs[bone].index("r" + "xyz"[axis])] if written else (-np.inf, np.inf)
        )
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


def assert_within_limits_exactly(skeleton, posture, chain) -> None:
    """No dof of the chain lies outside its limit in the posture's own unit, by any amount."""
    limits = limits_as_written(skeleton, posture, chain)
    angles = posture.angles[chain.dof_bone, chain.dof_axis]
    outside = (angles < limits[:, 0]) | (angles > limits[:, 1])
    assert not outside.any(), [
        (name, angle, tuple(limit))
        for name, angle, limit, out in zip(chain.dof_names, angles, limits, outside, strict=True)
        if out
    ]
