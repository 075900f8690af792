"""A glTF animation sampled at frame times: every channel's value, interpolated as the file says.

glTF 2.0 (section 3.11) keys each channel (a node's ``translation``,
``rotation`` or ``scale``) at its own times, with ``LINEAR`` (spherical
linear for rotations), ``STEP`` or ``CUBICSPLINE`` (Hermite, with in and
out tangents) interpolation between keys and the first or last value held
outside them. The frames are the keyframe times of all channels when they
are evenly spaced (the times a sampled export writes), else times at the
rate of the shortest interval between keys; or times at a rate given.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .container import GltfFile

PATHS = {"translation": 3, "rotation": 4, "scale": 3}
"""The node properties a channel animates and their number of components (weights are skipped)."""
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
SINGLE_KEY_RATE = 30.0
"""Frames per second of an animation whose keys all fall at one time (one frame)."""
MOST_RATE = 1000.0
"""The highest rate unevenly spaced keys are sampled at, Hz."""
RATE_EXTRA = "frame_rate"
"""The animation ``extras`` entry with the motion's exact frame rate (written by this project)."""


class Sampled(NamedTuple):
    """An animation at its frames.

    Attributes
    ----------
    name : str or None
        The animation's name in the file.
    times : ndarray, shape (F,)
        Seconds, increasing.
    frame_rate : float
        Frames per second, Hz.
    values : dict of (int, str) to ndarray
        For each animated (node, path): its value at every frame, shape (F, 3)
        or (F, 4) (quaternions ``x, y, z, w`` as glTF stores them, unit).
    """

    name: str | None
    times: np.ndarray
    frame_rate: float
    values: dict[tuple[int, str], np.ndarray]


class _Channel(NamedTuple):
    node: int
    path: str
    times: np.ndarray
    values: np.ndarray
    interpolation: str


def sample_animation(file: GltfFile, index: int, frame_rate: float | None = None) -> Sampled:
    """Sample animation ``index`` of ``file`` at its frames (see the module docstring).

    Parameters
    ----------
    file : GltfFile
    index : int
    frame_rate : float, optional
        Sample at this rate (Hz) from the first keyframe to the last instead.

    Raises
    ------
    FormatError
        A channel or sampler refers to nothing, keys that do not increase,
        outputs of the wrong size or type, an unknown interpolation.
    """
    animation = file.document.animations[index]
    what = f"animation {index}"
    channels = [_channel(file, animation, c, what) for c in range(len(animation.channels or []))]
    channels = [c for c in channels if c is not None]
    if not channels:
        raise file.error(f"{what} animates no node")
    keys = np.unique(np.concatenate([c.times for c in channels]))
    times, rate = _frame_times(keys, frame_rate, _rate_extra(animation))
    values = {}
    for channel in channels:
        value = _interpolate(channel, times)
        if channel.path == "rotation":
            length = np.linalg.norm(value, axis=1, keepdims=True)
            if np.any(length < 1e-6):
                raise file.error(f"{what} turns node {channel.node} by a zero quaternion")
            value = value / length
        values[(channel.node, channel.path)] = value
    return Sampled(animation.name, times, rate, values)


def _rate_extra(animation) -> float | None:
    extras = animation.extras if isinstance(animation.extras, dict) else {}
    rate = extras.get(RATE_EXTRA)
    if isinstance(rate, (int, float)) and not isinstance(rate, bool) and 0 < rate < np.inf:
        return float(rate)
    return None


def _channel(file: GltfFile, animation, c: int, what: str) -> _Channel | None:
    """Channel ``c`` of ``animation`` with its keys, checked; None for what is not read."""
    channel = animation.channels[c]
    name = f"{what} channel {c}"
    target = channel.target
    if target is None or target.path not in (*PATHS, "weights"):
        path = None if target is None else target.path
        raise file.error(f"{name} animates {path!r}, not translation, rotation or scale")
    if target.node is None or target.path == "weights":
        return None
    node = file.index(target.node, file.document.nodes, f"{name} target node")
    samplers = animation.samplers or []
    sampler = samplers[file.index(channel.sampler, samplers, f"{name} sampler")]
    interpolation = sampler.interpolation or "LINEAR"
    if interpolation not in INTERPOLATIONS:
        raise file.error(f"{name} has interpolation {interpolation!r}")
    times = file.accessor(sampler.input, f"{name} input")
    if times.shape[1] != 1:
        raise file.error(f"{name}: its input must hold times (SCALAR)")
    times = times[:, 0]
    if np.any(np.diff(times) <= 0.0):
        raise file.error(f"{name}: its keyframe times do not increase")
    values = file.accessor(sampler.output, f"{name} output")
    width = PATHS[target.path]
    per_key = 3 if interpolation == "CUBICSPLINE" else 1
    if values.shape != (per_key * len(times), width):
        raise file.error(
            f"{name}: {len(times)} keys of {target.path} need {per_key * len(times)} "
            f"values of {width} components, its output has {values.shape[0]} of {values.shape[1]}"
        )
    return _Channel(node, target.path, times, values, interpolation)


