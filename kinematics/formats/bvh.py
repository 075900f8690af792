"""Reading Biovision hierarchy (BVH) files onto the project's bone model.

A BVH file has a ``HIERARCHY`` of joints (``ROOT``, ``JOINT``, ``End Site``),
each with an ``OFFSET`` from its parent and ``CHANNELS`` (any of
``Xposition Yposition Zposition Xrotation Yrotation Zrotation``, in any
order), then a ``MOTION`` block: ``Frames: F``, ``Frame Time: T`` and one
line of channel values per frame. Its forward kinematics, with angles in
degrees::

    p_j = p_parent + G_parent · t_j      t_j = OFFSET_j, or the position channels
    G_j = G_parent · R_j                 R_j = R_c1 · R_c2 · R_c3 (first listed outermost)

A joint's position channels give its local translation in place of its
``OFFSET`` (a component with no channel keeps the ``OFFSET``'s value).

Mapping onto bones (``G_b = G_p · C_b · M_b · C_b^-1``, ``start_b = end_p``,
``end_b = start_b + G_b · direction_b · length_b``): every joint J becomes a
bone named J that starts at p_J, with ``C = I`` and J's rotation channels as
its rotational dofs, so ``G_b = G_J``. The dof list is the channel list with
the rotations taken in reverse order (translations keep their places): the
project lists the first-applied rotation first, BVH the outermost. A joint's
position channels become translation dofs.

- A joint whose only child is an ``End Site`` is a bone from J to the End
  Site (``end_site`` is set: the end point is called ``J_end``).
- A joint (not the root) whose children are all joints without position
  channels at the same ``OFFSET`` (one child, usually) is a bone from J to
  them; they start at its end.
- Any other joint (the root, whose bone has no length, and joints with
  several children at different offsets, such as Hips or Chest) is a bone
  of length 0 carrying J's rotation, and each child with a non-zero fixed
  offset hangs from a *helper* bone ``J>CHILD`` (``J>end`` for an End Site):
  a segment with no dofs along the offset, flagged in ``Skeleton.helper``.
  A child with position channels has the components of its ``OFFSET``
  without a channel in its helper, and its channels as translation dofs.

So chains and bone lists use the BVH joint names (``Chain(skeleton,
"LeftArm", "LeftHand")``: the effector point is the end of the LeftHand bone,
its child joint or End Site, or the LeftHand joint itself when it has several
children), and :func:`kinematics.joint_positions` gives every joint and End
Site in file order. The FK and IK kernels are the ones ASF skeletons use.

Reading decodes the text up to the rows only and takes one compiled pass
over the bytes of the ``MOTION`` rows (:mod:`kinematics.formats.bvh_scan`); on
anything irregular a careful line-by-line pass over the decoded text finds
the line and says what is wrong. Both accept exactly the same files and give
the same values (numbers at most ``MAX_MAGNITUDE`` in magnitude, as
everywhere).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import ROTATION_DOFS, TRANSLATION_DOFS, Skeleton
from .bvh_scan import BLANK, POWERS_OF_TEN, scan_rows
from .errors import FormatError, cut, shown
from .textfile import MAX_MAGNITUDE, decode_text, parse_float, read_bytes

CHANNELS = {
    f"{axis}{kind}": (kind[0], index)
    for kind in ("position", "rotation")
    for index, axis in enumerate("xyz")
}
"""Lower-case BVH channel name -> ("p" or "r", axis index)."""

_TOKEN = re.compile(r"[{}]|[^\s{}]+")
_MOTION = re.compile(rb"^[ \t\r\x0b\x0c\x1c-\x1f]*MOTION[ \t\r\x0b\x0c\x1c-\x1f]*$", re.M | re.I)
_FRAMES = re.compile(r"\s*frames\s*:\s*(\S*)\s*", re.IGNORECASE)
_FRAME_TIME = re.compile(r"\s*frame\s+time\s*:\s*(\S*)\s*", re.IGNORECASE)
_KEYWORDS = {"root", "joint", "end", "offset", "channels", "{", "}", "motion", "hierarchy"}


def read_bvh(path: str | Path) -> tuple[Skeleton, Motion]:
    """Read a BVH file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    skeleton : Skeleton
        Bones in file order (helpers before the child they lead to); see the
        module docstring for the mapping. Named after the file's stem.
    motion : Motion
        Angles in degrees, translations in file units, frames numbered from 1,
        ``frame_rate = 1 / frame_time`` and ``frame_time`` as the file gives it.

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` for malformed, truncated or inconsistent input.
    """
    data = read_bytes(path)
    if b"\n" not in data:  # lines end at CR (classic Mac OS): counted at CR
        data = data.replace(b"\r", b"\n")
    found = _MOTION.search(data)
    # The hierarchy is decoded, the rows are scanned as bytes; a NUL byte anywhere is
    # reported first, as in every text file.
    head = decode_text(path, data[: found.start()] if found and b"\0" not in data else data)
    root = _HierarchyParser(path, head).parse(has_motion=found is not None)
    skeleton, columns = _build_skeleton(root, Path(path).stem)
    motion_line = data.count(b"\n", 0, found.start()) + 1
    frames_line, frames, time_line, frame_time, body = _read_header(
        path, data, found.end(), motion_line, len(columns)
    )
    outputs = _fast_rows(skeleton, columns, data, body, frames)
    if outputs is None:
        outputs = _careful_rows(
            path, skeleton, columns, _rows_text(path, data, body), time_line, frames_line, frames
        )
    return skeleton, _motion(skeleton, outputs, frame_time)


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


class _HierarchyParser:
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


def _build_skeleton(root: _Node, name: str) -> tuple[Skeleton, np.ndarray]:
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
        root_position=rest[0].copy(),
        helper=np.array(bones.helper, dtype=bool),
        end_site=np.array(bones.end_site, dtype=bool),
        rest_translation=rest,
    )
    return skeleton, np.array(columns, dtype=np.intp).reshape(-1, 3)


def _read_header(
    path, data: bytes, offset: int, motion_line: int, width: int
) -> tuple[int, int, int, float, int]:
    """``Frames:`` and ``Frame Time:`` after the MOTION line, for rows of ``width`` values.

    Returns the line and value of ``Frames:``, the line and value (seconds)
    of ``Frame Time:``, and the offset in ``data`` where the rows begin (the
    LF ending the ``Frame Time`` line, or the end of the file).
    """
    header = []
    position, line = offset, motion_line
    while len(header) < 2:
        # ``position`` is at the LF ending line ``line`` (or at the end of the data).
        if position >= len(data):
            what = "'Frames: N'" if not header else "'Frame Time: SECONDS'"
            raise FormatError(path, line, f"file ends where {what} was expected (truncated?)")
        stop = data.find(b"\n", position + 1)
        stop = len(data) if stop < 0 else stop
        line += 1
        content = data[position + 1 : stop].strip()
        position = stop
        if content:
            header.append((line, content))
    decode_text(path, data[:position])
    (frames_line, frames_text), (time_line, time_text) = (
        (number, content.decode()) for number, content in header
    )
    match = _FRAMES.fullmatch(frames_text)
    if not match:
        raise FormatError(path, frames_line, f"expected 'Frames: N', got {shown(frames_text)}")
    if not (match.group(1).isascii() and match.group(1).isdigit()):
        raise FormatError(
            path,
            frames_line,
            f"Frames: needs a whole number of frames, got {shown(match.group(1))}",
        )
    frames = _declared_frames(path, frames_line, match.group(1), len(data) - position - 1, width)
    match = _FRAME_TIME.fullmatch(time_text)
    if not match:
        raise FormatError(
            path, time_line, f"expected 'Frame Time: SECONDS', got {shown(time_text)}"
        )
    frame_time = parse_float(match.group(1), path, time_line, "Frame Time")
    if frame_time <= 0:
        raise FormatError(
            path, time_line, f"Frame Time must be positive, got {shown(match.group(1))}"
        )
    if not math.isfinite(1.0 / frame_time):
        raise FormatError(
            path,
            time_line,
            f"Frame Time {shown(match.group(1))} is too small: its frame rate is not finite",
        )
    return frames_line, frames, time_line, frame_time, position


def _declared_frames(path, line: int, text: str, room: int, width: int) -> int:
    """The number of ``Frames:``, checked to fit in the ``room`` bytes after its header.

    A row of ``width`` values takes at least ``2 * width - 1`` bytes and an LF
    (but the last), so no allocation is ever larger than what the file holds.
    """
    if len(text) > 18:
        raise FormatError(path, line, f"Frames: {cut(text)} is more frames than the file holds")
    frames = int(text)
    most = (max(room, 0) + 1) // (2 * width) if width else 0
    if frames > most:
        raise FormatError(
            path,
            line,
            f"'Frames: {frames}' but the rest of the file holds at most {most} frame rows "
            f"of {width} values (file truncated?)",
        )
    return frames


def _fast_rows(
    skeleton: Skeleton, columns: np.ndarray, data: bytes, body: int, frames: int
) -> np.ndarray | None:
    """Motion arrays, shape (2, F, B * 3), by the compiled scanner; None when irregular.

    ``data[body:]`` are the rows. Numbers the scanner converts itself are below
    1e38 in magnitude; the others are converted by ``float`` and checked here.
    Besides the arrays, this takes 9 bytes a row (and never copies the file).
    """
    outputs = _blank_outputs(skeleton, columns, frames)
    field = np.ascontiguousarray(columns[:, 1])
    target = columns[:, 0] * 3 + columns[:, 2]
    status = np.zeros(frames, dtype=np.int8)
    line_start = np.zeros(frames, dtype=np.intp)
    # The scanner needs an LF at the end of what it scans: all up to the last LF in
    # place, then a copy of the last line with an LF added, if it has none.
    split = max(data.rfind(b"\n") + 1, body)
    found = scan_rows(
        np.frombuffer(data, dtype=np.uint8),
        body,
        split,
        0,
        field,
        target,
        outputs,
        status,
        line_start,
        BLANK,
        POWERS_OF_TEN,
    )
    last = found
    if found >= 0 and split < len(data):
        tail = np.frombuffer(data[split:] + b"\n", dtype=np.uint8)
        found = scan_rows(
            tail, 0, tail.size, found, field, target, outputs, status, line_start, BLANK,
            POWERS_OF_TEN,
        )  # fmt: skip
        line_start[last : max(found, last)] += split
    if found != frames:  # BAD, or too few rows
        return None
    for row in np.flatnonzero(status).tolist():
        start = int(line_start[row])
        stop = data.find(b"\n", start)
        # The scanner passed only ASCII here; str.split separates at the same bytes as
        # BLANK (0x1c-0x1f too, which bytes.split keeps in a token).
        try:
            values = [float(t) for t in data[start : stop if stop >= 0 else None].decode().split()]
        except ValueError:
            return None
        if len(values) != len(columns) or not all(abs(v) <= MAX_MAGNITUDE for v in values):
            return None
        outputs[field, row, target] = values
    return outputs


def _rows_text(path, data: bytes, body: int) -> str:
    """The text of ``data[body:]`` (decoded without copying the bytes first).

    Raises
    ------
    FormatError
        At the line of the first byte that is not UTF-8 text.
    """
    try:
        return str(memoryview(data)[body:], "utf-8")
    except UnicodeDecodeError as error:
        at = body + error.start
        line = data.count(b"\n", 0, at) + 1
        raise FormatError(path, line, f"byte 0x{data[at]:02x} is not UTF-8 text") from None


def _blank_outputs(skeleton: Skeleton, columns: np.ndarray, frames: int) -> np.ndarray:
    """Angles and translations, shape (2, F, B * 3), ready for the channels to be filled in.

    What no channel fills is zero, but the root position's components.
    """
    outputs = np.zeros((2, frames, skeleton.num_bones * 3))
    unset = np.ones(3, dtype=bool)
    unset[columns[(columns[:, 0] == 0) & (columns[:, 1] == 1), 2]] = False
    outputs[1][:, np.flatnonzero(unset)] = skeleton.root_position[unset]
    return outputs


def _careful_rows(
    path, skeleton, columns, body: str, time_line: int, frames_line: int, frames: int
) -> np.ndarray:
    """Parse the rows line by line, raising a located FormatError at the first problem.

    ``body`` starts with the LF that ends line ``time_line``. The lines are taken one at
    a time (no list of them), and the values go straight into the arrays.
    """
    width = len(columns)
    outputs = _blank_outputs(skeleton, columns, frames)
    field, target = columns[:, 1], columns[:, 0] * 3 + columns[:, 2]
    row, number, position, size = 0, time_line - 1, 0, len(body)
    while position <= size:
        stop = body.find("\n", position)
        stop = size if stop < 0 else stop
        line, position, number = body[position:stop], stop + 1, number + 1
        tokens = line.split()
        if not tokens:
            continue
        if row >= frames:
            raise FormatError(
                path,
                number,
                f"more frame rows than 'Frames: {frames}' at line {frames_line} says",
            )
        if len(tokens) != width:
            raise FormatError(
                path,
                number,
                f"frame row {row + 1} has {len(tokens)} values, expected {width} "
                "(one per channel of the hierarchy)",
            )
        outputs[field, row, target] = [
            parse_float(token, path, number, f"value {column + 1} of frame row {row + 1}")
            for column, token in enumerate(tokens)
        ]
        row += 1
    if row < frames:
        raise FormatError(
            path,
            frames_line,
            f"'Frames: {frames}' but {row} frame rows follow (file truncated?)",
        )
    return outputs


def _motion(skeleton: Skeleton, outputs: np.ndarray, frame_time: float) -> Motion:
    """The motion of the filled-in angle and translation arrays, shape (2, F, B * 3)."""
    frames, count = outputs.shape[1], skeleton.num_bones
    return Motion(
        outputs[0].reshape(frames, count, 3),
        outputs[1].reshape(frames, count, 3),
        np.zeros((frames, count)),
        degrees=True,
        frame_rate=1.0 / frame_time,
        first_frame=1,
        skeleton=skeleton,
        frame_time=frame_time,
    )
