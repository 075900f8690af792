"""Where the panels go: docked to the window's left and right edges, sized to fit any window.

Pure arithmetic, no ImGui: the panels module asks :func:`dock` for each
panel's rectangle every frame, so the layout reflows when the window is
resized, and the window centres the 3D view in the width the panels leave.
"""

from __future__ import annotations

from dataclasses import dataclass

LEFT_WIDTH = (250.0, 340.0)
"""Narrowest and widest side panel, screen points at scale 1."""
RIGHT_WIDTH = (280.0, 380.0)
"""Narrowest and widest IK panel, screen points at scale 1."""
LEFT_SHARE = 0.3
RIGHT_SHARE = 0.34
"""Fractions of the window width each panel takes between its narrowest and widest."""
MIN_WINDOW = (800, 500)
"""The smallest window the layout is made for, screen points."""


@dataclass
class PanelState:
    """Which docked panels are open (a single click on a panel's title toggles it).

    Attributes
    ----------
    left_open : bool
        The "Kinematics viewer" panel (files, playback, view).
    right_open : bool
        The "Inverse kinematics" panel.
    help_open : bool
        The "Keys and mouse" window (F1).
    """

    left_open: bool = True
    right_open: bool = True
    help_open: bool = False


@dataclass(frozen=True)
class Rect:
    """A rectangle in window points, origin at the top left."""

    x: float
    y: float
    width: float
    height: float


def panel_width(window_width: float, side: str, scale: float = 1.0) -> float:
    """The width of the ``"left"`` or ``"right"`` panel for a window ``window_width`` wide."""
    low, high = LEFT_WIDTH if side == "left" else RIGHT_WIDTH
    share = LEFT_SHARE if side == "left" else RIGHT_SHARE
    return min(max(share * window_width, low * scale), high * scale)


def dock(
    side: str, window: tuple[float, float], is_open: bool, title_height: float, scale: float = 1.0
) -> Rect:
    """The rectangle of a panel docked at the ``"left"`` or ``"right"`` edge.

    Parameters
    ----------
    side : {"left", "right"}
    window : tuple of float
        Window width and height, screen points.
    is_open : bool
        An open panel takes the whole height (and scrolls); a closed one only its title.
    title_height : float
        Height of the panel's title row, screen points.
    scale : float
        The display's content scale.
    """
    width, height = window
    panel = panel_width(width, side, scale)
    x = 0.0 if side == "left" else width - panel
    return Rect(x, 0.0, panel, height if is_open else min(title_height, height))


def covered(side_rect: Rect, is_open: bool) -> float:
    """How much of the window's width a docked panel hides from the 3D view (0 when closed)."""
    return side_rect.width if is_open else 0.0
