"""The figure of the IK parameter study, drawn with matplotlib (Agg, no window).

Left panel: the distance to the target against iteration (log distance
axis), one line per step value. Right panel: the median iterations against
epsilon (log epsilon axis), one line per solver. Lines that overlap stay
visible: each series has its own marker, line style and a small sideways
shift on the page (the data are not changed).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..formats.atomic import atomic_write

PLOT_FORMATS = (".png", ".pdf", ".svg")
"""File name extensions :func:`draw_study` writes, each in its own format."""

SIZE = (11.0, 4.6)
"""Figure width and height, inches; 1100 x 460 pixels in PNG at :data:`DPI`."""

DPI = 100
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
LINE_STYLES = ("-", "--", "-.", ":")
SHIFT = 4.0
"""Sideways shift on the page between neighbouring series, points: equal values stay visible."""


def draw_study(
    path: str | Path,
    curves: dict,
    series: dict,
    title: str = "",
    epsilon: float | None = None,
) -> None:
    """Write the two-panel study figure; the format is ``path``'s extension.

    Parameters
    ----------
    path : str or Path
        Ends in one of :data:`PLOT_FORMATS`.
    curves : dict of float -> ndarray, shape (n + 1,)
        Distance to the target (file length units) before each iteration, per step value.
    series : dict of str -> list of (epsilon, iterations)
        Median iterations per epsilon (file length units), per solver.
    title : str
        Printed above the panels.
    epsilon : float, optional
        Convergence distance of the curves, drawn as a dashed line on the left panel.

    Raises
    ------
    ValueError
        For an extension not in :data:`PLOT_FORMATS`.
    OSError
        When the file cannot be written (naming ``path``).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # matplotlib only when drawn
    from matplotlib.figure import Figure

    extension = Path(path).suffix.lower()
    if extension not in PLOT_FORMATS:
        raise ValueError(f"{path}: a plot is written as {', '.join(PLOT_FORMATS)}")
    figure = Figure(figsize=SIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    errors, iterations = figure.subplots(1, 2)
    _error_panel(errors, curves, epsilon)
    _epsilon_panel(iterations, series)
    if title:
        figure.suptitle(title)
    with atomic_write(path, binary=True) as stream:
        figure.savefig(stream, format=extension[1:], dpi=DPI)


def _error_panel(axes, curves: dict, epsilon: float | None) -> None:
    """Distance to the target against iteration, log distance axis, one line per step."""
    from matplotlib.ticker import MaxNLocator

    axes.set_title("Error per iteration")
    axes.set_xlabel("iteration")
    axes.set_ylabel("error: distance to the target (file length units)")
    axes.set_yscale("log")
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    drawn = 0
    for index, (step, errors) in enumerate(curves.items()):
        points = [(i, e) for i, e in enumerate(errors) if math.isfinite(e) and e > 0]
        if not points:
            continue
        x, y = zip(*points, strict=True)
        (line,) = axes.plot(
            x, y, label=f"step {step:g}", markevery=max(1, len(points) // 12), **_style(index)
        )
        _shift(line, index, len(curves))
        drawn += 1
    if epsilon is not None and drawn:
        axes.axhline(epsilon, color="grey", linestyle=(0, (4, 3)), linewidth=1)
        axes.annotate(
            f"epsilon {epsilon:g}",
            (1.0, epsilon),
            xycoords=("axes fraction", "data"),
            xytext=(-4, -3),
            textcoords="offset points",
            ha="right",
            va="top",
            color="grey",
        )
    _finish(axes, drawn, "step")


def _epsilon_panel(axes, series: dict) -> None:
    """Median iterations against epsilon, log epsilon axis, one line per solver."""
    from matplotlib.ticker import MaxNLocator, NullLocator

    axes.set_title("Iterations to converge per epsilon")
    axes.set_xlabel("epsilon (file length units)")
    axes.set_ylabel("median iterations (reachable targets)")
    axes.set_xscale("log")
    epsilons = sorted({e for points in series.values() for e, n in points if e > 0})
    drawn = 0
    for index, (solver, points) in enumerate(series.items()):
        points = [(e, n) for e, n in points if e > 0 and math.isfinite(n)]
        if not points:
            continue
        x, y = zip(*points, strict=True)
        # One epsilon: a lone marker per solver, its value written in the legend.
        label = f"{solver}: {y[0]:g} iterations" if len(epsilons) == 1 else solver
        (line,) = axes.plot(x, y, label=label, **_style(index))
        _shift(line, index, len(series))
        drawn += 1
    if epsilons:
        axes.set_xticks(epsilons, [f"{e:g}" for e in epsilons])
        axes.xaxis.set_minor_locator(NullLocator())
        if len(epsilons) == 1:
            axes.set_xlim(epsilons[0] / 3, epsilons[0] * 3)
    axes.set_ylim(bottom=0)
    axes.yaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 2.5, 5, 10]))
    _finish(axes, drawn, "solver")


def _style(index: int) -> dict:
    """Marker, line style and transparency of the ``index``-th series of a panel.

    Open markers, each smaller than the one before, so that equal points nest.
    """
    return {
        "marker": MARKERS[index % len(MARKERS)],
        "linestyle": LINE_STYLES[index % len(LINE_STYLES)],
        "markersize": max(4.0, 10.0 - 1.5 * index),
        "markerfacecolor": "none",
        "markeredgewidth": 1.5,
        "linewidth": 1.6,
        "alpha": 0.85,
    }


def _shift(line, index: int, count: int) -> None:
    """Move series ``index`` of ``count`` sideways on the page (after the axes took its limits)."""
    from matplotlib.transforms import ScaledTranslation

    shift = (index - (count - 1) / 2) * SHIFT / 72
    axes = line.axes
    line.set_transform(axes.transData + ScaledTranslation(shift, 0, axes.figure.dpi_scale_trans))


def _finish(axes, drawn: int, legend_title: str) -> None:
    """Grid and legend, or a "no data" note for an empty panel."""
    axes.grid(True, which="major", alpha=0.3)
    if drawn:
        axes.legend(title=legend_title, fontsize="small")
    else:
        axes.text(0.5, 0.5, "no data", transform=axes.transAxes, ha="center", va="center")
