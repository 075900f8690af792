"""What the panels and shortcut keys ask the window to do in a frame."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Requests:
    """Things the UI asked for this frame that the window carries out.

    Attributes
    ----------
    open_dialog : bool
        Show the file dialog.
    screenshot : bool
        Save the window's image to PNG.
    frame_camera : bool
        Aim the camera at the character.
    reset_camera : bool
        Default viewing angles, framing the character.
    quit : bool
        Close the window.
    covered_left : float
        How far from the window's left edge the side panel reaches, in
        screen points (0 when it is collapsed or not docked at the left), so
        the window can centre the scene in the area left free.
    covered_right : float
        How far from the window's right edge the IK panel reaches, in screen
        points (0 when it is not docked at the right).
    bake : bool
        Bake the IK targets into the bake range of the selected motion.
    save_motion : bool
        Save the selected motion (AMC or BVH by the save path's extension).
    up : {"y", "z"} or None
        Show the files with this vertical axis (and frame the character).
    open_paths : list of Path
        Files picked in the in-window browser, to open.
    undo, redo : bool
        Undo the selected motion's latest edit, or redo the latest undone one.
    answer : {"save", "discard", "cancel"} or None
        The reply to the unsaved-changes prompt.
    widgets : dict of str to list of float
        Rectangles ``[x, y, width, height]`` of named widgets, window points
        (for the trace, so scripts can click them).
    panel_rects : list of Rect
        The docked panels drawn this frame, window points. Their ImGui
        background is left transparent and the window fills these rectangles
        with the panel colour before ImGui draws: a clear costs a software
        rasterizer far less than a blended full-height quad.
    """

    open_dialog: bool = False
    screenshot: bool = False
    frame_camera: bool = False
    reset_camera: bool = False
    quit: bool = False
    covered_left: float = 0.0
    covered_right: float = 0.0
    bake: bool = False
    save_motion: bool = False
    up: str | None = None
    open_paths: list = field(default_factory=list)
    undo: bool = False
    redo: bool = False
    answer: str | None = None
    widgets: dict[str, list[float]] = field(default_factory=dict)
    panel_rects: list = field(default_factory=list)

    def widget(self, name: str, drawn=None):
        """Record the last ImGui item's rectangle under ``name``; return ``drawn`` unchanged.

        Wrap a widget call in it, ``changed = requests.widget("step", imgui.slider_float(...))``,
        so that the trace tells scripts where to click.
        """
        from imgui_bundle import imgui

        low, high = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.widgets[name] = [low.x, low.y, high.x - low.x, high.y - low.y]
        return drawn

    def window(self, name: str) -> None:
        """Record the current ImGui window's rectangle under ``name``."""
        from imgui_bundle import imgui

        low, size = imgui.get_window_pos(), imgui.get_window_size()
        self.widgets[name] = [low.x, low.y, size.x, size.y]
