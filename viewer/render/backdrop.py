"""The sky and the floor kept from one frame to the next while the view stands still.

While the camera, the window and the floor stay as they were (dragging an IK
target, turning a gizmo, stepping a paused motion in place), the backdrop is
the same image every frame. On a software rasterizer the floor's grid and the
sky are most of a frame's pixel work, so once the view has held still for two
frames they are drawn into an offscreen image, and the frames after that start
from a copy of it; only the skeleton, the markers and the shadow are drawn
again. A view that keeps moving (orbiting, playback with the camera following
the root) never pays for the copy.
"""

from __future__ import annotations

from collections.abc import Hashable

import moderngl


class Backdrop:
    """An offscreen image of the sky and floor, and the view it shows.

    Parameters
    ----------
    ctx : moderngl.Context
        The renderer's context.
    size : tuple of int
        Width and height in pixels, the renderer's.
    samples : int
        MSAA samples, the renderer's (0 for none).
    """

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], samples: int):
        self._color = ctx.renderbuffer(size, 4, samples=samples)
        self._depth = ctx.depth_renderbuffer(size, samples=samples)
        self.framebuffer = ctx.framebuffer(
            color_attachments=[self._color], depth_attachment=self._depth
        )
        # The copy's source: colour only, so that a blit never meets a depth
        # format it cannot convert (a window's depth buffer may carry stencil).
        self.colors = ctx.framebuffer(color_attachments=[self._color])
        self.view: Hashable | None = None  # what the image shows; None before the first
        self._last: Hashable | None = None  # the view asked for by the previous frame

    def plan(self, view: Hashable) -> str:
        """How this frame gets its backdrop, given everything the backdrop depends on.

        Returns ``"copy"`` when the image already shows ``view``, ``"cache"``
        when the previous frame asked for the same view (so it is worth drawing
        it into the image now, then copying), and ``"draw"`` otherwise (the
        floor and sky are drawn straight into the frame, as without a cache).
        """
        last, self._last = self._last, view
        if view == self.view:
            return "copy"
        if view == last:
            self.view = view
            return "cache"
        return "draw"

    def release(self) -> None:
        """Free the GL objects."""
        for item in (self.colors, self.framebuffer, self._color, self._depth):
            item.release()
