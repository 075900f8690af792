"""Reading and writing Acclaim motion (AMC) files.

An AMC file has header lines (``#`` comments, ``:FULLY-SPECIFIED``,
``:DEGREES`` or ``:RADIANS``) followed by numbered frames, each a line with
the frame number and one line per bone: the bone name and the values of its
dofs in the order of the bone's ASF ``dof`` line (the root's ``order`` line).

Reading takes a fast path for the regular layout every capture tool writes
(the same bones in the same order in every frame): a compiled scanner reads
all frames in one pass. Anything irregular (bones in varying order, comments
between frames, or any error) goes to a careful line-by-line reader, which
also produces the located error messages.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .amc_scan import POWERS_OF_TEN, scan_frames
from .atomic import atomic_write_text
from .errors import FormatError
from .motion import CMU_FRAME_RATE, Motion, Posture
from .skeleton import ROTATION_DOFS, TRANSLATION_DOFS, Skeleton
from .textfile import parse_float, read_text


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
        Bones the file omits in every frame are zero.

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` for malformed input.
    """
    if not frame_rate > 0:
        raise ValueError(f"frame_rate must be positive, got {frame_rate}")
    text = read_text(path)
    first_number = _FRAME_LINE.search(text)
    body_offset = first_number.start() if first_number else len(text)
    degrees, body_start = _read_header(path, text[:body_offset].split("\n"), bool(first_number))
    layout = _Layout(skeleton)
    found = _fast_values(text[body_offset:], layout)
    if found is None:
        found = _careful_values(path, text.split("\n"), body_start, layout)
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
        with the shortest text that reads back to the same float.
    skeleton : Skeleton, optional
        Gives the bones and dof orders to write; by default the skeleton the
        motion or posture carries (set by :func:`read_amc` and ``Posture.rest``).

    Raises
    ------
    ValueError
        If neither ``skeleton`` nor ``motion.skeleton`` is given.
    """
    skeleton = skeleton if skeleton is not None else motion.skeleton
    if skeleton is None:
        raise ValueError("write_amc needs the skeleton: pass skeleton= (the motion has none)")
    if isinstance(motion, Posture):
        motion = Motion.from_postures([motion])
    layout = _Layout(skeleton)
    table = layout.table(motion)
    unit = ":DEGREES" if motion.degrees else ":RADIANS"
    out = [f"# written by kinematics for skeleton {skeleton.name}", ":FULLY-SPECIFIED", unit]
    for frame in range(motion.num_frames):
        out.append(str(motion.first_frame + frame))
        row = table[frame]
        for name, columns in zip(layout.names, layout.columns, strict=True):
            out.append(" ".join([name, *map(repr, row[columns].tolist())]))
    atomic_write_text(path, "\n".join(out) + "\n")


# A line holding only a frame number: where the header ends.
_FRAME_LINE = re.compile(r"^[ \t]*\d+[ \t]*\r?$", re.MULTILINE)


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
        translation[:, 0] = self.skeleton.root_position
        stretch = np.zeros((frames, count, 1))
        field, bone, component = self.targets()
        for kind, array in enumerate((angles, translation, stretch)):
            chosen = field == kind
            array[:, bone[chosen], component[chosen]] = values[:, chosen]
        return Motion(
            angles, translation, stretch[..., 0], degrees, frame_rate, first_frame, self.skeleton
        )

    def table(self, motion: Motion) -> np.ndarray:
        table = np.empty((motion.num_frames, self.width))
        field, bone, component = self.targets()
        arrays = (motion.angles, motion.translation, motion.stretch[..., None])
        for kind, array in enumerate(arrays):
            chosen = field == kind
            table[:, chosen] = array[:, bone[chosen], component[chosen]]
        return table


def _read_header(path, lines: list[str], has_frames: bool) -> tuple[bool, int]:
    """The angle unit and the index of the first frame-number line.

    ``lines`` is the text before the first line holding only a frame number,
    split at LF, so its last (empty) item stands for that line.
    """
    degrees = True
    for index, line in enumerate(lines):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        if text.startswith(":"):
            keyword = text.split()[0].upper()
            if keyword == ":RADIANS":
                degrees = False
            elif keyword == ":DEGREES":
                degrees = True
            elif keyword != ":FULLY-SPECIFIED":
                raise FormatError(
                    path, index + 1, f"unknown AMC header keyword {text.split()[0]!r}"
                )
            continue
        if not text.isdigit():
            raise FormatError(path, index + 1, f"expected a frame number, got {text.split()[0]!r}")
        return degrees, index
    if not has_frames:
        raise FormatError(path, None, "file has no frames")
    return degrees, len(lines) - 1


def _fast_values(body: str, layout: _Layout) -> tuple[int, np.ndarray] | None:
    """First frame number and all frames' values, shape (F, width); None if irregular.

    ``body`` starts at the first frame-number line. That frame's bone lines
    fix the layout every frame must repeat; the compiled scanner of
    :mod:`kinematics.amc_scan` then reads all frames.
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
    return (int(numbers[0]), values) if np.isfinite(values).all() else None


