"""Displacement keys: edits of a motion blended over time (motion warping), no GL.

An edit at frame ``n`` is kept as a displacement of every dof (edited minus
original angles, the shortest way round, and root position), a **key**
(Witkin and Popovic 1995, "Motion warping"; Bruderlin and Williams 1995,
"Motion signal processing"). The edited motion is ``original +
displacement(t)``, where the displacement of a frame comes from the keys:

- at a key's frame it is the key's displacement;
- between two neighbouring keys whose falloffs meet (``f2 - f1 <= W1 + W2``)
  it goes from one to the other along the ease curve
  ``s(u) = 3 u^2 - 2 u^3`` (a cubic Hermite with zero slope at both keys, so
  the motion stays C1), ``u = (t - f1) / (f2 - f1)``;
- elsewhere it falls from each key to zero over the key's ``W`` frames on
  that side: ``s(1 - d / (W + 1))`` at ``d`` frames from the key.

Frames farther than ``W`` from every key get no displacement and keep their
values bit for bit; a key of falloff 0 changes its own frame only. The ease
curve's slope is at most 1.5, so a falloff of ``W`` frames adds at most
``1.5 |d| / (W + 1)`` to the change between neighbouring frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from ..core.motion import Motion, Posture

EASE_SLOPE = 1.5
"""The largest slope of :func:`ease` (at ``u = 0.5``)."""


def ease(u):
    """The ease curve ``3 u^2 - 2 u^3`` of ``u`` in [0, 1]: 0 to 1 with zero slope at both ends."""
    u = np.asarray(u, dtype=np.float64)
    return u * u * (3.0 - 2.0 * u)


def angle_difference(edited, original, degrees: bool) -> np.ndarray:
    """``edited - original`` the shortest way round, in ``[-180, 180)`` degrees (or radians).

    Parameters
    ----------
    edited, original : array_like of the same shape
        Angles, degrees if ``degrees`` else radians.
    """
    half = 180.0 if degrees else np.pi
    difference = np.subtract(edited, original, dtype=np.float64)
    return (difference + half) % (2.0 * half) - half


@dataclass(frozen=True, eq=False)
class Key:
    """One edit of a motion: a displacement at a frame and how far it reaches.

    Attributes
    ----------
    frame : int
        0-based frame index.
    angles : ndarray, shape (B, 3)
        Displacement of the rotational dofs, by axis, in the motion's unit
        (0 for a bone's missing dofs).
    root : ndarray, shape (3,)
        Displacement of the root position, file length units.
    falloff : int
        Frames on each side over which the displacement eases to zero, >= 0.
    """

    frame: int
    angles: np.ndarray = field(repr=False)
    root: np.ndarray = field(repr=False)
    falloff: int

    def __post_init__(self) -> None:
        for name in ("frame", "falloff"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"a key's {name} must be an integer >= 0; got {value!r}")
            object.__setattr__(self, name, int(value))
        angles = np.array(self.angles, dtype=np.float64)
        root = np.array(self.root, dtype=np.float64)
        if angles.ndim != 2 or angles.shape[1:] != (3,) or root.shape != (3,):
            raise ValueError(
                f"a key holds angles of shape (B, 3) and a root of shape (3,); "
                f"got {angles.shape} and {root.shape}"
            )
        if not (np.isfinite(angles).all() and np.isfinite(root).all()):
            raise ValueError(f"the key at frame {self.frame} holds non-finite values")
        angles.flags.writeable = root.flags.writeable = False
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "root", root)

    def __eq__(self, other) -> bool:
        return (
            isinstance(other, Key)
            and (self.frame, self.falloff) == (other.frame, other.falloff)
            and np.array_equal(self.angles, other.angles)
            and np.array_equal(self.root, other.root)
        )

    __hash__ = None

    @property
    def nbytes(self) -> int:
        """Bytes of the key's arrays."""
        return self.angles.nbytes + self.root.nbytes


def key_from_posture(motion: Motion, frame: int, posture: Posture, falloff: int) -> Key:
    """The key that turns frame ``frame`` (0-based) of ``motion`` into ``posture``.

    The angle displacement is the shortest difference (no wrap-around jump:
    179 to -179 degrees is +2); ``posture`` may be in either unit.
    """
    angles = np.asarray(posture.angles, dtype=np.float64)
    if posture.degrees != motion.degrees:
        angles = np.degrees(angles) if motion.degrees else np.radians(angles)
    return Key(
        frame,
        angle_difference(angles, motion.angles[frame], motion.degrees),
        np.subtract(posture.translation[0], motion.translation[frame, 0], dtype=np.float64),
        falloff,
    )


@dataclass(frozen=True, eq=False)
class DisplacementKeys:
    """The keys of a motion, at most one per frame, in frame order. Immutable.

    Attributes
    ----------
    keys : tuple of Key
        Sorted by frame.
    """

    keys: tuple[Key, ...] = ()

    def __post_init__(self) -> None:
        keys = tuple(sorted(self.keys, key=lambda key: key.frame))
        frames = [key.frame for key in keys]
        if len(set(frames)) != len(frames):
            raise ValueError(f"two keys at the same frame: frames {frames}")
        shapes = {key.angles.shape for key in keys}
        if len(shapes) > 1:
            raise ValueError(f"keys of different skeletons: angle shapes {sorted(shapes)}")
        object.__setattr__(self, "keys", keys)

    def __len__(self) -> int:
        return len(self.keys)

    def __iter__(self):
        return iter(self.keys)

    def __eq__(self, other) -> bool:
        return isinstance(other, DisplacementKeys) and self.keys == other.keys

    __hash__ = None

    @property
    def frames(self) -> tuple[int, ...]:
        """The keys' frames (0-based), ascending."""
        return tuple(key.frame for key in self.keys)

    def at(self, frame: int) -> Key | None:
        """The key at ``frame``, or None."""
        return next((key for key in self.keys if key.frame == frame), None)

    def with_key(self, key: Key) -> DisplacementKeys:
        """These keys with ``key`` added, replacing any key at its frame."""
        return DisplacementKeys(tuple(k for k in self.keys if k.frame != key.frame) + (key,))

    def without(self, frame: int) -> DisplacementKeys:
        """These keys without the one at ``frame`` (``KeyError`` when there is none)."""
        if self.at(frame) is None:
            raise KeyError(f"no key at frame {frame}")
        return DisplacementKeys(tuple(k for k in self.keys if k.frame != frame))

    def moved(self, frame: int, to: int) -> DisplacementKeys:
        """These keys with the key at ``frame`` moved to frame ``to`` (replacing one there)."""
        key = self.at(frame)
        if key is None:
            raise KeyError(f"no key at frame {frame}")
        return self.without(frame).with_key(Key(to, key.angles, key.root, key.falloff))


def key_weights(keys: DisplacementKeys, num_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """How much of each key's displacement each frame takes.

    Parameters
    ----------
    keys : DisplacementKeys
    num_frames : int
        Frames of the motion F.

    Returns
    -------
    frames : ndarray of int, shape (R,)
        The frames with a nonzero weight (0-based, ascending): only these change.
    weights : ndarray, shape (R, K)
        Weight of key k at each of those frames; a frame's displacement is
        ``weights @ displacements``. At most two keys weigh on a frame.
    """
    frames, (first, first_weight), (second, second_weight) = _key_slots(keys, num_frames)
    weights = np.zeros((len(frames), len(keys)))
    rows = np.arange(len(frames))
    weights[rows, first] = first_weight
    weights[rows, second] += second_weight
    return frames, weights


def _key_slots(keys: DisplacementKeys, num_frames: int):
    """The frames keys reach, and the (key, weight) of each frame's two slots, shape (R,) each.

    A frame takes at most two keys: the one before and the one after it
    where their falloffs meet, or one key's falloff (the second slot has weight 0).
    """
    key_of = np.full((2, num_frames), -1, dtype=np.int64)
    weight_of = np.zeros((2, num_frames))
    frames = np.array(keys.frames, dtype=np.int64)
    falloffs = np.array([key.falloff for key in keys], dtype=np.int64)
    count = len(frames)
    for k in range(count):
        here, reach = frames[k], falloffs[k]
        if here < num_frames:
            key_of[0, here], weight_of[0, here] = k, 1.0
        joined_before = k > 0 and here - frames[k - 1] <= reach + falloffs[k - 1]
        joined_after = k + 1 < count and frames[k + 1] - here <= reach + falloffs[k + 1]
        if joined_after:
            t = np.arange(here + 1, min(frames[k + 1], num_frames))
            s = ease((t - here) / (frames[k + 1] - here))
            key_of[0, t], weight_of[0, t] = k, 1.0 - s
            key_of[1, t], weight_of[1, t] = k + 1, s
        else:
            t = np.arange(here + 1, min(here + reach + 1, num_frames))
            key_of[0, t], weight_of[0, t] = k, ease(1.0 - (t - here) / (reach + 1.0))
        if not joined_before:
            t = np.arange(max(here - reach, 0), min(here, num_frames))
            key_of[0, t], weight_of[0, t] = k, ease(1.0 - (here - t) / (reach + 1.0))
    reached = np.flatnonzero(weight_of[0] != 0.0)
    second = np.where(key_of[1, reached] < 0, key_of[0, reached], key_of[1, reached])
    return (
        reached,
        (key_of[0, reached], weight_of[0, reached]),
        (second, weight_of[1, reached]),
    )


def apply_keys(motion: Motion, keys: DisplacementKeys) -> Motion:
    """The warped motion: ``motion`` plus the keys' displacement at every frame they reach.

    Parameters
    ----------
    motion : Motion
        The original motion; not modified.
    keys : DisplacementKeys
        Angles in the motion's unit, one (B, 3) per key.

    Returns
    -------
    warped : Motion
        A new motion; frames no key reaches are equal bit for bit to the
        input's, and so are the dofs no key moves.

    Raises
    ------
    ValueError
        For a key beyond the last frame or of another skeleton's shape.
    """
    warped = motion.copy()
    if not len(keys):
        return warped
    frames, bones = motion.num_frames, motion.angles.shape[1]
    for key in keys:
        if key.frame >= frames or key.angles.shape != (bones, 3):
            raise ValueError(
                f"the key at frame {key.frame} does not fit a motion of {frames} frames and "
                f"{bones} bones (its angles have shape {key.angles.shape})"
            )
    rows, (first, first_weight), (second, second_weight) = _key_slots(keys, frames)
    angles = np.stack([key.angles.reshape(-1) for key in keys])
    root = np.stack([key.root for key in keys])
    columns = np.flatnonzero(angles.any(axis=0))
    _add_displacement(
        warped.angles.reshape(frames, -1),
        rows,
        first,
        first_weight,
        second,
        second_weight,
        angles,
        columns,
    )
    if root.any():
        _add_displacement(
            warped.translation[:, 0],
            rows,
            first,
            first_weight,
            second,
            second_weight,
            root,
            np.arange(3),
        )
    return warped


@numba.njit(cache=True)
def _add_displacement(values, rows, first, first_weight, second, second_weight, keys, columns):
    """``values[rows[r], c] += w1 keys[k1, c] + w2 keys[k2, c]`` for the given columns, in place.

    ``values`` (F, X), the keys' displacements ``keys`` (K, X); one pass, no temporaries.
    """
    for r in range(rows.shape[0]):
        row, a, b = rows[r], first[r], second[r]
        wa, wb = first_weight[r], second_weight[r]
        for c in columns:
            values[row, c] += wa * keys[a, c] + wb * keys[b, c]
