"""Checks of the chains and targets given to the IK functions, each raising ``ValueError``
that names the argument.

As :mod:`kinematics.core.validation` checks postures, motions and numbers:
each takes the user's value, returns it in the form the computation wants,
and says in the message what was expected and what was given.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.skeleton import Skeleton
from ..core.validation import DofArrays, skeleton_size
from .chain import Chain

TARGET_RANGE = 1e6
"""How many times the skeleton's size a target may lie from the root (see check_target_range)."""


def check_chain(skeleton: Skeleton, chain: Chain) -> Chain:
    """``chain`` when it was made for ``skeleton``; ``ValueError`` otherwise.

    A chain's bone indices are only valid in its own skeleton's arrays.
    """
    if chain.bone_names is not skeleton.bone_names and chain.bone_names != skeleton.bone_names:
        raise ValueError(f"chain {chain} belongs to another skeleton")
    return chain


def check_targets(skeleton: Skeleton, targets) -> tuple[list[Chain], np.ndarray]:
    """The chains and target points, shape (T, 3), of ``[(chain, xyz), ...]``."""
    try:
        pairs = list(targets)
    except TypeError:
        raise ValueError("targets must be a sequence of (chain, xyz) pairs") from None
    if not pairs:
        raise ValueError("targets must hold at least one (chain, xyz) pair")
    chains = []
    points = np.empty((len(pairs), 3))
    for i, pair in enumerate(pairs):
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2 and isinstance(pair[0], Chain)):
            raise ValueError(f"target {i} must be a (chain, xyz) pair; got {pair!r}")
        chain, point = pair
        check_chain(skeleton, chain)
        try:
            point = np.asarray(point, dtype=np.float64)
        except (TypeError, ValueError):
            point = np.empty(0)
        if point.shape != (3,) or not np.isfinite(point).all():
            raise ValueError(
                f"target {i} for chain {chain} must be 3 finite numbers; got {pair[1]!r}"
            )
        chains.append(chain)
        points[i] = point
    return chains, points


def check_target_range(
    skeleton: Skeleton, values: DofArrays, chains: list[Chain], points: np.ndarray
) -> None:
    """``ValueError`` for a target farther from the root than :data:`TARGET_RANGE` sizes.

    The bound is ``TARGET_RANGE`` times
    :func:`kinematics.core.validation.skeleton_size` (at least one file
    length unit), measured from the posture's root position: no pose
    comes nearer such a target than it is already, and the distances to it
    could overflow.
    """
    size = max(skeleton_size(skeleton, values), 1.0)
    root = values.translation[0].tolist()
    for i, point in enumerate(points.tolist()):
        distance = math.hypot(*(p - r for p, r in zip(point, root, strict=True)))
        if not distance <= TARGET_RANGE * size:
            raise ValueError(
                f"target {i} for chain {chains[i]} is {distance:.3g} from the root, farther "
                f"than {TARGET_RANGE:g} times the skeleton's size ({size:.3g} file length units)"
            )
