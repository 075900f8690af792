"""Offscreen rendering through EGL: images without a display.

Used by ``kinematics-viewer --headless --screenshot OUT.png`` and by the render
tests.
"""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np
from PIL import Image

from ..model.paths import shader_directory
from ..model.state import ViewerState
from .frame import current_points, frame_camera, update_ik, upload_points
from .renderer import DEFAULT_SAMPLES, Renderer


def create_offscreen_context() -> moderngl.Context:
    """A standalone OpenGL 3.3+ context on EGL (needs no window or display)."""
    return moderngl.create_context(standalone=True, backend="egl", require=330)


def save_png(image: np.ndarray, path: str | Path) -> None:
    """Write an RGB image of shape (H, W, 3), uint8, to ``path`` as PNG."""
    Image.fromarray(image).save(path, format="PNG")


class OffscreenView:
    """A renderer drawing into an offscreen framebuffer that can be read back.

    Parameters
    ----------
    size : tuple of int
        Image width and height in pixels.
    ctx : moderngl.Context, optional
        Context to use; a new EGL context by default.
    samples : int, optional
        MSAA samples per pixel; the renderer's default if omitted.
    """

    def __init__(
        self,
        size: tuple[int, int],
        ctx: moderngl.Context | None = None,
        samples: int | None = None,
    ):
        self.ctx = ctx or create_offscreen_context()
        self.renderer = Renderer(self.ctx, shader_directory(), size, samples)
        self.target: moderngl.Framebuffer | None = None
        self.resize(size)

    @property
    def size(self) -> tuple[int, int]:
        """Image width and height in pixels."""
        return self.renderer.size

    def resize(self, size: tuple[int, int]) -> None:
        """Render at ``size`` (width, height) pixels from now on."""
        self.renderer.resize(size)
        if self.target is not None:
            for attachment in (*self.target.color_attachments, self.target.depth_attachment):
                if attachment is not None:
                    attachment.release()
            self.target.release()
        color = self.ctx.texture(self.renderer.size, 4)
        # Without MSAA the renderer draws straight into the target, which then needs depth.
        depth = None if self.renderer.samples else self.ctx.depth_renderbuffer(self.renderer.size)
        self.target = self.ctx.framebuffer(color_attachments=[color], depth_attachment=depth)

    def render(self, state: ViewerState) -> np.ndarray:
        """Draw the frame ``state`` shows.

        Returns
        -------
        image : ndarray of uint8, shape (H, W, 3)
            RGB, top row first.
        """
        upload_points(self.renderer, state, current_points(state))
        self.renderer.render(state.camera, self.target, state.display)
        width, height = self.size
        pixels = np.frombuffer(self.target.read(components=3), dtype=np.uint8)
        return pixels.reshape(height, width, 3)[::-1].copy()

    def release(self) -> None:
        """Free the GL context (also when it was passed in)."""
        self.ctx.release()


def screenshot(
    state: ViewerState, size: tuple[int, int], path: str | Path, samples: int | None = None
) -> None:
    """Render the frame ``state`` shows offscreen and save it as PNG.

    Parameters
    ----------
    state : ViewerState
        Scene, frame and display options; the camera is aimed at the character.
    size : tuple of int
        Width and height in pixels.
    path : str or Path
        Output PNG file.
    samples : int, optional
        MSAA samples per pixel; 4 if omitted (one image: quality over speed).
    """
    update_ik(state)
    frame_camera(state)
    view = OffscreenView(size, samples=DEFAULT_SAMPLES if samples is None else samples)
    try:
        save_png(view.render(state), path)
    finally:
        view.release()
