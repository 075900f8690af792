"""Joint limits from a small JSON or TOML file, for skeletons that carry none (BVH).

A BVH file has no joint limits, so IK on a BVH skeleton is unconstrained
unless limits are given. The file maps joint names to rotational dofs and
their ``[lower, upper]`` range in degrees::

    {"LeftForeArm": {"rx": [-10, 150], "ry": [0, 0]},
     "mixamorig:LeftArm": {"rz": [-90, 90]}}

or in TOML (read with :mod:`tomllib`, Python 3.11 and later)::

    [LeftForeArm]
    rx = [-10, 150]
    ry = [0, 0]

    ["mixamorig:LeftArm"]
    rz = [-90, 90]

Only the dofs named are limited (an ASF skeleton keeps its other limits);
``Infinity`` (JSON) or ``inf`` (TOML) leaves one side open.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..core.skeleton import ROTATION_DOFS, Skeleton
from .errors import FormatError, shown
from .textfile import read_text

try:
    import tomllib
except ImportError:  # Python 3.10
    tomllib = None

__all__ = ["read_joint_limits"]


def read_joint_limits(path: str | Path, skeleton: Skeleton) -> Skeleton:
    """``skeleton`` with the joint limits of a JSON (``.json``) or TOML (``.toml``) file.

    Parameters
    ----------
    path : str or Path
        The limits file: a JSON object or TOML document whose keys are joint
        (bone) names and whose values map ``rx``, ``ry``, ``rz`` to
        ``[lower, upper]`` in degrees. The format is chosen by the extension;
        any other extension is read as JSON.
    skeleton : Skeleton
        Each dof named must be a rotational dof of that joint.

    Returns
    -------
    skeleton : Skeleton
        A new skeleton, equal to ``skeleton`` but for ``limits`` (radians) and
        ``dof_limits`` (the skeleton's angle unit) of the dofs named.

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` (the line of the offending key where it can be
        found) for a file that does not parse, an unknown joint or dof, a
        range that is not two numbers, NaN, or a lower limit above the upper.
        Also when TOML is asked for on Python 3.10, which lacks ``tomllib``.
    """
    text = read_text(path)
    toml = Path(path).suffix.lower() == ".toml"
    document = _parse_toml(path, text) if toml else _parse_json(path, text)
    key_line = _key_finder(text, toml)
    if not isinstance(document, dict):
        raise FormatError(path, 1, "expected an object of joint names, got " + _kind(document))
    limits = skeleton.limits.copy()
    dof_limits = [list(pairs) for pairs in skeleton.dof_limits]
    scale = 1.0 if skeleton.degrees else math.pi / 180.0
    joints = [skeleton.bone_names[b] for b in skeleton.visible_bones]
    for joint, ranges in document.items():
        line, at = key_line(joint, 0)
        if joint not in joints:
            close = difflib.get_close_matches(joint, joints, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise FormatError(path, line, f"unknown joint {shown(joint)}{hint}")
        bone = skeleton.bone_index(joint)
        if not isinstance(ranges, dict):
            raise FormatError(
                path, line, f"joint {joint}: expected an object of dofs, got {_kind(ranges)}"
            )
        dofs = skeleton.dofs[bone]
        for dof, pair in ranges.items():
            dof_line, _ = key_line(dof, at)
            dof_line = dof_line or line
            if dof not in ROTATION_DOFS:
                raise FormatError(
                    path,
                    dof_line,
                    f"joint {joint}: unknown dof {shown(dof)} (limits are for rx, ry, rz)",
                )
            if dof not in dofs:
                rotations = [d for d in dofs if d in ROTATION_DOFS]
                raise FormatError(
                    path,
                    dof_line,
                    f"joint {joint} has no {dof} dof (its rotational dofs: "
                    f"{' '.join(rotations) or 'none'})",
                )
            low, high = _range(path, dof_line, f"{joint}.{dof}", pair)
            limits[bone, ROTATION_DOFS.index(dof)] = np.radians([low, high])
            if not dof_limits[bone]:
                dof_limits[bone] = [(-math.inf, math.inf)] * len(dofs)
            dof_limits[bone][dofs.index(dof)] = (low * scale, high * scale)
    return replace(skeleton, limits=limits, dof_limits=tuple(tuple(pairs) for pairs in dof_limits))


def _parse_json(path, text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise FormatError(path, error.lineno, f"not valid JSON: {error.msg}") from None


_TOML_PLACE = re.compile(r"\s*\(at line (\d+), column \d+\)$")


def _parse_toml(path, text: str):
    if tomllib is None:
        raise FormatError(
            path, None, "TOML needs Python 3.11 or later (tomllib); write the limits as JSON"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        place = _TOML_PLACE.search(message)
        line = int(place.group(1)) if place else None
        message = message[: place.start()] if place else message
        raise FormatError(path, line, f"not valid TOML: {message}") from None


def _range(path, line: int | None, what: str, pair) -> tuple[float, float]:
    """The ``[lower, upper]`` pair of ``what`` in degrees, checked."""
    if not isinstance(pair, list) or len(pair) != 2:
        raise FormatError(path, line, f"{what}: expected [lower, upper] in degrees, got {pair!r}")
    for value in pair:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise FormatError(path, line, f"{what}: expected a number, got {value!r}")
        if math.isnan(value):
            raise FormatError(path, line, f"{what}: limits must not be NaN")
    low, high = float(pair[0]), float(pair[1])
    if low > high:
        raise FormatError(path, line, f"{what}: lower limit {low:g} is above upper limit {high:g}")
    return low, high


def _kind(value) -> str:
    """A word for a parsed value's type, for messages."""
    return {dict: "an object", list: "a list", str: "a string"}.get(type(value), repr(value))


def _key_finder(text: str, toml: bool):
    """A function giving the line of the first key ``name`` at or after offset ``start``.

    It returns ``(line, offset after the key)``, or ``(None, start)`` when the
    key is not written plainly (escaped characters): JSON ``"name":``, TOML
    ``name =``, ``"name" =`` or ``[name]``.
    """

    def find(name: str, start: int) -> tuple[int | None, int]:
        if toml:
            key = re.escape(name)
            pattern = rf"""(?m)(?:^|[{{,\[])[ \t]*(?:"{key}"|'{key}'|{key})[ \t]*[=\]]"""
        else:
            pattern = rf"{re.escape(json.dumps(name))}\s*:"
        found = re.compile(pattern).search(text, start)
        if found is None:
            return None, start
        return text.count("\n", 0, found.start()) + 1, found.end()

    return find
