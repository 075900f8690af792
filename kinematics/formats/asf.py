"""Reading Acclaim skeleton (ASF 1.10) files.

The format is described in "Acclaim ASF/AMC" (Acclaim Entertainment, 1994) and
as used by the CMU Graphics Lab Motion Capture Database: sections ``:version``,
``:name``, ``:units``, ``:documentation``, ``:root``, ``:bonedata`` and
``:hierarchy`` in any order, ``#`` comments anywhere. Encoding, line, token and
number rules are those of :mod:`kinematics.formats.textfile`; bone names are single
tokens an AMC file can carry (:func:`kinematics.formats.textfile.name_problem`).
There is no ASF writer: skeletons are read, motions written (:mod:`kinematics.formats.amc`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.rotations import euler_to_matrix, order_from_letters
from ..core.skeleton import ALL_DOFS, ROTATION_DOFS, Skeleton
from .errors import FormatError, cut, shown
from .textfile import line_tokens, lines, name_problem, parse_float, read_text

_LIMIT = re.compile(r"\(\s*([^\s()]+)\s+([^\s()]+)\s*\)")
_SECTIONS = (
    "version",
    "name",
    "units",
    "documentation",
    "root",
    "bonedata",
    "hierarchy",
)


@dataclass
class _Bone:
    line: int
    name: str | None = None
    direction: tuple[float, float, float] | None = None
    length: float | None = None
    axis: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis_order: tuple[int, int, int] = (0, 1, 2)
    dofs: tuple[str, ...] = ()
    dof_line: int = 0
    limits: list[tuple[float, float]] = field(default_factory=list)
    limits_line: int = 0


def read_asf(path: str | Path) -> Skeleton:
    """Read an Acclaim ASF skeleton.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    skeleton : Skeleton
        Bones root first in depth-first order of the hierarchy.

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` for any malformed, truncated or inconsistent input.
    """
    return _AsfReader(path).read()


class _AsfReader:
    def __init__(self, path: str | Path):
        self.path = path
        numbered = ((n, line_tokens(line)) for n, line in enumerate(lines(read_text(path)), 1))
        self.lines = [(n, words) for n, words in numbered if words]
        self.position = 0

    def error(self, line: int | None, message: str) -> FormatError:
        return FormatError(self.path, line, message)

    def number(self, token: str, line: int, what: str) -> float:
        return parse_float(token, self.path, line, what)

    def numbers(self, tokens: list[str], count: int, line: int, what: str) -> tuple[float, ...]:
        if len(tokens) != count:
            raise self.error(line, f"{what} needs {count} numbers, got {len(tokens)}")
        return tuple(self.number(t, line, what) for t in tokens)

    def read(self) -> Skeleton:
        if not self.lines:
            raise self.error(None, "file has no content (only comments or blank lines)")
        self.meta: dict[str, str] = {"name": "", "version": "1.10", "documentation": ""}
        self.units = {"mass": 1.0, "length": 1.0, "angle": "deg"}
        self.root: dict | None = None
        self.bones: list[_Bone] = []
        self.hierarchy: list[tuple[int, list[str]]] | None = None
        seen: set[str] = set()
        while self.position < len(self.lines):
            number, tokens = self.lines[self.position]
            keyword = tokens[0]
            if not keyword.startswith(":") or keyword[1:].lower() not in _SECTIONS:
                raise self.error(
                    number, f"expected a section keyword such as ':bonedata', got {shown(keyword)}"
                )
            section = keyword[1:].lower()
            if section in seen:
                raise self.error(number, f"section {keyword} appears twice")
            seen.add(section)
            self.position += 1
            if section in ("version", "name"):
                self.meta[section] = " ".join(tokens[1:])
            else:
                body = self.take_section()
                getattr(self, f"read_{section}")(number, body)
        for required in ("root", "bonedata", "hierarchy"):
            if required not in seen:
                raise self.error(None, f"missing section :{required}")
        return self.build()

    def take_section(self) -> list[tuple[int, list[str]]]:
        start = self.position
        while self.position < len(self.lines) and not self.lines[self.position][1][0].startswith(
            ":"
        ):
            self.position += 1
        return self.lines[start : self.position]

    def read_documentation(self, line: int, body) -> None:
        self.meta["documentation"] = "\n".join(" ".join(tokens) for _, tokens in body)

    def read_units(self, line: int, body) -> None:
        for number, tokens in body:
            key = tokens[0].lower()
            if len(tokens) != 2:
                raise self.error(
                    number, f"units line needs a name and a value, got {shown(' '.join(tokens))}"
                )
            if key == "angle":
                unit = tokens[1].lower()
                if unit not in ("deg", "rad"):
                    raise self.error(
                        number, f"angle unit must be 'deg' or 'rad', got {shown(tokens[1])}"
                    )
                self.units["angle"] = unit
            elif key in ("mass", "length"):
                value = self.number(tokens[1], number, f"{key} unit")
                if value <= 0:
                    raise self.error(number, f"{key} unit must be positive, got {shown(tokens[1])}")
                self.units[key] = value
            else:
                raise self.error(
                    number, f"unknown unit {shown(tokens[0])} (expected mass, length or angle)"
                )

    def read_root(self, line: int, body) -> None:
        root = {
            "line": line,
            "order": None,
            "axis": (0, 1, 2),
            "position": (0.0,) * 3,
            "orientation": (0.0,) * 3,
        }
        for number, tokens in body:
            key, values = tokens[0].lower(), tokens[1:]
            if key == "order":
                dofs = tuple(v.lower() for v in values)
                bad = [v for v in dofs if v not in ALL_DOFS[:6]]
                if bad or len(set(dofs)) != len(dofs):
                    raise self.error(
                        number,
                        "root order must list distinct TX TY TZ RX RY RZ, "
                        f"got {shown(' '.join(values))}",
                    )
                root["order"] = dofs
            elif key == "axis":
                if len(values) != 1:
                    raise self.error(number, "root axis needs one order such as XYZ")
                root["axis"] = self.axis_order(values[0], number)
            elif key in ("position", "orientation"):
                root[key] = self.numbers(values, 3, number, f"root {key}")
            else:
                raise self.error(number, f"unknown root keyword {shown(tokens[0])}")
        if root["order"] is None:
            raise self.error(line, "root has no 'order' line")
        self.root = root

    def axis_order(self, token: str, line: int) -> tuple[int, int, int]:
        try:
            return order_from_letters(token)
        except ValueError:
            raise self.error(
                line, f"axis order must be a permutation of XYZ, got {shown(token)}"
            ) from None

    def read_bonedata(self, line: int, body) -> None:
        bone: _Bone | None = None
        in_limits = False
        for number, tokens in body:
            key = tokens[0].lower()
            if key == "begin":
                if bone is not None:
                    raise self.error(
                        number,
                        f"'begin' inside the bone block opened at line {bone.line} (missing 'end')",
                    )
                bone, in_limits = _Bone(number), False
                continue
            if bone is None:
                raise self.error(
                    number, f"expected 'begin' of a bone block, got {shown(tokens[0])}"
                )
            if key == "end":
                self.finish_bone(bone, number)
                bone = None
                continue
            if in_limits and tokens[0].startswith("("):
                self.add_limits(bone, " ".join(tokens), number)
                continue
            in_limits = False
            values = tokens[1:]
            if key == "id":
                continue
            if key == "name":
                if len(values) != 1:
                    raise self.error(number, "bone name must be one word")
                problem = name_problem(values[0])
                if problem:
                    raise self.error(number, f"bone name {shown(values[0])} {problem}")
                bone.name = values[0]
            elif key == "direction":
                bone.direction = self.numbers(values, 3, number, "bone direction")
            elif key == "length":
                bone.length = self.numbers(values, 1, number, "bone length")[0]
                if bone.length < 0:
                    raise self.error(
                        number, f"bone length must not be negative, got {shown(values[0])}"
                    )
            elif key == "axis":
                if len(values) != 4:
                    raise self.error(
                        number, "bone axis needs three angles and an order, e.g. '0 0 20 XYZ'"
                    )
                bone.axis = self.numbers(values[:3], 3, number, "bone axis")
                bone.axis_order = self.axis_order(values[3], number)
            elif key == "dof":
                dofs = tuple(v.lower() for v in values)
                bad = [v for v in dofs if v not in ALL_DOFS]
                if bad:
                    raise self.error(
                        number, f"unknown dof {shown(bad[0])} (expected rx ry rz tx ty tz l)"
                    )
                if len(set(dofs)) != len(dofs) or not dofs:
                    raise self.error(number, "dof line must list distinct dofs")
                bone.dofs, bone.dof_line = dofs, number
            elif key == "limits":
                bone.limits_line, in_limits = number, True
                self.add_limits(bone, " ".join(values), number)
            elif key in ("bodymass", "cofmass"):
                self.numbers(values, 1, number, key)
            else:
                raise self.error(number, f"unknown bone keyword {shown(tokens[0])}")
        if bone is not None:
            raise self.error(bone.line, "bone block is not closed with 'end' (file truncated?)")

    def add_limits(self, bone: _Bone, text: str, line: int) -> None:
        pairs = _LIMIT.findall(text)
        if not pairs or _LIMIT.sub("", text).strip():
            raise self.error(line, f"limits must be written as '(lo hi)' pairs, got {shown(text)}")
        for low, high in pairs:
            limit = (self.limit(low, line), self.limit(high, line))
            if limit[0] > limit[1]:
                raise self.error(
                    line, f"limit lower bound {shown(low)} exceeds upper bound {shown(high)}"
                )
            bone.limits.append(limit)

    def limit(self, token: str, line: int) -> float:
        return parse_float(token, self.path, line, "limit (a number or inf)", infinite=True)

    def finish_bone(self, bone: _Bone, line: int) -> None:
        for what in ("name", "direction", "length"):
            if getattr(bone, what) is None:
                raise self.error(bone.line, f"bone block has no '{what}' line")
        if bone.limits and len(bone.limits) != len(bone.dofs):
            raise self.error(
                bone.limits_line,
                f"bone {shown(bone.name)} has {len(bone.dofs)} dofs but {len(bone.limits)} limits",
            )
        if bone.name == "root" or any(b.name == bone.name for b in self.bones):
            raise self.error(bone.line, f"bone name {shown(bone.name)} is defined twice")
        self.bones.append(bone)

    def read_hierarchy(self, line: int, body) -> None:
        if not body or body[0][1][0].lower() != "begin":
            raise self.error(line, "hierarchy must start with 'begin'")
        if body[-1][1][0].lower() != "end":
            raise self.error(body[-1][0], "hierarchy is not closed with 'end' (file truncated?)")
        self.hierarchy = [(n, tokens) for n, tokens in body[1:-1]]

    def build(self) -> Skeleton:
        by_name = {b.name: b for b in self.bones}
        parent_of: dict[str, str] = {}
        edge_line: dict[str, int] = {}
        children: dict[str, list[str]] = {"root": []}
        for number, tokens in self.hierarchy:
            parent, kids = tokens[0], tokens[1:]
            if parent != "root" and parent not in by_name:
                raise self.error(number, f"unknown bone {shown(parent)} in hierarchy")
            if not kids:
                raise self.error(number, f"hierarchy line for {shown(parent)} lists no children")
            for kid in kids:
                if kid == "root":
                    raise self.error(number, "root cannot be the child of another bone")
                if kid not in by_name:
                    raise self.error(number, f"unknown bone {shown(kid)} in hierarchy")
                if kid in parent_of:
                    raise self.error(
                        number,
                        f"bone {shown(kid)} has two parents "
                        f"({shown(parent_of[kid])} and {shown(parent)})",
                    )
                parent_of[kid], edge_line[kid] = parent, number
                children.setdefault(parent, []).append(kid)
        order = ["root"]
        stack = list(reversed(children["root"]))
        while stack:
            name = stack.pop()
            order.append(name)
            stack.extend(reversed(children.get(name, [])))
        reached = set(order)
        for bone in self.bones:
            if bone.name not in reached:
                raise self.unconnected(bone, parent_of, edge_line)
        return self.arrays(order, parent_of, by_name)

    def unconnected(self, bone: _Bone, parent_of: dict, edge_line: dict) -> FormatError:
        """The error for a bone the root does not reach: a cycle or a missing link."""
        seen = [bone.name]
        while seen[-1] in parent_of:
            above = parent_of[seen[-1]]
            if above in seen:
                cycle = " -> ".join(cut(name) for name in seen[seen.index(above) :] + [above])
                message = f"hierarchy has a cycle: {cut(cycle, 200)}"
                return self.error(edge_line[seen[-1]], message)
            seen.append(above)
        return self.error(
            bone.line, f"bone {shown(seen[-1])} is not connected to the root in the hierarchy"
        )

    def arrays(self, order, parent_of, by_name) -> Skeleton:
        scale = math.pi / 180.0 if self.units["angle"] == "deg" else 1.0
        count = len(order)
        index = {name: i for i, name in enumerate(order)}
        parent = np.array([-1] + [index[parent_of[name]] for name in order[1:]], dtype=np.intp)
        direction = np.zeros((count, 3))
        length = np.zeros(count)
        axis_angles = np.zeros((count, 3))
        axis_order = np.zeros((count, 3), dtype=np.intp)
        rotation_order = np.zeros((count, 3), dtype=np.intp)
        dof_mask = np.zeros((count, 3), dtype=bool)
        limits = np.tile(np.array([-np.inf, np.inf]), (count, 3, 1))
        dofs: list[tuple[str, ...]] = [self.root["order"]]
        dof_limits: list[tuple[tuple[float, float], ...]] = [()]
        axis_angles[0] = np.array(self.root["orientation"]) * scale
        axis_order[0] = self.root["axis"]
        rotation_order[0], dof_mask[0] = _rotation_order(self.root["order"])
        for i, name in enumerate(order[1:], start=1):
            bone = by_name[name]
            vector = np.array(bone.direction)
            largest = np.abs(vector).max()
            if largest == 0 and bone.length > 0:
                raise self.error(
                    bone.line, f"bone {shown(name)} has zero direction but length {bone.length}"
                )
            if 0 < largest < 1e-100:
                vector = vector / largest  # scaled up first, so the norm does not underflow
            direction[i] = vector / np.linalg.norm(vector) if largest > 0 else vector
            length[i] = bone.length
            axis_angles[i] = np.array(bone.axis) * scale
            axis_order[i] = bone.axis_order
            rotation_order[i], dof_mask[i] = _rotation_order(bone.dofs)
            dofs.append(bone.dofs)
            dof_limits.append(tuple(bone.limits))
            for dof, (low, high) in zip(bone.dofs[: len(bone.limits)], bone.limits, strict=True):
                if dof in ROTATION_DOFS:
                    limits[i, ROTATION_DOFS.index(dof)] = (low * scale, high * scale)
        axis = euler_to_matrix(axis_angles, axis_order)
        return Skeleton(
            name=self.meta["name"],
            bone_names=tuple(order),
            parent=parent,
            direction=direction,
            length=length,
            axis=axis,
            dofs=tuple(dofs),
            rotation_order=rotation_order,
            dof_mask=dof_mask,
            limits=limits,
            dof_limits=tuple(dof_limits),
            root_position=np.array(self.root["position"], dtype=np.float64),
            length_unit=float(self.units["length"]),
            unit_declared=True,
            mass_unit=float(self.units["mass"]),
            degrees=self.units["angle"] == "deg",
            version=self.meta["version"],
            documentation=self.meta["documentation"],
        )


def _rotation_order(dofs: tuple[str, ...]) -> tuple[list[int], list[bool]]:
    listed = [ROTATION_DOFS.index(d) for d in dofs if d in ROTATION_DOFS]
    mask = [axis in listed for axis in range(3)]
    return listed + [axis for axis in range(3) if axis not in listed], mask
