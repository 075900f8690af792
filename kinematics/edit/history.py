"""Undo and redo of edits to a motion, keeping only what each edit changed, no GL.

An editor's document is a motion and its :class:`~kinematics.edit.edits.Edits`
(keys and locks). Each step of the :class:`History` keeps, for the frames
and dofs an edit changed, the values on the other side of it (before the
edit while it can be undone, after it once undone), and the other side's
edits (small and immutable, shared, not copied). Undoing or redoing swaps
those values with the current ones, so both restore the arrays exactly, bit
for bit. An edit that changes the motion's shape or unit (loading another
motion) keeps the whole other motion.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core.motion import Motion
from .edits import Edits

ARRAYS = ("angles", "translation", "stretch")
"""The motion arrays a step patches."""


@dataclass(frozen=True, eq=False)
class Patch:
    """Values of some cells of one motion array, viewed as (F, X).

    Attributes
    ----------
    rows : ndarray of int, shape (R,)
        Frames, 0-based.
    columns : ndarray of int, shape (C,)
        Flat indices into a frame's values (for angles: ``3 * bone + axis``).
    values : ndarray, shape (R, C)
    """

    rows: np.ndarray
    columns: np.ndarray
    values: np.ndarray

    @property
    def nbytes(self) -> int:
        return self.rows.nbytes + self.columns.nbytes + self.values.nbytes


@dataclass(frozen=True, eq=False)
class Step:
    """One edit as the history keeps it: the other side's values of what it changed.

    Attributes
    ----------
    name : str
        What the edit was ("Lock feet", "Add key at 120"), for an Edit menu.
    patches : tuple of Patch or None
        One per array of :data:`ARRAYS`; None when ``motion`` is kept instead.
    motion : Motion or None
        The whole other motion, when the edit changed the shape or the unit.
    edits : Edits
        The other side's edits.
    """

    name: str
    patches: tuple[Patch, ...] | None
    motion: Motion | None
    edits: Edits

    @property
    def nbytes(self) -> int:
        """Bytes of the arrays this step holds."""
        held = sum(p.nbytes for p in self.patches) if self.patches is not None else 0
        if self.motion is not None:
            held += self.motion.nbytes
        return held + self.edits.nbytes


def _flat(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array, dtype=np.float64)
    return array.reshape(array.shape[0], -1)


def _same_layout(one: Motion, other: Motion) -> bool:
    return all(
        np.shape(getattr(one, name)) == np.shape(getattr(other, name)) for name in ARRAYS
    ) and (one.degrees, one.frame_rate, one.first_frame, one.frame_time) == (
        other.degrees,
        other.frame_rate,
        other.first_frame,
        other.frame_time,
    )


def make_step(name: str, kept: Motion, current: Motion, kept_edits: Edits) -> Step:
    """The step that turns ``current`` back into ``kept``, keeping only the cells that differ.

    Cells are compared bit for bit (so ``-0.0`` and ``0.0`` differ, and NaN equals itself).
    """
    if not _same_layout(kept, current):
        return Step(name, None, kept.copy(), kept_edits)
    patches = []
    for array in ARRAYS:
        old, new = _flat(getattr(kept, array)), _flat(getattr(current, array))
        differ = old.view(np.uint64) != new.view(np.uint64)
        rows = np.flatnonzero(differ.any(axis=1))
        columns = np.flatnonzero(differ.any(axis=0))
        patches.append(Patch(rows, columns, old[rows[:, None], columns]))
    return Step(name, tuple(patches), None, kept_edits)


def apply_step(step: Step, motion: Motion, edits: Edits) -> tuple[Motion, Edits, Step]:
    """``motion`` and ``edits`` with the step's values put back, and the step that reverses that.

    Returns
    -------
    motion : Motion
        A new motion; the input is not modified.
    edits : Edits
    reverse : Step
        Holding the values ``motion`` had in those cells, and ``edits``.
    """
    if step.patches is None:
        return step.motion.copy(), step.edits, Step(step.name, None, motion.copy(), edits)
    result = motion.copy()
    reverse = []
    for array, patch in zip(ARRAYS, step.patches, strict=True):
        flat = getattr(result, array).reshape(result.num_frames, -1)
        cells = patch.rows[:, None], patch.columns
        reverse.append(replace(patch, values=flat[cells].copy()))
        flat[cells] = patch.values
    return result, step.edits, Step(step.name, tuple(reverse), None, edits)


class History:
    """Undo and redo stacks of :class:`Step` objects for one document (a motion and its edits).

    Parameters
    ----------
    limit : int, optional
        Most bytes the steps may hold; the oldest steps are dropped beyond it.
    """

    def __init__(self, limit: int | None = None):
        self.limit = limit
        self._undo: list[Step] = []
        self._redo: list[Step] = []
        self._saved: int | None = 0  # steps done at the last save; None once out of reach

    def record(self, name: str, before: Motion, after: Motion, edits_before: Edits) -> Step:
        """Record an edit that turned ``before`` into ``after`` (the edits were ``edits_before``).

        Undoing it gives back ``before`` and ``edits_before``; a step that
        changes nothing is still recorded, under its name. The redo stack is
        cleared.
        """
        step = make_step(name, before, after, edits_before)
        self.clear_redo()
        self._undo.append(step)
        while self.limit is not None and self.nbytes > self.limit and len(self._undo) > 1:
            self.forget_oldest(1)
        return step

    def undo(self, motion: Motion, edits: Edits) -> tuple[Motion, Edits, str]:
        """The document before the last edit, and that edit's name (``IndexError`` if none)."""
        if not self._undo:
            raise IndexError("nothing to undo")
        motion, edits, reverse = apply_step(self._undo.pop(), motion, edits)
        self._redo.append(reverse)
        return motion, edits, reverse.name

    def redo(self, motion: Motion, edits: Edits) -> tuple[Motion, Edits, str]:
        """The document after the last undone edit, and its name (``IndexError`` if none)."""
        if not self._redo:
            raise IndexError("nothing to redo")
        motion, edits, reverse = apply_step(self._redo.pop(), motion, edits)
        self._undo.append(reverse)
        return motion, edits, reverse.name

    def clear_redo(self) -> None:
        """Drop the undone steps: an edit elsewhere (another motion's) came after them."""
        self._redo.clear()
        if self._saved is not None and self._saved > len(self._undo):
            self._saved = None

    def forget_oldest(self, count: int) -> None:
        """Drop the ``count`` oldest steps that can be undone (they can no longer be)."""
        count = min(max(count, 0), len(self._undo))
        del self._undo[:count]
        if self._saved is not None:
            self._saved = self._saved - count if self._saved >= count else None

    def mark_saved(self) -> None:
        """The document as it is now was saved (:attr:`at_saved` until it is edited)."""
        self._saved = len(self._undo)

    @property
    def at_saved(self) -> bool:
        """Whether undo and redo brought the document back to where it was last saved
        (or opened)."""
        return self._saved == len(self._undo)

    @property
    def undo_names(self) -> list[str]:
        """Names of the edits that can be undone, the most recent last."""
        return [step.name for step in self._undo]

    @property
    def redo_names(self) -> list[str]:
        """Names of the edits that can be redone, the next one last."""
        return [step.name for step in self._redo]

    @property
    def nbytes(self) -> int:
        """Bytes the steps hold."""
        return sum(step.nbytes for step in self._undo) + sum(step.nbytes for step in self._redo)
