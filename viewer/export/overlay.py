"""Overlays drawn on exported frames: frame number and time, IK error, convergence plot.

Drawn with Pillow on the image read back from the renderer, so the window's
ImGui panels are not needed (and not shown) in a video.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..model.state import ViewerState

OVERLAYS = ("frame", "error", "plot")
"""Overlay names, as ``--overlay`` takes them (comma-separated)."""
TEXT_COLOR = (255, 255, 255)
SHADOW_COLOR = (0, 0, 0)
PLOT_BACKGROUND = (20, 26, 36)
PLOT_LINE = (90, 200, 255)
PLOT_EPSILON = (255, 200, 80)
PLOT_SHARE = 0.3  # of the image width and (in the same pixels) 0.6 of that in height
TEXT_SHARE = 1 / 28  # text height over image height


@dataclass(frozen=True)
class Overlays:
    """Which overlays to draw (all off by default).

    Attributes
    ----------
    frame : bool
        The motion file's frame number and the time in seconds, top left.
    error : bool
        Each target's distance from its effector (file units), below.
    plot : bool
        The last solve's error against iteration, log scale, bottom right.
    """

    frame: bool = False
    error: bool = False
    plot: bool = False

    @classmethod
    def parse(cls, text: str) -> Overlays:
        """``frame,error,plot`` (any of them, comma-separated).

        Raises
        ------
        ValueError
            For a name not in :data:`OVERLAYS`.
        """
        names = [name.strip() for name in text.split(",") if name.strip()]
        unknown = [name for name in names if name not in OVERLAYS]
        if unknown:
            raise ValueError(
                f"unknown overlay {unknown[0]!r}; the overlays are {', '.join(OVERLAYS)}"
            )
        return cls(**{name: True for name in names})

    def any(self) -> bool:
        """Whether anything is drawn."""
        return self.frame or self.error or self.plot


def draw_overlays(image: np.ndarray, state: ViewerState, overlays: Overlays) -> np.ndarray:
    """``image`` (RGB, (H, W, 3) uint8) with the chosen overlays of what ``state`` shows."""
    if not overlays.any():
        return image
    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    height = picture.height
    font = _font(max(round(height * TEXT_SHARE), 8))
    lines = []
    if overlays.frame:
        lines.append(f"frame {state.frame_number()}   {state.time():.2f} s")
    if overlays.error:
        lines += [_error_line(target) for target in state.ik.targets] or ["no IK targets"]
    y = margin = max(height // 60, 2)
    for line in lines:
        draw.text((margin + 1, y + 1), line, fill=SHADOW_COLOR, font=font)
        draw.text((margin, y), line, fill=TEXT_COLOR, font=font)
        y += round(font.size * 1.25) if hasattr(font, "size") else 12
    if overlays.plot and state.ik.last is not None:
        _plot(draw, picture.size, state.ik.last.errors, state.ik.options.epsilon, margin)
    return np.asarray(picture)


def _error_line(target) -> str:
    error = target.error()
    shown = "-" if error is None else f"{error:.4f}"
    return f"{target.name}  error {shown}"


def _font(size: int):
    """Pillow's bundled font at ``size`` pixels (the bitmap one on builds without FreeType)."""
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, ImportError, OSError):
        return ImageFont.load_default()


def _plot(
    draw: ImageDraw.ImageDraw,
    size: tuple[int, int],
    errors: np.ndarray,
    epsilon: float,
    margin: int,
) -> None:
    """The error of each iteration (log scale) and the epsilon line, in the bottom-right corner."""
    width = round(size[0] * PLOT_SHARE)
    height = round(width * 0.6)
    left, top = size[0] - width - margin, size[1] - height - margin
    draw.rectangle((left, top, left + width, top + height), fill=PLOT_BACKGROUND)
    values = np.log10(np.maximum(np.asarray(errors, dtype=float), 1e-12))
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return
    low = min(values.min(), np.log10(epsilon)) - 0.1
    high = max(values.max(), low + 1.0)

    def y_of(value: float) -> float:
        return top + height - 4 - (value - low) / (high - low) * (height - 8)

    epsilon_y = y_of(np.log10(epsilon))
    draw.line((left + 4, epsilon_y, left + width - 4, epsilon_y), fill=PLOT_EPSILON, width=1)
    x = left + 4 + np.linspace(0.0, width - 8, max(len(values), 2))[: len(values)]
    points = [(float(px), y_of(v)) for px, v in zip(x, values, strict=True)]
    if len(points) == 1:
        points.append((left + width - 4.0, points[0][1]))
    draw.line(points, fill=PLOT_LINE, width=2)
