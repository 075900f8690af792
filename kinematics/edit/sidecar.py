"""The sidecar file: JSON beside a saved motion keeping its keys, locks and pins exactly.

``walk.amc`` has its sidecar in ``walk.amc.edits.json``::

    {"format": "kinematics-edits", "version": 2, "first_frame": 1, "degrees": true,
     "keys": [
      {"frame": 120, "falloff": 30, "root": [0.0, 0.0, 0.0], "angles": {"lfemur": [-20.0, 0, 0]}}
     ],
     "locks": [
      {"bone": "lfoot", "first": 12, "last": 80, "pin": [1.5, 0.9, -3.25]}
     ],
     "pins": [
      {"bone": "rfoot", "position": [-1.5, 0.9, 2.0],
       "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}
     ]}

Frame numbers are the motion file's own (``first_frame`` is the number of
its first frame); angles are in the motion's unit (``degrees``), by axis x,
y, z, for the bones whose displacement is not zero; lengths in file units.
The pins are the bones a posing session holds (:func:`kinematics.pin`): the
bone's end point and its global rotation (``Pose.rotation``, by rows).
Numbers are written as Python's shortest round-tripping form, so reading
gives back the very same floats. Each key, lock and pin is one line, and a
bad one is reported as ``FILE:LINE: message`` at its line.

Version 1, the sidecar before pins, is read as well; a sidecar without pins
is written as version 1, so that an older reader takes it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..formats.atomic import atomic_write_text
from ..formats.errors import FormatError, cut
from ..ik.target import rotation_matrix
from .edits import Edits
from .feet import Lock
from .warp import DisplacementKeys, Key

FORMAT = "kinematics-edits"
VERSION = 2
"""The version written when there are pins (version 1 otherwise)."""
VERSIONS = (1, 2)
"""The versions read."""
SUFFIX = ".edits.json"
MAX_DIGITS = 300
"""Most digits of a whole number in a sidecar (so that any of them converts to a float)."""


class PinPlace(NamedTuple):
    """Where a pin holds its bone, as a sidecar keeps it (:func:`kinematics.pin`).

    Attributes
    ----------
    position : ndarray, shape (3,)
        The bone's end point, file length units.
    rotation : ndarray, shape (3, 3)
        The bone's global rotation (``Pose.rotation``).
    """

    position: np.ndarray
    rotation: np.ndarray


def _brief(value) -> str:
    """``repr(value)`` cut to 40 characters, for a message."""
    return cut(repr(value))


class _TooLong(ValueError):
    """A whole number with more than :data:`MAX_DIGITS` digits (its text in ``args[0]``)."""


def _whole_number(text: str) -> int:
    if len(text.lstrip("-")) > MAX_DIGITS:
        raise _TooLong(text)
    return int(text)


def sidecar_path(motion_path: str | Path) -> Path:
    """Where the sidecar of a motion file lives: ``walk.amc`` -> ``walk.amc.edits.json``."""
    path = Path(motion_path)
    return path.with_name(path.name + SUFFIX)


def _numbers(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in np.asarray(values).reshape(-1)) + "]"


def write_sidecar(
    path: str | Path,
    edits: Edits,
    skeleton: Skeleton,
    motion: Motion,
    pins: dict[str, PinPlace] | None = None,
) -> None:
    """Write ``edits`` of ``motion`` (for ``skeleton``) and ``pins`` to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
    edits : Edits
    skeleton : Skeleton
    motion : Motion
    pins : dict of str to PinPlace, optional
        Pinned bones by name and where each is held (anything with a
        ``position`` and a ``rotation``, such as a :class:`kinematics.Target`).
    """
    pins = pins or {}
    version = VERSION if pins else 1
    lines = [
        json.dumps({"format": FORMAT, "version": version})[:-1]
        + f', "first_frame": {motion.first_frame}, "degrees": {json.dumps(motion.degrees)},',
        ' "keys": [',
    ]
    rows = []
    for key in edits.keys:
        nonzero = (key.angles != 0.0) | np.signbit(key.angles)
        angles = ", ".join(
            f"{json.dumps(skeleton.bone_names[b])}: {_numbers(key.angles[b])}"
            for b in np.flatnonzero(nonzero.any(axis=1))
        )
        rows.append(
            f'  {{"frame": {motion.first_frame + key.frame}, "falloff": {key.falloff}, '
            f'"root": {_numbers(key.root)}, "angles": {{{angles}}}}}'
        )
    lines.append(",\n".join(rows))
    lines.append(' ],\n "locks": [')
    rows = [
        f'  {{"bone": {json.dumps(lock.bone)}, "first": {motion.first_frame + lock.first}, '
        f'"last": {motion.first_frame + lock.last}, "pin": {_numbers(lock.pin)}}}'
        for lock in edits.locks
    ]
    lines.append(",\n".join(rows))
    if pins:
        lines.append(' ],\n "pins": [')
        rows = [
            f'  {{"bone": {json.dumps(bone)}, "position": {_numbers(held.position)}, '
            f'"rotation": [{", ".join(_numbers(row) for row in held.rotation)}]}}'
            for bone, held in pins.items()
        ]
        lines.append(",\n".join(rows))
    lines.append(" ]\n}\n")
    atomic_write_text(path, "\n".join(line for line in lines if line))


def read_sidecar(path: str | Path, skeleton: Skeleton, motion: Motion) -> Edits:
    """The edits kept in the sidecar ``path`` of ``motion``.

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` for text that is not JSON, another format or
        version, a unit or first frame that differs from the motion's, an
        unknown bone, a frame outside the motion, or a value of the wrong kind;
        also for JSON nested too deeply to read and whole numbers of more than
        :data:`MAX_DIGITS` digits. Messages quote values cut to 40 characters.
    OSError
        When the file cannot be read. Nothing else is raised.
    """
    document, lines = _document(path, motion)
    keys = _items(path, document, lines, "keys", lambda item: _key(item, skeleton, motion))
    locks = _items(path, document, lines, "locks", lambda item: _lock(item, skeleton, motion))
    try:
        key_set = DisplacementKeys(tuple(keys))
    except (TypeError, ValueError, ArithmeticError) as error:
        raise FormatError(path, lines.get(("keys", 0)), cut(str(error), 160)) from None
    return Edits(key_set, tuple(locks))


def read_pins(path: str | Path, skeleton: Skeleton, motion: Motion) -> dict[str, PinPlace]:
    """The pins kept in the sidecar ``path`` of ``motion``: by bone, where each holds it.

    Returns
    -------
    pins : dict of str to PinPlace
        In the file's order, the very floats written; empty for a sidecar
        without pins (version 1).

    Raises
    ------
    FormatError
        As :func:`read_sidecar`, and for a pin of an unknown bone, a bone
        pinned twice or a rotation that is not one.
    OSError
        When the file cannot be read.
    """
    document, lines = _document(path, motion)
    pins: dict[str, PinPlace] = {}
    for index, (bone, held) in enumerate(
        _items(path, document, lines, "pins", lambda item: read_pin(item, skeleton))
    ):
        if bone in pins:
            raise FormatError(path, lines.get(("pins", index)), f"pin {index + 1}: {bone} again")
        pins[bone] = held
    return pins


def _document(path: str | Path, motion: Motion) -> tuple[dict, dict[tuple[str, int], int]]:
    """The sidecar's JSON, checked to be a sidecar of ``motion``, and its elements' lines."""
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as error:
        raise FormatError(path, None, f"not UTF-8 text ({error.reason})") from None
    try:
        document = json.loads(text, parse_int=_whole_number)
    except json.JSONDecodeError as error:
        raise FormatError(path, error.lineno, f"not JSON: {error.msg}") from None
    except _TooLong as error:
        line = text.count("\n", 0, max(text.find(error.args[0]), 0)) + 1
        raise FormatError(
            path, line, f"a whole number of {len(error.args[0])} digits (at most {MAX_DIGITS})"
        ) from None
    except RecursionError:
        raise FormatError(path, None, "not a sidecar: JSON nested too deeply to read") from None
    except ValueError as error:  # anything else json refuses
        raise FormatError(path, None, f"not JSON: {cut(str(error), 120)}") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise FormatError(path, 1, f'not a sidecar: expected "format": "{FORMAT}"')
    version = document.get("version")
    if isinstance(version, bool) or version not in VERSIONS:
        raise FormatError(
            path,
            1,
            f"sidecar version {_brief(version)}; expected {' or '.join(map(str, VERSIONS))}",
        )
    for name, expected in (("first_frame", motion.first_frame), ("degrees", motion.degrees)):
        if document.get(name) != expected or type(document.get(name)) is not type(expected):
            raise FormatError(
                path,
                1,
                f"{name} is {_brief(document.get(name))} but the motion's is {expected!r}: "
                "the sidecar belongs to another motion",
            )
    try:
        lines = _element_lines(text)
    except (ValueError, IndexError, RecursionError):  # cannot be for JSON that loaded
        lines = {}
    return document, lines


def _items(path, document: dict, lines: dict, kind: str, build) -> list:
    """Each element of the list ``document[kind]`` made by ``build``; errors at its line."""
    items = document.get(kind, [])
    if not isinstance(items, list):
        raise FormatError(path, 1, f'"{kind}" must be a list')
    found = []
    for i, item in enumerate(items):
        try:
            found.append(build(item))
        except (TypeError, ValueError, KeyError, ArithmeticError, RecursionError) as error:
            message = str(error.args[0] if error.args else error)
            raise FormatError(
                path, lines.get((kind, i)), f"{kind[:-1]} {i + 1}: {cut(message, 160)}"
            ) from None
    return found


def _frame(value, motion: Motion, name: str) -> int:
    """A frame number of the file as a 0-based index, checked to be in the motion."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} must be a frame number; got {_brief(value)}")
    last = motion.first_frame + motion.num_frames - 1
    if not motion.first_frame <= value <= last:
        raise ValueError(
            f"{name} {value} is not in the motion (frames {motion.first_frame}..{last})"
        )
    return value - motion.first_frame


def _vector(value, name: str) -> np.ndarray:
    if not (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise ValueError(f"{name} must be 3 numbers; got {_brief(value)}")
    array = np.array(value, dtype=np.float64)
    if not np.isfinite(array).all():
        raise ValueError(f"{name} must be finite; got {_brief(value)}")
    return array


def _fields(item, names: set[str]) -> dict:
    if not isinstance(item, dict):
        raise ValueError(f"expected an object; got {_brief(item)}")
    missing, unknown = names - item.keys(), item.keys() - names
    if missing or unknown:
        raise ValueError(
            f"expected the fields {', '.join(sorted(names))}"
            + (f"; missing {', '.join(sorted(missing))}" if missing else "")
            + (f"; unknown {cut(', '.join(sorted(unknown)))}" if unknown else "")
        )
    return item


def _key(item, skeleton: Skeleton, motion: Motion) -> Key:
    item = _fields(item, {"frame", "falloff", "root", "angles"})
    falloff = item["falloff"]
    if isinstance(falloff, bool) or not isinstance(falloff, int) or falloff < 0:
        raise ValueError(f"falloff must be a number of frames >= 0; got {_brief(falloff)}")
    if not isinstance(item["angles"], dict):
        raise ValueError(f"angles must map bone names to 3 numbers; got {_brief(item['angles'])}")
    angles = np.zeros((skeleton.num_bones, 3))
    for bone, values in item["angles"].items():
        if bone not in skeleton.bone_names:
            raise ValueError(f"unknown bone {_brief(bone)}")
        angles[skeleton.bone_index(bone)] = _vector(values, f"angles of {cut(bone)}")
    return Key(
        _frame(item["frame"], motion, "frame"), angles, _vector(item["root"], "root"), falloff
    )


def _lock(item, skeleton: Skeleton, motion: Motion) -> Lock:
    item = _fields(item, {"bone", "first", "last", "pin"})
    if item["bone"] not in skeleton.bone_names:
        raise ValueError(f"unknown bone {_brief(item['bone'])}")
    first, last = _frame(item["first"], motion, "first"), _frame(item["last"], motion, "last")
    if first > last:
        raise ValueError(f"first {item['first']} comes after last {item['last']}")
    return Lock(item["bone"], first, last, _vector(item["pin"], "pin"))


def read_pin(item, skeleton: Skeleton) -> tuple[str, PinPlace]:
    """The bone and place of one element of a ``"pins"`` list, as JSON gave it.

    Raises
    ------
    ValueError
        What is wrong with it: a field missing or unknown, an unknown bone,
        a position not of 3 finite numbers, a rotation not a rotation matrix.
    """
    item = _fields(item, {"bone", "position", "rotation"})
    if item["bone"] not in skeleton.bone_names:
        raise ValueError(f"unknown bone {_brief(item['bone'])}")
    rows = item["rotation"]
    if not isinstance(rows, list) or len(rows) != 3:
        raise ValueError(f"rotation must be 3 rows of 3 numbers; got {_brief(rows)}")
    rotation = np.array([_vector(row, "a row of rotation") for row in rows])
    rotation_matrix(rotation)  # checked to be a rotation; kept as written
    return item["bone"], PinPlace(_vector(item["position"], "position"), rotation)


def _element_lines(text: str) -> dict[tuple[str, int], int]:
    """Line (1-based) where each element of the top-level "keys", "locks" and "pins" lists
    starts."""
    decoder = json.JSONDecoder()
    lines: dict[tuple[str, int], int] = {}

    def skip(at: int) -> int:
        while at < len(text) and text[at] in " \t\r\n,:":
            at += 1
        return at

    at = skip(text.index("{") + 1)
    while at < len(text) and text[at] != "}":
        name, at = decoder.raw_decode(text, at)
        at = skip(at)
        if name in ("keys", "locks", "pins") and text[at] == "[":
            at, index = skip(at + 1), 0
            while text[at] != "]":
                lines[(name, index)] = text.count("\n", 0, at) + 1
                _, at = decoder.raw_decode(text, at)
                at, index = skip(at), index + 1
            at += 1
        else:
            _, at = decoder.raw_decode(text, at)
        at = skip(at)
    return lines
