"""Ranges of frame numbers as people type them: ``FIRST:LAST[:STEP]`` or ``FRAME``.

Frame numbers are the motion file's own (an AMC's, a BVH's from 1), ``LAST``
included, unlike the 0-based indices of the Python API
(:attr:`kinematics.Motion.first_frame` turns one into the other).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .motion import Motion


@dataclass(frozen=True)
class FrameRange:
    """Frames ``first`` to ``last`` (AMC frame numbers, ``last`` included) every ``step``.

    ``None`` for ``first`` or ``last`` means the motion's first or last frame.
    """

    first: int | None = None
    last: int | None = None
    step: int = 1

    @classmethod
    def parse(cls, text: str) -> FrameRange:
        """The range ``FIRST:LAST[:STEP]`` or ``FRAME`` (AMC frame numbers) of ``text``.

        ``FIRST`` or ``LAST`` may be left out (``100:``, ``:50``); ``FRAME`` is
        the one frame ``FRAME:FRAME``.

        Raises
        ------
        ValueError
            Saying how the range is written, for text that is not one.
        """
        parts = [part.strip() for part in text.split(":")]
        if len(parts) > 3:
            raise ValueError(f"frames are written FIRST:LAST[:STEP], got {text!r}")
        try:
            numbers = [int(part) if part else None for part in parts]
        except ValueError:
            raise ValueError(
                f"frame numbers must be integers (FIRST:LAST[:STEP]), got {text!r}"
            ) from None
        if len(numbers) == 1:
            if numbers[0] is None:
                raise ValueError("--frames needs a frame number or FIRST:LAST[:STEP]")
            numbers = [numbers[0], numbers[0]]
        first, last, *rest = numbers
        step = rest[0] if rest and rest[0] is not None else 1
        if step < 1:
            raise ValueError(f"the frame step must be 1 or more, got {step}")
        return cls(first, last, step)

    def indices(self, motion: Motion, name: str) -> np.ndarray:
        """The 0-based frame indices into ``motion`` of the range.

        Parameters
        ----------
        motion : Motion
        name : str
            Where ``motion`` was read from, for the messages.

        Returns
        -------
        indices : ndarray of int, shape (N,)
            In order, ``first`` the first of them.

        Raises
        ------
        ValueError
            When a frame number is not in the motion, naming the motion's frames.
        """
        low = motion.first_frame
        high = motion.first_frame + motion.num_frames - 1
        first = low if self.first is None else self.first
        last = high if self.last is None else self.last
        for number in (first, last):
            if not low <= number <= high:
                raise ValueError(
                    f"--frames: frame {number} is not in {name}, which holds frames {low}..{high}"
                )
        if first > last:
            raise ValueError(f"--frames: the first frame {first} comes after the last {last}")
        return np.arange(first - low, last - low + 1, self.step)
