"""Render on demand: draw while something moves, wait for input when nothing does.

A frame is drawn while the motion plays, a target is dragged, a mouse button
is held, IK is still solving, a dialog is pending or ImGui still has queued
input to take, and for
:data:`SETTLE_FRAMES` frames after any input event or busy frame (ImGui
takes queued input one event per frame, and needs a frame to show hover and
release).
Otherwise the window waits for the next event instead of drawing identical
frames, so a paused, untouched viewer uses next to no CPU.
"""

from __future__ import annotations

from dataclasses import dataclass

SETTLE_FRAMES = 6
"""Frames drawn after the last input event or busy frame."""
IDLE_WAKE = 0.5
"""Seconds between wake-ups while idle (to notice a finished dialog or a closed window)."""


@dataclass
class FramePacer:
    """Counts input events and decides whether the next frame must be drawn.

    Attributes
    ----------
    events : int
        Input events seen since start (the window's GLFW callbacks add to it).
    settle : int
        Frames still to draw after the last event.
    waits : int
        Times the window waited for events instead of drawing.
    waited : float
        Seconds spent waiting since the last drawn frame.
    """

    events: int = 0
    settle: int = SETTLE_FRAMES
    waits: int = 0
    waited: float = 0.0
    _seen: int = 0

    def note_event(self, *_args) -> None:
        """A GLFW callback: some input arrived (the arguments are ignored)."""
        self.events += 1

    def must_draw(self, busy: bool) -> bool:
        """Whether to draw now: ``busy`` (something moves), or input since the last check."""
        if self.events != self._seen:
            self._seen = self.events
            self.settle = SETTLE_FRAMES
        return busy or self.settle > 0

    def drew(self, busy: bool) -> None:
        """A frame was drawn (``busy``: while something moved); the wait starts anew."""
        self.settle = SETTLE_FRAMES if busy else max(self.settle - 1, 0)
        self.waited = 0.0

    def waited_for(self, seconds: float) -> None:
        """The window waited ``seconds`` for events instead of drawing."""
        self.waits += 1
        self.waited += seconds