def _careful_values(path, lines: list[str], start: int, layout: _Layout) -> tuple[int, np.ndarray]:
    """Parse line by line, raising a located FormatError at the first problem."""
    rows: list[np.ndarray] = []
    seen: list[set[str]] = []
    first_frame = None
    row = None
    frame_line = 0
    for index in range(start, len(lines)):
        number = index + 1
        tokens = lines[index].split("#", 1)[0].split()
        if not tokens:
            continue
        head = tokens[0]
        if head.isdigit() and len(tokens) == 1:
            frame = int(head)
            expected = frame if first_frame is None else first_frame + len(rows)
            if frame != expected:
                raise FormatError(
                    path, number, f"frame number {frame} out of sequence (expected {expected})"
                )
            first_frame = frame if first_frame is None else first_frame
            row = np.full(layout.width, np.nan)
            rows.append(row)
            seen.append(set())
            frame_line = number
            continue
        if head.startswith(":"):
            raise FormatError(path, number, f"header keyword {head!r} after the first frame")
        if head not in layout.count:
            if head in layout.skeleton.bone_names:
                raise FormatError(
                    path, number, f"bone {head!r} has no dofs in the skeleton but has values here"
                )
            if head[0].isdigit() or head[0] in "+-.":
                raise FormatError(
                    path,
                    number,
                    f"expected a bone name or a frame number, got {lines[index].strip()!r}",
                )
            raise FormatError(path, number, f"unknown bone {head!r}")
        if head in seen[-1]:
            raise FormatError(
                path, number, f"bone {head!r} appears twice in frame starting at line {frame_line}"
            )
        count = layout.count[head]
        if len(tokens) - 1 != count:
            raise FormatError(
                path, number, f"bone {head!r} needs {count} values, got {len(tokens) - 1}"
            )
        offset = layout.offset[head]
        for k, token in enumerate(tokens[1:]):
            row[offset + k] = parse_float(token, path, number, f"dof {k + 1} of bone {head!r}")
        seen[-1].add(head)
    values = np.array(rows).reshape(len(rows), layout.width)
    present = [name for name in layout.names if any(name in s for s in seen)]
    for frame, names in enumerate(seen):
        missing = [name for name in present if name not in names]
        if missing:
            line = _frame_line(lines, start, frame)
            raise FormatError(
                path, line, f"frame {first_frame + frame} has no values for bone {missing[0]!r}"
            )
    values[np.isnan(values)] = 0.0
    return first_frame, values


def _frame_line(lines: list[str], start: int, frame: int) -> int:
    """Line number of the ``frame``-th frame-number line (0-based frame)."""
    found = -1
    for index in range(start, len(lines)):
        text = lines[index].split("#", 1)[0].split()
        if len(text) == 1 and text[0].isdigit():
            found += 1
            if found == frame:
                return index + 1
    return start + 1
