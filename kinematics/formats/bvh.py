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

The hierarchy is parsed and mapped in :mod:`kinematics.formats.bvh_hierarchy`.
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
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import Skeleton
from .bvh_hierarchy import HierarchyParser, build_skeleton
from .bvh_scan import BLANK, POWERS_OF_TEN, scan_rows
from .errors import FormatError, cut, shown
from .textfile import MAX_MAGNITUDE, decode_text, parse_float, read_bytes

_MOTION = re.compile(rb"^[ \t\r\x0b\x0c\x1c-\x1f]*MOTION[ \t\r\x0b\x0c\x1c-\x1f]*$", re.M | re.I)
_FRAMES = re.compile(r"\s*frames\s*:\s*(\S*)\s*", re.IGNORECASE)
_FRAME_TIME = re.compile(r"\s*frame\s+time\s*:\s*(\S*)\s*", re.IGNORECASE)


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
    root = HierarchyParser(path, head).parse(has_motion=found is not None)
    skeleton, columns = build_skeleton(root, Path(path).stem)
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
