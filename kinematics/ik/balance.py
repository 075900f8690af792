"""Balance: keep the centre of mass's horizontal coordinates over a point while solving.

The centre of mass ``c = sum_b m_b x_b / sum_b m_b`` of the segments
(:func:`kinematics.segment_masses`: mass fractions ``m_b`` and each centre
``x_b = start_b + f_b (end_b - start_b)`` along its bone) moves with a
rotational dof k of bone b (axis ``a_k``, pivot ``r_k``) as every segment
below it does::

    dc / dtheta_k = a_k x (S_b - M_b r_k) / M,    S_b = sum of m x below b,  M_b = sum of m below b

and with a translation of the root as the whole body does, ``e_i``. The two
horizontal rows of this Jacobian form a task at the balance's priority
(:mod:`kinematics.ik.priority`); its error is the horizontal distance of the
centre of mass from the point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np

from ..core.fk import forward_kinematics
from ..core.mass import center_of_mass, segment_masses
from ..core.motion import Posture
from ..core.skeleton import Skeleton
from .reference import UP_AXES
from .target import check_priority

NO_BALANCE = -1
"""``BalanceArrays.level`` of a solve without balance."""


@dataclass(frozen=True)
class Balance:
    """Keep the centre of mass's two horizontal coordinates at ``point`` during a solve.

    Parameters
    ----------
    priority : int
        Level of strict priority of the balance task, >= 0 (by default 1:
        after pins and other priority-0 targets, before later ones).
    point : array_like, shape (3,), optional
        World point, file length units, whose horizontal coordinates the
        centre of mass keeps (its vertical one is ignored). By default where
        the centre of mass is in the start posture.
    up : {"y", "z"}
        The vertical axis (CMU and BVH files: ``"y"``).
    """

    priority: int = 1
    point: np.ndarray | None = None
    up: str = "y"

    def __post_init__(self) -> None:
        object.__setattr__(self, "priority", check_priority(self.priority))
        if self.point is not None:
            point = np.asarray(self.point, dtype=np.float64)
            if point.shape != (3,) or not np.isfinite(point).all():
                raise ValueError(f"balance point must be 3 finite numbers; got {self.point!r}")
            object.__setattr__(self, "point", point)
        if self.up not in UP_AXES:
            raise ValueError(f"up must be one of {', '.join(UP_AXES)}; got {self.up!r}")


class BalanceArrays(NamedTuple):
    """The balance task as the kernel takes it (:func:`balance_arrays`).

    Attributes
    ----------
    level : int
        Its level of priority, or :data:`NO_BALANCE`.
    masses : ndarray, shape (B,)
        Mass fraction of each bone's segment.
    centres : ndarray, shape (B,)
        Each segment's centre as a fraction of its bone from the start.
    point : ndarray, shape (2,)
        The horizontal coordinates to keep, file length units; NaN until
        the kernel sets them to the start posture's (:func:`start_point`).
    horizontal : ndarray of int, shape (2,)
        The world coordinates that are horizontal.
    """

    level: int
    masses: np.ndarray
    centres: np.ndarray
    point: np.ndarray
    horizontal: np.ndarray


def balance_arrays(skeleton: Skeleton, balance: Balance | None, level: int) -> BalanceArrays:
    """The kernel's arrays of ``balance`` at level ``level`` (none: an unused task).

    Without a point the kernel takes the start posture's centre of mass
    (the point is NaN until then; :meth:`kinematics.ik.solve.PreparedSolve.begin`
    sets it back for each solve).
    """
    if balance is None:
        empty = np.zeros(skeleton.num_bones)
        return BalanceArrays(NO_BALANCE, empty, empty, np.zeros(2), np.zeros(2, dtype=np.int64))
    masses = segment_masses(skeleton)
    horizontal = np.array([a for a in range(3) if a != UP_AXES[balance.up]], dtype=np.int64)
    point = np.full(2, np.nan) if balance.point is None else balance.point[horizontal]
    return BalanceArrays(
        int(level),
        np.ascontiguousarray(masses.mass / masses.mass.sum(), dtype=np.float64),
        np.ascontiguousarray(masses.center, dtype=np.float64),
        np.ascontiguousarray(point, dtype=np.float64),
        horizontal,
    )


def balance_error(skeleton: Skeleton, posture: Posture, arrays: BalanceArrays) -> float:
    """Horizontal distance, file length units, of ``posture``'s centre of mass from the point."""
    masses = segment_masses(skeleton)
    centre = center_of_mass(skeleton, forward_kinematics(skeleton, posture), masses)
    return float(np.hypot(*(centre[arrays.horizontal] - arrays.point)))


@numba.njit(cache=True)
def mass_moments(pose, parent, balance, moment, mass, centre) -> float:
    """Subtree masses and moments of a posed skeleton, and its centre of mass.

    ``moment`` (B, 3) gets ``S_b``, ``mass`` (B,) ``M_b`` (each bone and
    everything below it; parents come before children), ``centre`` (3,)
    the centre of mass. Returns the horizontal distance of the centre of
    mass from ``balance.point``, file length units.
    """
    start, end = pose.start, pose.end
    masses, centres = balance.masses, balance.centres
    count = masses.shape[0]
    for b in range(count):
        mass[b] = masses[b]
        for i in range(3):
            moment[b, i] = masses[b] * (start[b, i] + centres[b] * (end[b, i] - start[b, i]))
    total = 0.0
    for i in range(3):
        centre[i] = 0.0
    for b in range(count - 1, -1, -1):
        p = parent[b]
        if p >= 0:
            mass[p] += mass[b]
            for i in range(3):
                moment[p, i] += moment[b, i]
        else:
            total += mass[b]
            for i in range(3):
                centre[i] += moment[b, i]
    distance = 0.0
    for h in range(2):
        centre_h = centre[balance.horizontal[h]] / total
        distance += (balance.point[h] - centre_h) ** 2
    for i in range(3):
        centre[i] /= total
    if np.isnan(balance.point[0]):  # the first pose of a solve: keep the centre where it is
        for h in range(2):
            balance.point[h] = centre[balance.horizontal[h]]
        return 0.0
    return np.sqrt(distance)


@numba.njit(cache=True)
def balance_rows(
    axes, pivots, dof_bone, slides, balance, moment, mass, centre, step, row, jacobian, displacement
):
    """The balance task's two rows of the Jacobian and ``step`` times its error, from ``row``.

    ``moment``, ``mass``, ``centre`` are those :func:`mass_moments` gave for the pose.
    """
    total = 0.0
    for b in range(mass.shape[0]):
        total += balance.masses[b]
    for h in range(2):
        i = balance.horizontal[h]
        j, n = (i + 1) % 3, (i + 2) % 3
        for k in range(axes.shape[0]):
            if k < slides:
                value = axes[k, i]
            else:
                b = dof_bone[k]
                wj = moment[b, j] - mass[b] * pivots[k, j]
                wn = moment[b, n] - mass[b] * pivots[k, n]
                value = (axes[k, j] * wn - axes[k, n] * wj) / total
            jacobian[row + h, k] = value
        displacement[row + h] = step * (balance.point[h] - centre[i])
