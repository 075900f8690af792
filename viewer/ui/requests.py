"""What the panels and shortcut keys ask the window to do in a frame.

One rule for the UI modules (panels, shortcut keys, mouse): they write the
state's own data directly (a field, a selection, the playback clock, a
target's position while it is dragged, with the drag's gesture on the
history so that it becomes one undoable step); every action (an undoable
command, opening or saving files, baking, locking the feet, exporting,
anything of the window or the camera) they ask for here, and the window
(:mod:`viewer.window`) carries it out after the panels are drawn.
"""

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
    retarget_dialog : bool
        Show the file dialog choosing a skeleton to retarget the selected motion onto.
    retarget_paths : list of Path
        The skeleton picked in the in-window browser to retarget onto.
    undo, redo : bool
        Undo the latest edit, or redo the latest undone one.
    history_step : int or None
        Undo or redo until this many steps are done (a step of the history clicked).
    key_pose : bool
        Key the shown posture at the shown frame.
    move_key : tuple of int or None
        ``(frame, number)``: move the key at ``frame`` (0-based) to the file's frame ``number``.
    delete_key : int or None
        Delete the key at this frame (0-based).
    detect_contacts, lock_feet, cancel_lock : bool
        Detect the feet's contacts; lock the feet on them; cancel the running lock.
    add_chain : str or None
        ``BASE:EFFECTOR`` (optionally ``@REFERENCE``): add the chain with its target.
    remove_target : int or None
        Remove the target with this index and its chain.
    reset_posture : bool
        Put the IK posture back to the shown frame's.
    reference, orientation : tuple of (int, str) or None
        ``(index, choice)``: keep target ``index`` in the world or with the
        character; give it this orientation.
    to_effector : int or None
        Move target ``index`` onto its effector.
    priority : tuple of (int, int) or None
        ``(index, priority)``: give target ``index`` this priority.
    toggle_pin : str or None
        Pin this bone where it is shown, or unpin it.
    remove_pin : int or None
        Unpin the pin with this index.
    export_start, export_cancel : bool
        Start the export the form describes; cancel the running export.
    answer : {"save", "discard", "cancel"} or None
        The reply to the unsaved-changes prompt.
    recovery : {"recover", "discard"} or None
        The reply to the recovery prompt (the edits a killed viewer left).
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
    retarget_dialog: bool = False
    retarget_paths: list = field(default_factory=list)
    undo: bool = False
    redo: bool = False
    history_step: int | None = None
    key_pose: bool = False
    move_key: tuple[int, int] | None = None
    delete_key: int | None = None
    detect_contacts: bool = False
    lock_feet: bool = False
    cancel_lock: bool = False
    add_chain: str | None = None
    remove_target: int | None = None
    reset_posture: bool = False
    reference: tuple[int, str] | None = None
    orientation: tuple[int, str] | None = None
    to_effector: int | None = None
    priority: tuple[int, int] | None = None
    toggle_pin: str | None = None
    remove_pin: int | None = None
    export_start: bool = False
    export_cancel: bool = False
    answer: str | None = None
    recovery: str | None = None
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
