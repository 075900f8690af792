"""A PNG figure of the IK parameter study, drawn with pillow.

Left panel: error against iteration (log error axis) for several step values.
Right panel: median iterations against epsilon (log epsilon axis), one line
per solver.
"""

from __future__ import annotations

import math
from pathlib import Path

from PIL import Image, ImageDraw

WIDTH, HEIGHT = 1100, 460
PANEL = 500
MARGIN = 60
COLOURS = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
)


def draw_study(path: str | Path, curves: dict, series: dict, title: str = "") -> None:
    """Write the two-panel study figure as a PNG.

    Parameters
    ----------
    path : str or Path
    curves : dict of float -> ndarray, shape (n + 1,)
        Error history (length units) per step value.
    series : dict of str -> list of (epsilon, iterations)
        Median iterations per epsilon, per solver.
    title : str
        Printed above the panels.
    """
    image = Image.new("RGB", (WIDTH, HEIGHT), "white")
    draw = ImageDraw.Draw(image)
    draw.text((MARGIN, 10), title, fill="black")
    left = (MARGIN, 40, MARGIN + PANEL, HEIGHT - MARGIN)
    right = (2 * MARGIN + PANEL, 40, 2 * MARGIN + 2 * PANEL - 20, HEIGHT - MARGIN)
    lines = {
        f"step {step:g}": [(i, e) for i, e in enumerate(errors) if e > 0]
        for step, errors in curves.items()
    }
    _panel(draw, left, lines, "iteration", "error (log)", log_x=False)
    points = {
        solver: [(e, n) for e, n in values if e > 0 and math.isfinite(n)]
        for solver, values in series.items()
    }
    _panel(draw, right, points, "epsilon (log)", "median iterations", log_x=True)
    image.save(path, format="PNG")


def _panel(
    draw: ImageDraw.ImageDraw, box, lines: dict, x_label: str, y_label: str, log_x: bool
) -> None:
    """Axes, ticks, polylines and a legend for one panel (error panel: log y)."""
    x0, y0, x1, y1 = box
    draw.rectangle(box, outline="black")
    draw.text((x0 + (x1 - x0) // 2 - 40, y1 + 25), x_label, fill="black")
    draw.text((x0, y0 - 14), y_label, fill="black")
    log_y = not log_x
    values = [point for line in lines.values() for point in line]
    if not values:
        draw.text((x0 + 10, y0 + 10), "no data", fill="black")
        return
    xs = [math.log10(x) if log_x else x for x, _ in values]
    ys = [math.log10(y) if log_y else y for _, y in values]
    low_x, high_x = min(xs), max(xs) if max(xs) > min(xs) else min(xs) + 1
    low_y, high_y = min(ys), max(ys) if max(ys) > min(ys) else min(ys) + 1

    def to_pixel(x: float, y: float) -> tuple[float, float]:
        x = math.log10(x) if log_x else x
        y = math.log10(y) if log_y else y
        return (
            x0 + 5 + (x - low_x) / (high_x - low_x) * (x1 - x0 - 10),
            y1 - 5 - (y - low_y) / (high_y - low_y) * (y1 - y0 - 10),
        )

    for fraction in (0.0, 0.5, 1.0):
        x_value = low_x + fraction * (high_x - low_x)
        y_value = low_y + fraction * (high_y - low_y)
        px, _ = to_pixel(10**x_value if log_x else x_value, 10**low_y if log_y else low_y)
        _, py = to_pixel(10**low_x if log_x else low_x, 10**y_value if log_y else y_value)
        draw.line((px, y1, px, y1 + 5), fill="black")
        draw.text((px - 15, y1 + 8), f"{10**x_value if log_x else x_value:.3g}", fill="black")
        draw.line((x0 - 5, py, x0, py), fill="black")
        draw.text((x0 - 55, py - 6), f"{10**y_value if log_y else y_value:.3g}", fill="black")
    for index, (name, line) in enumerate(lines.items()):
        colour = COLOURS[index % len(COLOURS)]
        pixels = [to_pixel(x, y) for x, y in line]
        if len(pixels) > 1:
            draw.line(pixels, fill=colour, width=2)
        for px, py in pixels if len(pixels) <= 20 else pixels[-1:]:
            draw.ellipse((px - 3, py - 3, px + 3, py + 3), fill=colour)
        draw.line(
            (x1 - 120, y0 + 14 + 16 * index, x1 - 100, y0 + 14 + 16 * index), fill=colour, width=3
        )
        draw.text((x1 - 95, y0 + 8 + 16 * index), name, fill="black")
