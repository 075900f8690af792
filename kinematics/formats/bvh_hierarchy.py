"""The HIERARCHY block of a BVH file: its joints parsed, then mapped onto bones.

Parsing and mapping keep explicit stacks, so a hierarchy of any depth reads in
linear time. The mapping is described in :mod:`kinematics.formats.bvh`;
:func:`parse_hierarchy` gives the joint tree and :func:`build_skeleton` the
skeleton with the BVH channel of each dof.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..core.skeleton import ROTATION_DOFS, TRANSLATION_DOFS, Skeleton
from .errors import FormatError, cut, shown
from .textfile import parse_float

CHANNELS = {
    f"{axis}{kind}": (kind[0], index)
    for kind in ("position", "rotation")
    for index, axis in enumerate("xyz")
}
"""Lower-case BVH channel name -> ("p" or "r", axis index)."""

_TOKEN = re.compile(r"[{}]|[^\s{}]+")
_KEYWORDS = {"root", "joint", "end", "offset", "channels", "{", "}", "motion", "hierarchy"}


@dataclass
class _Node:
    """A parsed joint or End Site."""

    name: str
    line: int
    end: bool = False
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    channels: list[tuple[str, int]] = field(default_factory=list)
    children: list[_Node] = field(default_factory=list)

    @property
    def moves(self) -> bool:
        """Whether the joint has position channels."""
        return any(kind == "p" for kind, _ in self.channels)

    def fixed_offset(self) -> np.ndarray:
        """The OFFSET without the components its position channels replace."""
        fixed = self.offset.copy()
        for kind, axis in self.channels:
            if kind == "p":
                fixed[axis] = 0.0
        return fixed


class HierarchyParser:
    """A pass over the tokens of the HIERARCHY part, with a stack of the open joints."""

    def __init__(self, path, head: str):
        self.path = path
        self.tokens = []
        for number, line in enumerate(head.split("\n"), start=1):
            # str.split separates at the same characters as the pattern's \s.
            words = _TOKEN.findall(line) if "{" in line or "}" in line else line.split()
            self.tokens.extend([(word, number) for word in words])
        self.position = 0
        self.last_line = max(1, head.count("\n") + (0 if head.endswith("\n") else 1))
        self.names: dict[str, int] = {}

    def error(self, line: int | None, message: str) -> FormatError:
        return FormatError(self.path, line, message)

    def peek(self) -> tuple[str, int] | None:
        return self.tokens[self.position] if self.position < len(self.tokens) else None

    def take(self, what: str) -> tuple[str, int]:
        token = self.peek()
        if token is None:
            raise self.error(self.last_line, f"file ends where {what} was expected (truncated?)")
        self.position += 1
        return token

    def expect(self, word: str, what: str) -> int:
        token, line = self.take(what)
        if token.lower() != word.lower():
            raise self.error(line, f"expected {what}, got {shown(token)}")
        return line

    def parse(self, has_motion: bool) -> _Node:
        if not self.tokens:
            raise self.error(None, "file has no HIERARCHY")
        self.expect("HIERARCHY", "'HIERARCHY' at the start of the file")
        line = self.expect("ROOT", "'ROOT'")
        root = self.joints(line)
        extra = self.peek()
        if extra is not None:
            token, at = extra
            if token.lower() == "root":
                raise self.error(at, "a second ROOT: only one skeleton per file is supported")
            if token == "}":
                raise self.error(at, "unmatched '}' (more closing than opening braces)")
            raise self.error(at, f"expected MOTION after the hierarchy, got {shown(token)}")
        if not has_motion:
            raise self.error(self.last_line, "no MOTION section after the hierarchy (truncated?)")
        return root

    def open_joint(self) -> tuple[_Node, int]:
        """The joint whose name comes next, and the line of its '{'."""
        name, at = self.take("a joint name")
        if name in "{}":
            raise self.error(at, f"expected a joint name, got {shown(name)}")
        brace = self.peek()
        if brace is not None and brace[0] != "{":
            raise self.error(
                brace[1], f"joint name must be one word followed by '{{', got {shown(brace[0])}"
            )
        if name in self.names:
            raise self.error(
                at, f"joint name {shown(name)} is defined twice (first at line {self.names[name]})"
            )
        self.names[name] = at
        return _Node(name, at), self.expect("{", f"'{{' after joint {cut(name)}")

    def joints(self, line: int) -> _Node:
        """The joint after ``ROOT`` at ``line`` with all below it, read with a stack of open joints.

        Iterative, so nesting depth is bounded by memory only, and linear in the tokens.
        """
        root, open_line = self.open_joint()
        # Each open joint: its node, the line of its '{', and whether OFFSET and CHANNELS came.
        stack = [(root, open_line, [False, False])]
        tokens, count = self.tokens, len(self.tokens)
        while stack:
            node, open_line, seen = stack[-1]
            if self.position >= count:
                self.take(f"'}}' closing joint {cut(node.name)} (opened at line {open_line})")
            token, at = tokens[self.position]
            self.position += 1
            if token == "}":
                if not seen[0]:
                    raise self.error(node.line, f"joint {cut(node.name)} has no OFFSET")
                stack.pop()
                continue
            word = token.lower()
            if word == "offset":
                if seen[0]:
                    raise self.error(at, f"joint {cut(node.name)} has two OFFSET lines")
                node.offset, seen[0] = self.offset(at), True
            elif word == "channels":
                if seen[1]:
                    raise self.error(at, f"joint {cut(node.name)} has two CHANNELS lines")
                node.channels, seen[1] = self.channels(at, node.name), True
            elif word == "joint":
                child, child_open = self.open_joint()
                node.children.append(child)
                stack.append((child, child_open, [False, False]))
            elif word == "end":
                node.children.append(self.end_site(at, node))
            elif word in ("root", "motion", "hierarchy"):
                raise self.error(
                    at,
                    f"{shown(token)} inside joint {cut(node.name)}: "
                    f"'{{' at line {open_line} is never closed",
                )
            elif token == "{":
                raise self.error(at, f"unexpected '{{' inside joint {cut(node.name)}")
            else:
                raise self.error(
                    at, f"expected OFFSET, CHANNELS, JOINT, End Site or '}}', got {shown(token)}"
                )
        return root

    def end_site(self, line: int, parent: _Node) -> _Node:
        self.expect("Site", "'Site' after 'End'")
        if any(child.end for child in parent.children):
            raise self.error(line, f"joint {cut(parent.name)} has two End Sites")
        node = _Node(f"{parent.name}_end", line, end=True)
        open_line = self.expect("{", "'{' after End Site")
        token, at = self.take("OFFSET of the End Site")
        if token.lower() != "offset":
            raise self.error(at, f"expected OFFSET in the End Site, got {shown(token)}")
        node.offset = self.offset(at)
        token, at = self.take(f"'}}' closing the End Site opened at line {open_line}")
        if token != "}":
            raise self.error(
                at,
                f"expected '}}' closing the End Site opened at line {open_line}, "
                f"got {shown(token)}",
            )
        return node

    def offset(self, line: int) -> np.ndarray:
        values = []
        for k in range(3):
            token, at = self.take("three OFFSET values")
            if token.lower() in _KEYWORDS:
                raise self.error(at, f"OFFSET needs 3 numbers, got {k}")
            values.append(parse_float(token, self.path, at, f"OFFSET value {k + 1}"))
        return np.array(values)

    def channels(self, line: int, joint: str) -> list[tuple[str, int]]:
        token, at = self.take("the number of channels")
        if not (token.isascii() and token.isdigit()):
            raise self.error(
                at, f"expected the number of channels after CHANNELS, got {shown(token)}"
            )
        digits = token.lstrip("0") or "0"
        if len(digits) > 1 or int(digits) > len(CHANNELS):
            raise self.error(
                at,
                f"CHANNELS of joint {cut(joint)} says {cut(token)}: a joint has at most 6 channels",
            )
        count = int(digits)
        listed: list[tuple[str, int]] = []
        names: list[str] = []
        for _ in range(count):
            token, at = self.take("a channel name")
            if token.lower() in _KEYWORDS:
                raise self.error(
                    line,
                    f"CHANNELS of joint {cut(joint)} says {count} but lists {len(listed)} names",
                )
            channel = CHANNELS.get(token.lower())
            if channel is None:
                raise self.error(
                    at,
                    f"unknown channel {shown(token)} (expected Xposition Yposition Zposition "
                    "Xrotation Yrotation Zrotation)",
                )
            if channel in listed:
                raise self.error(at, f"channel {cut(token)} listed twice for joint {cut(joint)}")
            listed.append(channel)
            names.append(token)
        after = self.peek()
        if after is not None and after[0].lower() in CHANNELS:
            extra = count
            while (
                self.position + extra - count < len(self.tokens)
                and self.tokens[self.position + extra - count][0].lower() in CHANNELS
            ):
                extra += 1
            raise self.error(
                line, f"CHANNELS of joint {cut(joint)} says {count} but lists {extra} names"
            )
        return listed


@dataclass
class _Bones:
    """Bone arrays being built, one list entry per bone."""

    names: list[str] = field(default_factory=list)
    parent: list[int] = field(default_factory=list)
    span: list[np.ndarray] = field(default_factory=list)
    dofs: list[tuple[str, ...]] = field(default_factory=list)
    helper: list[bool] = field(default_factory=list)
    end_site: list[bool] = field(default_factory=list)
    rest: list[np.ndarray] = field(default_factory=list)
    columns: list[tuple[int, str, int]] = field(default_factory=list)

    def add(self, name: str, parent: int, dofs=(), helper=False) -> int:
        self.names.append(name)
        self.parent.append(parent)
        self.span.append(np.zeros(3))
        self.dofs.append(tuple(dofs))
        self.helper.append(helper)
        self.end_site.append(False)
        self.rest.append(np.zeros(3))
        return len(self.names) - 1


def channels_to_dofs(channels: list[tuple[str, int]]) -> tuple[str, ...]:
    """Dof names of BVH channels: rotations reversed in their slots, translations in place.

    Parameters
    ----------
    channels : list of ("p" or "r", axis)
        In file order.

    Returns
    -------
    dofs : tuple of str
        Such as ``("tx", "ty", "tz", "ry", "rx", "rz")`` for ``Xposition
        Yposition Zposition Zrotation Xrotation Yrotation``. The mapping is
        its own inverse (see :func:`kinematics.formats.bvh_write.dofs_to_channels`).
    """
    rotations = [axis for kind, axis in channels if kind == "r"][::-1]
    dofs, taken = [], 0
    for kind, axis in channels:
        if kind == "r":
            dofs.append(ROTATION_DOFS[rotations[taken]])
            taken += 1
        else:
            dofs.append(TRANSLATION_DOFS[axis])
    return tuple(dofs)


def span_geometry(span: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions and lengths of bone vectors, shape (N, 3) -> (N, 3), (N,).

    Zero vectors give a zero direction. The writer checks its OFFSET text
    against this very computation, so that reading it back is exact.
    """
    length = np.sqrt(np.add.reduce(span * span, axis=1))
    direction = np.divide(span, length[:, None], out=np.zeros_like(span), where=length[:, None] > 0)
    return direction, length


