"""Checks of the arguments of the IK functions, each raising ``ValueError`` that names the argument.

In the style of pytransform3d's ``check_*`` helpers: each takes the user's
value, returns it in the form the computation wants, and says in the message
what was expected and what was given.
"""

from __future__ import annotations

import math

import numpy as np

from .chain import Chain
from .motion import Posture
from .skeleton import Skeleton


def check_choice(name: str, value, choices):
    """``value`` when it is one of ``choices`` (strings); ``ValueError`` listing them otherwise."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
    return value


def check_positive(name: str, value) -> float:
    """``value`` as a float; ``ValueError`` unless it is a finite real number > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number > 0; got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0; got {value!r}")
    return float(value)


def check_count(name: str, value, least: int, most: int | None = None) -> int:
    """``value`` as an int; ``ValueError`` unless it is an integer in ``[least, most]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    if value < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    if most is not None and value > most:
        raise ValueError(f"{name} must be an integer <= {most}; got {value!r}")
    return int(value)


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
        if chain.bone_names is not skeleton.bone_names and chain.bone_names != skeleton.bone_names:
            raise ValueError(f"chain {chain} belongs to another skeleton")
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


def check_posture(skeleton: Skeleton, posture: Posture) -> None:
    """``ValueError`` unless ``posture`` has the skeleton's shape and finite values."""
    count = skeleton.num_bones
    if not isinstance(posture, Posture):
        raise ValueError(f"posture must be a Posture; got {type(posture).__name__}")
    if posture.angles.shape != (count, 3) or posture.translation.shape != (count, 3):
        raise ValueError(f"posture arrays must have shape ({count}, 3) for this skeleton")
    if not (np.isfinite(posture.angles).all() and np.isfinite(posture.translation).all()):
        raise ValueError("posture holds non-finite values")
