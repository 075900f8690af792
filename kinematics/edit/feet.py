"""Locking feet on their contacts: pinned foot points, the legs solved by IK, no GL.

During each contact (:mod:`kinematics.edit.contacts`) a foot point is pinned at
one world position (:func:`plan_locks`: the foot's points where they are at
one frame of the contact, so the pins keep the foot's shape, never below the
ground). Every frame where a
leg has a pinned point is solved with the multi-target IK
(:func:`kinematics.solve_frames`, all legs together, each frame starting
from its own posture plus the previous frame's change, so the legs keep
their own movement; limits as the options say, ``"on"`` by default) and
frames a leg cannot reach keep the closest pose and are reported; inside a
contact the leg eases into and out of such frames from the reached frames
beside them, with the ease curve of the blend (:func:`_ease_unreached`), so
it does not jump where a pin goes out of reach (a kick). Only the
legs' dofs change (a leg is the chain from below the hips, the first bone
above the foot with several children, down to the foot point); the root is
never moved. Around each contact the legs' change eases in and out over
``blend`` frames (displacement keys, :mod:`kinematics.edit.warp`).

Foot skate is the mean horizontal speed of the pinned points over their
contacts, file length units per second.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..ik.chain import Chain
from ..ik.frames import solve_frames
from ..ik.options import IKOptions
from .contacts import Contacts, point_paths, runs, vertical
from .warp import DisplacementKeys, Key, angle_difference, apply_keys, ease

LOCK_OPTIONS = IKOptions(solver="dls", step=1.0, max_iterations=50, restarts=0, on_failure="keep")
"""The solver's options of :func:`lock_feet` by default: a leg near its pin gets there in a
few damped least squares steps, and one that cannot reach stops soon at its closest pose."""
BLEND_SECONDS = 0.1
"""Default frames the legs ease in and out over around a contact: this many seconds."""


@dataclass(frozen=True, eq=False)
class Lock:
    """One contact of a foot point pinned at a world position.

    Attributes
    ----------
    bone : str
        The bone whose end point is pinned.
    first, last : int
        The contact's first and last frame, 0-based, inclusive.
    pin : ndarray, shape (3,)
        Where the point is held, file length units.
    """

    bone: str
    first: int
    last: int
    pin: np.ndarray = field(repr=False)

    def __eq__(self, other) -> bool:
        return (
            isinstance(other, Lock)
            and (self.bone, self.first, self.last) == (other.bone, other.first, other.last)
            and np.array_equal(self.pin, other.pin)
        )

    __hash__ = None


def plan_locks(skeleton: Skeleton, motion: Motion, contacts: Contacts) -> tuple[Lock, ...]:
    """A :class:`Lock` per contact, the points of a foot pinned as one rigid piece.

    Within each stretch of frames where some point of a foot is in contact,
    the pins are the points' positions at one frame: the one with the most
    of the foot's points in contact and, among those, the least summed
    speed. So the pins keep the foot's shape and a leg that reaches one
    reaches all. A point not in contact at that frame is pinned at its own
    mean position over its contact. The foot's pins are raised together
    when the lowest is below the ground.
    """
    axis = vertical(contacts.settings.up)
    paths = point_paths(skeleton, motion, contacts.bones)
    speeds = np.zeros(paths.shape[:2])
    if motion.num_frames > 1:
        speeds = np.linalg.norm(np.gradient(paths, axis=0), axis=2)
    locks = []
    for foot in contacts.feet:
        points = [contacts.bones.index(bone) for bone in foot]
        touching = np.stack([contacts.mask(bone) for bone in foot], axis=1)
        for first, last in runs(touching.any(axis=1)).tolist():
            span = slice(first, last + 1)
            count = touching[span].sum(axis=1)
            slowness = np.where(touching[span], speeds[span][:, points], 0.0).sum(axis=1)
            frame = first + int(np.lexsort((slowness, -count))[0])
            found = []
            for p, bone in zip(points, foot, strict=True):
                for start, end in contacts.intervals[bone].tolist():
                    if first <= start and end <= last:
                        at = frame if start <= frame <= end else None
                        pin = (
                            paths[frame, p] if at is not None else paths[start : end + 1, p].mean(0)
                        )
                        found.append((bone, start, end, pin.copy()))
            lift = np.zeros(3)
            lift[axis] = max(contacts.settings.ground - min(pin[axis] for *_, pin in found), 0.0)
            locks.extend(Lock(bone, start, end, pin + lift) for bone, start, end, pin in found)
    return tuple(sorted(locks, key=lambda lock: (lock.first, lock.bone)))


def leg_base(skeleton: Skeleton, bone: str) -> str:
    """The first bone of the leg holding ``bone``, the base of the chain :func:`lock_feet` solves.

    The leg starts below the nearest ancestor with more than one child (the
    root, or the hips), at the first bone with a rotational dof (``lfemur``
    below CMU's ``lhipjoint``); the root itself is never part of a leg.

    Raises
    ------
    ValueError
        For the root, which has no leg.
    """
    path = skeleton.ancestors(skeleton.bone_index(bone))
    if len(path) < 2:
        raise ValueError(f"{bone!r} is the root: it has no leg to move")
    top = len(path) - 2
    for at in range(len(path) - 1):
        if len(skeleton.children(path[at + 1])) > 1:
            top = at
            break
    leg = path[: top + 1][::-1]  # from the top of the leg down to the bone
    return skeleton.bone_names[next((b for b in leg if skeleton.dof_mask[b].any()), leg[-1])]


@dataclass(eq=False)
class LockResult:
    """The outcome of :func:`lock_feet`.

    Attributes
    ----------
    motion : Motion
        The motion with the feet locked.
    locks : tuple of Lock
    unreached : dict of str to ndarray of int
        Per pinned bone, the frames (0-based) of its contacts where it stays
        farther than the options' epsilon from its pin.
    skate_before, skate_after : dict of str to float
        Per pinned bone, foot skate of the input and of the result, file
        length units per second; key ``"all"`` over every pinned point.
    legs : dict of str to str
        Per pinned bone, the base of the leg chain solved.
    seconds : float
        Wall-clock time of the call.
    """

    motion: Motion
    locks: tuple[Lock, ...]
    unreached: dict[str, np.ndarray]
    skate_before: dict[str, float]
    skate_after: dict[str, float]
    legs: dict[str, str]
    seconds: float


def foot_skate(skeleton: Skeleton, motion: Motion, locks, up: str = "y") -> dict[str, float]:
    """Mean horizontal speed of each locked point over its contacts, file length units per second.

    Horizontal is across the ``up`` axis (``"y"`` or ``"z"``).

    Returns
    -------
    skate : dict of str to float
        Per bone, and ``"all"`` over every step of every lock (0 when no
        contact lasts two frames).
    """
    locks = list(locks)
    across = [a for a in range(3) if a != vertical(up)]
    bones = tuple(dict.fromkeys(lock.bone for lock in locks))
    paths = point_paths(skeleton, motion, bones) if bones else np.zeros((0, 0, 3))
    steps: dict[str, list[np.ndarray]] = {bone: [] for bone in bones}
    for lock in locks:
        points = paths[lock.first : lock.last + 1, bones.index(lock.bone)][:, across]
        steps[lock.bone].append(np.linalg.norm(np.diff(points, axis=0), axis=1))
    skate = {}
    every = [speeds for parts in steps.values() for speeds in parts]
    for bone, parts in [*steps.items(), ("all", every)]:
        speeds = np.concatenate(parts) if parts else np.zeros(0)
        skate[bone] = float(speeds.mean() * motion.frame_rate) if len(speeds) else 0.0
    return skate


def lock_feet(
    skeleton: Skeleton,
    motion: Motion,
    locks,
    blend: int | None = None,
    options: IKOptions | None = None,
    progress=None,
    up: str = "y",
) -> LockResult:
    """Pin the foot points of ``locks`` during their contacts; ease the legs in and out.

    Parameters
    ----------
    skeleton : Skeleton
    motion : Motion
        Not modified.
    locks : sequence of Lock
        From :func:`plan_locks` (or a sidecar); contacts of one bone must not overlap.
    blend : int, optional
        Frames over which a leg eases into and out of its locked pose;
        :data:`BLEND_SECONDS` at the motion's frame rate by default.
    options : IKOptions, optional
        The solver's options; :data:`LOCK_OPTIONS` by default (limits on,
        the closest pose kept where a leg cannot reach).
    progress : callable, optional
        As for :func:`kinematics.solve_frames`; stopping early leaves the
        unsolved frames as they were.
    up : {"y", "z"}
        The vertical axis, for foot skate.

    Returns
    -------
    result : LockResult
    """
    started = time.perf_counter()
    locks = tuple(sorted(locks, key=lambda lock: (lock.first, lock.bone)))
    options = options or LOCK_OPTIONS
    blend = max(round(BLEND_SECONDS * motion.frame_rate), 0) if blend is None else int(blend)
    if blend < 0:
        raise ValueError(f"blend must be a number of frames >= 0; got {blend}")
    bones = tuple(dict.fromkeys(lock.bone for lock in locks))
    legs = {bone: leg_base(skeleton, bone) for bone in bones}
    before = foot_skate(skeleton, motion, locks, up)
    if not locks:
        return LockResult(motion.copy(), locks, {}, before, before, legs, 0.0)
    for lock in locks:
        if not 0 <= lock.first <= lock.last < motion.num_frames:
            raise ValueError(
                f"the lock of {lock.bone} on frames {lock.first}..{lock.last} is not inside the "
                f"motion's {motion.num_frames} frames"
            )
    chains = [Chain(skeleton, legs[bone], bone) for bone in bones]
    first = min(lock.first for lock in locks)
    last = max(lock.last for lock in locks)
    count = last - first + 1
    paths = np.zeros((count, len(bones), 3))
    active = np.zeros((count, len(bones)), dtype=bool)
    for lock in locks:
        t = bones.index(lock.bone)
        rows = slice(lock.first - first, lock.last - first + 1)
        if active[rows, t].any():
            raise ValueError(
                f"two locks of {lock.bone} overlap at frames {lock.first}..{lock.last}"
            )
        active[rows, t] = True
        paths[rows, t] = lock.pin
    stopped_at = [count]  # the frames solved before a progress callback stopped the solve
    if progress is not None:
        asked = progress

        def progress(done: int, total: int):
            stopped_at[0] = done
            return asked(done, total)

    solved = solve_frames(
        skeleton,
        motion,
        [(chain, paths[:, t]) for t, chain in enumerate(chains)],
        first=first,
        last=last,
        options=options,
        active=active,
        warm="change",
        progress=progress,
    ).motion
    reached = ~active | (
        np.linalg.norm(point_paths(skeleton, solved, bones)[first : last + 1] - paths, axis=2)
        < options.epsilon
    )
    reached[stopped_at[0] :] = True  # frames left unsolved stay as they were: nothing to ease
    locked = _blend_legs(skeleton, motion, solved, chains, active, reached, first, blend)
    ends = point_paths(skeleton, locked, bones)
    unreached = {}
    for t, bone in enumerate(bones):
        frames = np.flatnonzero(active[:, t]) + first
        distance = np.linalg.norm(ends[frames, t] - paths[frames - first, t], axis=1)
        unreached[bone] = frames[~(distance < options.epsilon)]
    after = foot_skate(skeleton, locked, locks, up)
    seconds = time.perf_counter() - started
    return LockResult(locked, locks, unreached, before, after, legs, seconds)


def _ease_unreached(change: np.ndarray, reached: np.ndarray, blend: int) -> np.ndarray:
    """A leg's change eased into and out of the frames where it misses its pin.

    Where a pin is out of the leg's reach (a kick), the solver's closest pose
    (or the input posture) can be far from the pinned pose of the frame next
    to it. So on each run of unreached frames the change goes from the
    reached frames' change beside the run (held, or from one side's to the
    other's along the ease curve when reached frames lie on both sides) to
    its own, weighed by ``ease(min(d / (blend + 1), 1))`` at ``d`` frames from
    the nearest reached frame: the ease curve of the contacts' blend
    (:func:`kinematics.edit.warp.ease`), so a step of ``D`` between the two
    adds at most ``1.5 D / (blend + 1)`` to the change between neighbouring
    frames. Reached frames, and runs with no reached frame beside them, keep
    their change.

    Parameters
    ----------
    change : ndarray, shape (N, B, 3)
        The leg's change (solved minus input angles, the motion's unit) on
        N consecutive frames of its contacts.
    reached : ndarray of bool, shape (N,)
        The frames where the leg reaches its pins.
    blend : int
        Frames to ease over, >= 0 (0: no easing).

    Returns
    -------
    eased : ndarray, shape (N, B, 3)
        A new array.
    """
    eased = np.array(change, dtype=np.float64)
    count = len(change)
    for start, end in runs(~np.asarray(reached, dtype=bool)).tolist():
        before, after = start - 1, end + 1
        if before < 0 and after >= count:
            continue
        t = np.arange(start, end + 1)
        if before < 0:
            outside, near = np.broadcast_to(change[after], eased[t].shape), after - t
        elif after >= count:
            outside, near = np.broadcast_to(change[before], eased[t].shape), t - before
        else:
            share = ease((t - before) / (after - before))[:, None, None]
            outside = change[before] + share * (change[after] - change[before])
            near = np.minimum(t - before, after - t)
        weight = ease(np.minimum(near / (blend + 1.0), 1.0))[:, None, None]
        eased[t] = outside + weight * (eased[t] - outside)
    return eased


def _blend_legs(
    skeleton: Skeleton,
    motion: Motion,
    solved: Motion,
    chains: list[Chain],
    active: np.ndarray,
    reached: np.ndarray,
    first: int,
    blend: int,
) -> Motion:
    """``motion`` with each leg's solved dofs during its contacts, eased in and out around them.

    ``active`` and ``reached`` (N, T) mark, from frame ``first`` on, each
    chain's pinned frames and those where its pin is reached (or not pinned);
    a leg's frames that miss a pin are eased in and out (:func:`_ease_unreached`).
    """
    result = motion.copy()
    for base in dict.fromkeys(chain.base for chain in chains):
        leg = [t for t, chain in enumerate(chains) if chain.base == base]
        dofs = np.zeros(motion.angles.shape[1:], dtype=bool)
        for t in leg:
            dofs[chains[t].rotation_dofs] = True
        frames = np.flatnonzero(active[:, leg].any(axis=1)) + first
        change = np.where(
            dofs,
            angle_difference(solved.angles[frames], motion.angles[frames], motion.degrees),
            0.0,
        )
        keys = []
        zero = np.zeros(3)
        for start, end in runs(np.isin(np.arange(motion.num_frames), frames)):
            rows = slice(np.searchsorted(frames, start), np.searchsorted(frames, end) + 1)
            leg_reached = reached[start - first : end - first + 1][:, leg].all(axis=1)
            change[rows] = _ease_unreached(change[rows], leg_reached, blend)
            for frame in sorted({start, end}):
                row = np.searchsorted(frames, frame)
                keys.append(Key(frame, change[row], zero, blend))
        warped = apply_keys(motion, DisplacementKeys(tuple(keys)))
        result.angles[:, dofs] = warped.angles[:, dofs]
        rows = result.angles[frames]
        rows[:, dofs] = motion.angles[frames][:, dofs] + change[:, dofs]
        result.angles[frames] = rows
    return result
