"""IK targets with a position and, optionally, an orientation, and their orientation error.

A :class:`Target` asks the effector bone of a chain to put its end at
``position`` and, when ``rotation`` is given, to take the global rotation
``rotation`` (``G_b``, :attr:`kinematics.Pose.rotation`: the matrix that maps
the rest pose's global directions to the posed ones, so the identity is the
bone's rest orientation). The rotation may be written as a 3x3 matrix or as
a unit quaternion ``(w, x, y, z)``, scalar first.

What part of the rotation is kept (``keep``):

- ``"rotation"`` (the default): the whole rotation;
- ``"direction"``: only the bone's direction ``G_b · direction_b`` (its
  twist about itself is free);
- ``"twist"``: only the twist of the bone about its own direction (where it
  points is free).

The orientation error is a rotation vector (radians, world axes) that would
turn the effector onto the target, :func:`orientation_error`; its norm is the
angle reported in degrees by :class:`kinematics.IKResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ..core.fk import forward_kinematics
from ..core.motion import Posture
from ..core.rotation_kernel import exp_map, log_map, multiply, multiply_transposed, swing, transform
from ..core.rotations import quaternion_to_matrix
from ..core.skeleton import Skeleton
from ..core.validation import check_positive
from .chain import Chain
from .checks import check_targets
from .codes import FREE, KEEP_DIRECTION, KEEP_ROTATION

KEEP_MODES = {
    "rotation": "the whole rotation",
    "direction": "only the bone's direction (its twist is free)",
    "twist": "only the twist about the bone's direction (where it points is free)",
}
"""What part of a target's rotation is kept, by name."""


ROTATION_TOLERANCE = 1e-6
"""How far from orthonormal (largest entry of ``R^T R - I``) a rotation matrix may be."""


@dataclass(frozen=True, eq=False)
class Target:
    """Where a chain's effector should go, and optionally how it should be turned.

    Parameters
    ----------
    position : array_like, shape (3,)
        World point the effector bone's end should reach, file length units.
    rotation : array_like, shape (3, 3) or (4,), optional
        The effector bone's global rotation ``G_b`` to reach: a rotation
        matrix (orthonormal to 1e-6, determinant +1; it is made exactly
        orthonormal) or a quaternion ``(w, x, y, z)`` (any non-zero length;
        it is normalised). ``None``: the orientation is free.
    weight : float
        The target's weight against the other targets of a solve, > 0: it
        multiplies the target's rows of the stacked Jacobian (position and
        orientation) and its error.
    rotation_weight : float, optional
        File length units per radian of orientation error, > 0: one radian
        weighs like a displacement of this length. By default the length of
        the target's chain (the sum of its bones' lengths; 1 when that is 0).
    keep : {"rotation", "direction", "twist"}
        What part of ``rotation`` is kept (:data:`KEEP_MODES`).
    priority : int
        Level of strict priority, >= 0, 0 first: the targets of one
        priority form a level, weighted within it by ``weight``; each later
        level is solved in the null space of the levels before it, so it
        never moves their effectors (see :mod:`kinematics.ik.priority`).

    Attributes
    ----------
    position : ndarray, shape (3,)
    rotation : ndarray, shape (3, 3) or None
        Always a matrix once made.
    weight : float
    rotation_weight : float or None
    keep : str
    priority : int

    Raises
    ------
    ValueError
        Naming the parameter that is not of the form above.
    """

    position: np.ndarray
    rotation: np.ndarray | None = None
    weight: float = 1.0
    rotation_weight: float | None = None
    keep: str = "rotation"
    priority: int = 0

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "position", _finite_point("position", self.position))
        if self.rotation is not None:
            set_field(self, "rotation", rotation_matrix(self.rotation))
        set_field(self, "weight", check_positive("weight", self.weight))
        if self.rotation_weight is not None:
            set_field(
                self, "rotation_weight", check_positive("rotation_weight", self.rotation_weight)
            )
        if not isinstance(self.keep, str) or self.keep not in KEEP_MODES:
            raise ValueError(f"keep must be one of {', '.join(KEEP_MODES)}; got {self.keep!r}")
        set_field(self, "priority", check_priority(self.priority))

    @property
    def oriented(self) -> bool:
        """Whether the target has a rotation."""
        return self.rotation is not None