def build_skeleton(root: _Node, name: str) -> tuple[Skeleton, np.ndarray]:
    """The skeleton of a parsed hierarchy, and the (bone, kind, axis) of each channel column."""
    bones = _Bones()
    columns: list[tuple[int, int, int]] = []

    # Depth first in file order, with an explicit stack (nesting is bounded by memory only).
    # An item: a node, the bone it hangs from, and the name of the joint whose helper bone
    # leads to it (None: no helper).
    stack: list[tuple[_Node, int, str | None]] = [(root, -1, None)]
    while stack:
        node, parent, via = stack.pop()
        if node.end:  # an End Site at the end of a helper
            helper = bones.add(f"{via}>end", parent, helper=True)
            bones.span[helper] = node.offset
            bones.end_site[helper] = True
            continue
        if via is not None:
            helper = bones.add(f"{via}>{node.name}", parent, helper=True)
            bones.span[helper] = node.fixed_offset()
            parent = helper
        bone = bones.add(node.name, parent, channels_to_dofs(node.channels))
        for kind, axis in node.channels:
            columns.append((bone, 0 if kind == "r" else 1, axis))
        if parent < 0:
            bones.rest[bone] = node.offset.copy()
        elif node.moves:
            bones.rest[bone] = node.offset - node.fixed_offset()
        kids = node.children
        joints = [kid for kid in kids if not kid.end]
        span = None
        if parent >= 0 and len(kids) == 1 and kids[0].end:
            span = kids[0].offset
            bones.end_site[bone] = True
        elif parent >= 0 and joints and len(joints) == len(kids):
            fixed = [kid.fixed_offset() for kid in joints]
            if not any(kid.moves for kid in joints) and all(
                np.array_equal(f, fixed[0]) for f in fixed
            ):
                span = fixed[0]
        if span is not None:
            bones.span[bone] = span
            stack.extend((kid, bone, None) for kid in reversed(joints))
            continue
        work = []
        for kid in kids:
            if kid.end or np.any(kid.fixed_offset() != 0.0):
                work.append((kid, bone, node.name))
            else:
                work.append((kid, bone, None))
        stack.extend(reversed(work))

    count = len(bones.names)
    direction, length = span_geometry(np.array(bones.span).reshape(count, 3))
    rotation_order = np.zeros((count, 3), dtype=np.intp)
    dof_mask = np.zeros((count, 3), dtype=bool)
    for b, dofs in enumerate(bones.dofs):
        listed = [ROTATION_DOFS.index(d) for d in dofs if d in ROTATION_DOFS]
        rotation_order[b] = listed + [a for a in range(3) if a not in listed]
        dof_mask[b, listed] = True
    rest = np.array(bones.rest).reshape(count, 3)
    position = root.fixed_offset()  # the ASF ``position``: the root channels are absolute
    skeleton = Skeleton(
        name=name,
        bone_names=tuple(bones.names),
        parent=np.array(bones.parent, dtype=np.intp),
        direction=direction,
        length=length,
        axis=np.tile(np.eye(3), (count, 1, 1)),
        dofs=tuple(bones.dofs),
        rotation_order=rotation_order,
        dof_mask=dof_mask,
        limits=np.tile(np.array([-np.inf, np.inf]), (count, 3, 1)),
        dof_limits=((),) * count,
        root_position=position,
        helper=np.array(bones.helper, dtype=bool),
        end_site=np.array(bones.end_site, dtype=bool),
        rest_translation=rest,
    )
    return skeleton, np.array(columns, dtype=np.intp).reshape(-1, 3)