def _frame_times(
    keys: np.ndarray, frame_rate: float | None, written_rate: float | None
) -> tuple[np.ndarray, float]:
    """The frame times and rate for keyframes at ``keys`` (increasing, seconds)."""
    start, end = float(keys[0]), float(keys[-1])
    if frame_rate is not None:
        count = int(np.floor((end - start) * frame_rate + 1e-6)) + 1
        return start + np.arange(count) / frame_rate, float(frame_rate)
    if len(keys) == 1:
        return keys.copy(), written_rate or SINGLE_KEY_RATE
    steps = np.diff(keys)
    # Times stored as float32 are off by up to half a unit in their last place.
    tolerance = 2.0 * float(np.spacing(np.float32(max(abs(start), abs(end))))) + 1e-6 * steps.min()
    if steps.max() - steps.min() > 2.0 * tolerance:
        rate = min(1.0 / float(steps.min()), MOST_RATE)
        count = int(np.floor((end - start) * rate + 1e-6)) + 1
        return start + np.arange(count) / rate, rate
    span, intervals = end - start, len(keys) - 1
    for rate in (written_rate, float(round(intervals / span))):
        if rate and abs(span - intervals / rate) <= tolerance:
            return keys.copy(), rate
    return keys.copy(), intervals / span


def _interpolate(channel: _Channel, times: np.ndarray) -> np.ndarray:
    """The channel's value at ``times``, shape (F, width)."""
    keys, values = channel.times, channel.values
    if channel.interpolation == "CUBICSPLINE":
        values = values.reshape(len(keys), 3, -1)
    if len(keys) == 1:
        single = values[0, 1] if channel.interpolation == "CUBICSPLINE" else values[0]
        return np.repeat(single[None], len(times), axis=0)
    if len(times) == len(keys) and np.array_equal(times, keys):  # sampled at its own keys
        return values[:, 1] if channel.interpolation == "CUBICSPLINE" else values
    at = np.clip(np.searchsorted(keys, times, side="right") - 1, 0, len(keys) - 2)
    span = keys[at + 1] - keys[at]
    s = np.clip((times - keys[at]) / span, 0.0, 1.0)[:, None]
    if channel.interpolation == "STEP":
        return np.where(s >= 1.0, values[at + 1], values[at])
    if channel.interpolation == "CUBICSPLINE":
        value, out_tangent = values[at, 1], values[at, 2]
        following, in_tangent = values[at + 1, 1], values[at + 1, 0]
        s2, s3 = s * s, s * s * s
        dt = span[:, None]
        return (
            (2 * s3 - 3 * s2 + 1) * value
            + (s3 - 2 * s2 + s) * dt * out_tangent
            + (-2 * s3 + 3 * s2) * following
            + (s3 - s2) * dt * in_tangent
        )
    if channel.path == "rotation":
        return slerp(values[at], values[at + 1], s[:, 0])
    return values[at] + s * (values[at + 1] - values[at])


def slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation of quaternions, the shorter way round.

    Parameters
    ----------
    a, b : ndarray, shape (F, 4)
        Quaternions (any component order, the same in both), unit.
    s : ndarray, shape (F,)
        0 gives ``a``, 1 gives ``b``.

    Returns
    -------
    q : ndarray, shape (F, 4)
    """
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    dot = np.sum(a * b, axis=1)
    b = np.where(dot[:, None] < 0.0, -b, b)
    dot = np.abs(dot)
    angle = np.arccos(np.clip(dot, -1.0, 1.0))
    sine = np.sin(angle)
    near = sine < 1e-9
    safe = np.where(near, 1.0, sine)
    wa = np.where(near, 1.0 - s, np.sin((1.0 - s) * angle) / safe)
    wb = np.where(near, s, np.sin(s * angle) / safe)
    return wa[:, None] * a + wb[:, None] * b