def rotation_matrix(rotation) -> np.ndarray:
    """A rotation matrix, shape (3, 3), from a matrix or a quaternion ``(w, x, y, z)``.

    A matrix must be orthonormal within :data:`ROTATION_TOLERANCE` with
    determinant +1; it is returned made exactly orthonormal (the nearest
    rotation, by SVD). A quaternion must be finite and non-zero; it is
    normalised.

    Raises
    ------
    ValueError
        For anything else, saying what was expected.
    """
    try:
        array = np.asarray(rotation, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.empty(0)
    if array.shape == (4,) and np.isfinite(array).all():
        norm = float(np.linalg.norm(array))
        if not norm > 0.0:
            raise ValueError("rotation: a quaternion (w, x, y, z) must not be zero")
        return quaternion_to_matrix(array / norm)
    if array.shape != (3, 3) or not np.isfinite(array).all():
        raise ValueError(
            "rotation must be a 3x3 rotation matrix or a quaternion (w, x, y, z) of finite "
            f"numbers; got {rotation!r}"
        )
    off = float(np.abs(array.T @ array - np.eye(3)).max())
    if off > ROTATION_TOLERANCE or np.linalg.det(array) < 0.0:
        raise ValueError(
            "rotation must be a rotation matrix (orthonormal, determinant +1); "
            f"R^T R - I is off by {off:.3g}, det {np.linalg.det(array):.6g}"
        )
    u, _, vt = np.linalg.svd(array)
    return u @ vt


@numba.njit(cache=True)
def orientation_error(keep, target_rotation, effector_rotation, direction, scratch, out) -> float:
    """The orientation error of one effector: rotation vector ``out`` (3,), world, radians.

    Parameters
    ----------
    keep : int
        :data:`kinematics.ik.codes.KEEP_CODES` code.
    target_rotation, effector_rotation : ndarray, shape (3, 3)
        The target's and the effector bone's global rotations G.
    direction : ndarray, shape (3,)
        The bone's unit direction at rest (global), ``skeleton.direction``.
    scratch : ndarray, shape (3, 3)
        Work space.
    out : ndarray, shape (3,)
        Output, the turn that brings the effector onto the target: for
        ``"rotation"`` ``log(target_rotation · effector_rotation^T)``; for ``"direction"`` the
        shortest turn of the bone's direction ``u = effector_rotation · direction``
        onto ``target_rotation · direction``; for ``"twist"`` ``tau u``, tau the angle
        about ``u`` between ``effector_rotation`` and the target once the target's
        direction is turned onto ``u`` by the shortest turn.

    Returns
    -------
    angle : float
        ``|out|``, radians, in ``[0, pi]``.
    """
    if keep == KEEP_ROTATION:
        multiply_transposed(target_rotation, effector_rotation, scratch)
        return log_map(scratch, out)
    now = transform(effector_rotation, direction)
    wanted = transform(target_rotation, direction)
    if keep == KEEP_DIRECTION:
        return swing(now, wanted, out)
    # twist: S turns wanted onto now, and S · target_rotation = exp(tau [u]x) · effector_rotation
    swing(wanted, now, out)
    turned = exp_map(out)
    multiply(turned, target_rotation, scratch)
    relative = np.empty((3, 3))
    multiply_transposed(scratch, effector_rotation, relative)
    log_map(relative, out)
    tau = out[0] * now[0] + out[1] * now[1] + out[2] * now[2]
    for i in range(3):
        out[i] = tau * now[i]
    return abs(tau)


def orientation_angles(keeps, target_rotations, effector_rotations, directions) -> np.ndarray:
    """Orientation errors, degrees, shape (T,), of T effectors; nan where ``keeps`` is FREE.

    ``keeps`` (T,) kernel codes, ``target_rotations`` and ``effector_rotations`` (T, 3, 3),
    ``directions`` (T, 3) the effector bones' rest directions.
    """
    angles = np.full(len(keeps), np.nan)
    scratch, out = np.empty((3, 3)), np.empty(3)
    for t, keep in enumerate(keeps):
        if keep != FREE:
            radians = orientation_error(
                keep, target_rotations[t], effector_rotations[t], directions[t], scratch, out
            )
            angles[t] = math.degrees(radians)
    return angles


def hold_orientation(
    skeleton: Skeleton, posture: Posture, chain: Chain, keep: str = "rotation"
) -> Target:
    """A target that holds the chain's effector where it is and as it is turned in ``posture``.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
    chain : Chain
    keep : {"rotation", "direction", "twist"}
        What part of the orientation is held (a planted foot: ``"rotation"``).

    Returns
    -------
    target : Target
        The effector's end point and global rotation G_b in ``posture``.
    """
    pose = forward_kinematics(skeleton, posture)
    bone = chain.effector_index
    return Target(pose.end[bone], pose.rotation[bone], keep=keep)


def pin(skeleton: Skeleton, posture: Posture, bone: str, priority: int = 0) -> Target:
    """The target that holds ``bone``'s end point and global rotation where they are in ``posture``.

    Solve it with a chain whose effector is ``bone`` (a pinned foot:
    ``(Chain(skeleton, "root", "lfoot", translate=True), pin(skeleton, posture, "lfoot"))``);
    at priority 0, before every other target, no other target moves it.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
    bone : str
        The pinned bone's name.
    priority : int
        The pin's level of priority, >= 0.

    Returns
    -------
    target : Target
        Position (3,) in file length units and rotation (3, 3), keeping the whole rotation.

    Raises
    ------
    ValueError
        For an unknown bone (the message lists the bones) or a bad priority.
    """
    try:
        index = skeleton.bone_index(bone)
    except KeyError:
        raise ValueError(
            f"unknown bone {bone!r} to pin; bones are {', '.join(skeleton.bone_names)}"
        ) from None
    pose = forward_kinematics(skeleton, posture)
    return Target(pose.end[index], pose.rotation[index], priority=priority)


def check_priority(priority) -> int:
    """``priority`` as an int >= 0; ``ValueError`` otherwise (bools are refused)."""
    if isinstance(priority, (bool, np.bool_)) or not isinstance(priority, (int, np.integer)):
        raise ValueError(f"priority must be an integer >= 0; got {priority!r}")
    if priority < 0:
        raise ValueError(f"priority must be an integer >= 0; got {priority}")
    return int(priority)


def _finite_point(name: str, value) -> np.ndarray:
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.empty(0)
    if array.shape != (3,) or not np.isfinite(array).all():
        raise ValueError(f"{name} must be 3 finite numbers; got {value!r}")
    return array


def check_target_pairs(skeleton: Skeleton, targets) -> tuple[list[Chain], list[Target]]:
    """The chains and :class:`Target` objects of ``[(chain, xyz or Target), ...]``.

    A plain point becomes a target without rotation. Besides the checks of
    :func:`kinematics.ik.checks.check_targets`, a target keeping only a
    direction or a twist needs an effector bone with a direction.

    Raises
    ------
    ValueError
        Naming the target.
    """
    try:
        pairs = list(targets)
    except TypeError:
        raise ValueError("targets must be a sequence of (chain, xyz) pairs") from None
    given = [
        pair[1] if isinstance(pair, (tuple, list)) and len(pair) == 2 else None for pair in pairs
    ]
    points = [
        (pair[0], goal.position) if isinstance(goal, Target) else pair
        for pair, goal in zip(pairs, given, strict=True)
    ]
    chains, positions = check_targets(skeleton, points)
    checked = []
    for i, (chain, goal, position) in enumerate(zip(chains, given, positions, strict=True)):
        goal = goal if isinstance(goal, Target) else Target(position)
        bone = chain.effector_index
        if goal.oriented and goal.keep != "rotation" and not np.any(skeleton.direction[bone]):
            raise ValueError(
                f"target {i} for chain {chain} keeps the {goal.keep} of bone "
                f"{skeleton.bone_names[bone]}, which has no direction"
            )
        checked.append(goal)
    return chains, checked


def rotation_weight(skeleton: Skeleton, chain: Chain, target: Target) -> float:
    """Length units per radian of ``target``'s orientation rows: ``weight · rotation_weight``.

    ``rotation_weight`` defaults to the chain's length, the sum of its bones'
    lengths (1 when that is 0).
    """
    per_radian = target.rotation_weight
    if per_radian is None:
        per_radian = float(skeleton.length[chain.bones].sum()) or 1.0
    return target.weight * per_radian
