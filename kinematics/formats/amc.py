"""Reading and writing Acclaim motion (AMC) files.

An AMC file has header lines (``#`` comments, ``:FULLY-SPECIFIED``,
``:DEGREES`` or ``:RADIANS``) followed by numbered frames, each a line with
the frame number and one line per bone: the bone name and the values of its
dofs in the order of the bone's ASF ``dof`` line (the root's ``order`` line).

The root's values are an offset from the ASF ``:root position``, as the
Acclaim definition has it: the root starts at ``position`` plus its AMC
translation (``Skeleton.root_position`` plus the values; CMU files have
``position 0 0 0``). ``Motion.translation[:, 0]`` holds the sum, and
writing subtracts ``position`` again.

Reading takes a fast path for the regular layout every capture tool writes
(the same bones in the same order in every frame): a compiled scanner reads
all frames in one pass. Anything irregular (bones in varying order, comments
between frames, or any error) goes to a careful line-by-line reader, which
also produces the located error messages. The fast path only ever accepts a
subset of what the careful reader accepts, with the same result.

The header ends at the first line that is neither blank, a comment nor a
``:`` keyword; that line must be a frame number, and every line after it is
part of a frame (a bone line or the next frame number), never skipped. Frame
numbers are ASCII digits, consecutive, at most :data:`MAX_FRAME_NUMBER` (they
fit in int64). Encoding, line, token and number rules are those of
:mod:`kinematics.formats.textfile`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.motion import CMU_FRAME_RATE, Motion, Posture
from ..core.skeleton import ROTATION_DOFS, TRANSLATION_DOFS, Skeleton
from .amc_scan import POWERS_OF_TEN, scan_frames
from .atomic import atomic_write_text
from .errors import FormatError, shown
from .textfile import MAX_MAGNITUDE, line_tokens, lines, name_problem, parse_float, read_text

MAX_FRAME_NUMBER = 2**63 - 1
"""Largest frame number a file may hold (int64, as ``Motion.first_frame`` is used)."""


def read_amc(path: str | Path, skeleton: Skeleton, frame_rate: float = CMU_FRAME_RATE) -> Motion:
    """Read an AMC motion for ``skeleton``.

    Parameters
    ----------
    path : str or Path
    skeleton : Skeleton
        The skeleton whose bones and dof orders the file follows.
    frame_rate : float
        Frames per second; AMC files do not store it (CMU captures are 120 Hz).

    Returns
    -------
    motion : Motion
        Angles in the file's unit (``motion.degrees``), bones in skeleton order.
        Bones the file omits in every frame are zero. The root's translation
        is ``skeleton.root_position`` plus the file's values.

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` for malformed input.
    """
    if not frame_rate > 0:
        raise ValueError(f"frame_rate must be positive, got {frame_rate}")
    text = read_text(path)
    degrees, body_start, body_offset = _read_header(path, text)
    layout = _Layout(skeleton)
    found = _fast_values(text[body_offset:], layout)
    if found is None:
        found = _careful_values(path, lines(text), body_start, layout)
    first_frame, values = found
    return layout.motion(values, degrees, frame_rate, first_frame)


def write_amc(path: str | Path, motion: Motion | Posture, skeleton: Skeleton | None = None) -> None:
    """Write a motion or a single posture as AMC, atomically.

    Parameters
    ----------
    path : str or Path
        Target file; replaced only once the whole new content is on disk.
    motion : Motion or Posture
        A posture is written as a single frame numbered 1. Values are written
        with the shortest text that reads back to the same float; the root's
        translation less ``skeleton.root_position`` (the ASF ``position``).
    skeleton : Skeleton, optional
        Gives the bones and dof orders to write; by default the skeleton the
        motion or posture carries (set by :func:`read_amc` and ``Posture.rest``).

    Raises
    ------
    ValueError
        If neither ``skeleton`` nor ``motion.skeleton`` is given, or if the file
        would not read back: a bone name an AMC line cannot carry, a value that
        is not finite or exceeds ``MAX_MAGNITUDE``, or frame numbers outside
        0 ... ``MAX_FRAME_NUMBER``.
    """
    skeleton = skeleton if skeleton is not None else motion.skeleton
    if skeleton is None:
        raise ValueError("write_amc needs the skeleton: pass skeleton= (the motion has none)")
    if isinstance(motion, Posture):
        motion = Motion.from_postures([motion])
    layout = _Layout(skeleton)
    for name in layout.names:
        problem = name_problem(name)
        if problem:
            raise ValueError(f"bone name {shown(name)} {problem}: AMC cannot carry it")
    last = motion.first_frame + motion.num_frames - 1
    if not 0 <= motion.first_frame <= last <= MAX_FRAME_NUMBER:
        raise ValueError(f"frame numbers {motion.first_frame}..{last} outside 0..2**63-1")
    table = layout.table(motion)
    if not np.all(np.abs(table) <= MAX_MAGNITUDE):
        raise ValueError(f"values must be finite and at most {MAX_MAGNITUDE:g} in magnitude")
    unit = ":DEGREES" if motion.degrees else ":RADIANS"
    out = [f"# written by kinematics for skeleton {skeleton.name}", ":FULLY-SPECIFIED", unit]
    for frame in range(motion.num_frames):
        out.append(str(motion.first_frame + frame))
        row = table[frame]
        for name, columns in zip(layout.names, layout.columns, strict=True):
            out.append(" ".join([name, *map(repr, row[columns].tolist())]))
    atomic_write_text(path, "\n".join(out) + "\n")


class _Layout:
    """Where each bone's AMC values go in a flat per-frame row of all dofs."""

    def __init__(self, skeleton: Skeleton):
        self.skeleton = skeleton
        bones = [b for b in range(skeleton.num_bones) if skeleton.dofs[b]]
        self.bones = bones
        self.names = [skeleton.bone_names[b] for b in bones]
        self.count = {
            name: len(skeleton.dofs[b]) for name, b in zip(self.names, bones, strict=True)
        }
        self.offset = {}
        self.columns = []
        total = 0
        for name in self.names:
            self.offset[name] = total
            self.columns.append(np.arange(total, total + self.count[name]))
            total += self.count[name]
        self.width = total

    def targets(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each flat column: field (0 angles, 1 translation, 2 stretch), bone, component."""
        field, bone, component = [], [], []
        for b in self.bones:
            for dof in self.skeleton.dofs[b]:
                if dof in ROTATION_DOFS:
                    field.append(0)
                    component.append(ROTATION_DOFS.index(dof))
                elif dof in TRANSLATION_DOFS:
                    field.append(1)
                    component.append(TRANSLATION_DOFS.index(dof))
                else:
                    field.append(2)
                    component.append(0)
                bone.append(b)
        return np.array(field, int), np.array(bone, int), np.array(component, int)

    def motion(
        self, values: np.ndarray, degrees: bool, frame_rate: float, first_frame: int
    ) -> Motion:
        frames, count = values.shape[0], self.skeleton.num_bones
        angles = np.zeros((frames, count, 3))
        translation = np.zeros((frames, count, 3))
        stretch = np.zeros((frames, count, 1))
        field, bone, component = self.targets()
        for kind, array in enumerate((angles, translation, stretch)):
            chosen = field == kind
            array[:, bone[chosen], component[chosen]] = values[:, chosen]
        translation[:, 0] += self.skeleton.root_position
        return Motion(
            angles, translation, stretch[..., 0], degrees, frame_rate, first_frame, self.skeleton
        )

    def table(self, motion: Motion) -> np.ndarray:
        table = np.empty((motion.num_frames, self.width))
        field, bone, component = self.targets()
        translation = motion.translation.copy()
        translation[:, 0] -= self.skeleton.root_position
        arrays = (motion.angles, translation, motion.stretch[..., None])
        for kind, array in enumerate(arrays):
            chosen = field == kind
            table[:, chosen] = array[:, bone[chosen], component[chosen]]
        return table


def _read_header(path, text: str) -> tuple[bool, int, int]:
    """The angle unit, and the line index and text offset of the first frame line.

    Walks the lines from the top without splitting the whole text: the header
    is blank lines, comments and keywords; the first other line must hold a
    frame number alone.
    """
    degrees = True
    offset, index = 0, 0
    while offset < len(text):
        end = text.find("\n", offset)
        end = len(text) if end < 0 else end
        words = line_tokens(text[offset:end])
        if words and words[0].startswith(":"):
            keyword = words[0].upper()
            if keyword in (":RADIANS", ":DEGREES"):
                degrees = keyword == ":DEGREES"
            elif keyword != ":FULLY-SPECIFIED":
                raise FormatError(path, index + 1, f"unknown AMC header keyword {shown(words[0])}")
        elif words:
            if not _is_frame_line(words):
                raise FormatError(
                    path, index + 1, f"expected a frame number, got {shown(' '.join(words))}"
                )
            return degrees, index, offset
        offset, index = end + 1, index + 1
    raise FormatError(path, None, "file has no frames")


def _is_frame_line(words: list[str]) -> bool:
    """Whether a line's tokens are a frame number alone (ASCII digits only)."""
    return len(words) == 1 and words[0].isascii() and words[0].isdigit()


def _frame_number(path, line: int, token: str) -> int:
    """The value of a frame-number token of ASCII digits; FormatError beyond int64."""
    digits = token.lstrip("0") or "0"
    if len(digits) > len(str(MAX_FRAME_NUMBER)) or int(digits) > MAX_FRAME_NUMBER:
        raise FormatError(
            path, line, f"frame number {shown(token)} exceeds {MAX_FRAME_NUMBER} (int64)"
        )
    return int(digits)


def _fast_values(body: str, layout: _Layout) -> tuple[int, np.ndarray] | None:
    """First frame number and all frames' values, shape (F, width); None if irregular.

    ``body`` starts at the first frame-number line. That frame's bone lines
    fix the layout every frame must repeat; the compiled scanner of
    :mod:`kinematics.formats.amc_scan` then reads all frames.
    """
    first = []
    for line in body.split("\n", len(layout.names) + 2)[1:]:
        name = line.split(None, 1)[0] if line.strip() else ""
        if not name or not name[0].isalpha():
            break
        first.append(name)
    if sorted(first) != sorted(layout.names):
        return None
    raw = body.encode()
    data = np.frombuffer(raw, dtype=np.uint8)
    encoded = [name.encode() for name in first]
    frames_max = raw.count(b"\n") // (len(first) + 1) + 1
    values = np.empty((frames_max, layout.width))
    numbers = np.empty(frames_max, dtype=np.int64)
    fallback = np.empty((frames_max * layout.width, 3), dtype=np.int64)
    frames, pending = scan_frames(
        data,
        np.frombuffer(b"".join(encoded), dtype=np.uint8),
        np.cumsum([0] + [len(name) for name in encoded]),
        np.array([layout.count[name] for name in first]),
        np.array([layout.offset[name] for name in first]),
        values,
        numbers,
        fallback,
        POWERS_OF_TEN,
    )
    if frames <= 0 or not np.array_equal(numbers[:frames], numbers[0] + np.arange(frames)):
        return None
    flat = values.reshape(-1)
    for begin, stop, index in fallback[:pending].tolist():
        flat[index] = float(data[begin:stop].tobytes())
    values = values[:frames]
    return (int(numbers[0]), values) if np.all(np.abs(values) <= MAX_MAGNITUDE) else None


def _careful_values(path, lines: list[str], start: int, layout: _Layout) -> tuple[int, np.ndarray]:
    """Parse line by line from the first frame line, raising a located FormatError."""
    rows: list[np.ndarray] = []
    seen: list[set[str]] = []
    frame_lines: list[int] = []
    first_frame = 0
    for index in range(start, len(lines)):
        number = index + 1
        words = line_tokens(lines[index])
        if not words:
            continue
        head = words[0]
        if _is_frame_line(words):
            frame = _frame_number(path, number, head)
            expected = first_frame + len(rows) if rows else frame
            if frame != expected:
                raise FormatError(
                    path, number, f"frame number {frame} out of sequence (expected {expected})"
                )
            first_frame = first_frame if rows else frame
            row = np.full(layout.width, np.nan)
            rows.append(row)
            seen.append(set())
            frame_lines.append(number)
            continue
        if head.startswith(":"):
            raise FormatError(path, number, f"header keyword {shown(head)} after the first frame")
        if head not in layout.count:
            if head in layout.skeleton.bone_names:
                raise FormatError(
                    path,
                    number,
                    f"bone {shown(head)} has no dofs in the skeleton but has values here",
                )
            if head[0].isdigit() or head[0] in "+-.":
                raise FormatError(
                    path,
                    number,
                    f"expected a bone name or a frame number, got {shown(' '.join(words))}",
                )
            raise FormatError(path, number, f"unknown bone {shown(head)}")
        if head in seen[-1]:
            raise FormatError(
                path,
                number,
                f"bone {shown(head)} appears twice in frame starting at line {frame_lines[-1]}",
            )
        count = layout.count[head]
        if len(words) - 1 != count:
            raise FormatError(
                path, number, f"bone {shown(head)} needs {count} values, got {len(words) - 1}"
            )
        offset = layout.offset[head]
        for k, token in enumerate(words[1:]):
            row[offset + k] = parse_float(token, path, number, f"dof {k + 1} of bone {shown(head)}")
        seen[-1].add(head)
    values = np.array(rows).reshape(len(rows), layout.width)
    present = [name for name in layout.names if any(name in s for s in seen)]
    for frame, names in enumerate(seen):
        missing = [name for name in present if name not in names]
        if missing:
            raise FormatError(
                path,
                frame_lines[frame],
                f"frame {first_frame + frame} has no values for bone {shown(missing[0])}",
            )
    values[np.isnan(values)] = 0.0
    return first_frame, values
