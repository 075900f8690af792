"""Dear ImGui panels: plain functions drawing from and writing to the state.

No widget objects live between frames. A panel edits the state's data
directly; every action (an undoable command, a file, the camera, a dialog)
it asks for through the :class:`viewer.ui.requests.Requests` it returns, and
the window carries it out (the rule in :mod:`viewer.ui.requests`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from imgui_bundle import imgui

from ..model.figure import UP_AXES
from ..model.layout import Rect, covered, dock
from ..model.state import MAX_SPEED, MIN_SPEED, ViewerState
from .curves_panel import curves_section
from .edit_panel import edit_menu, edit_section
from .export_panel import export_section
from .requests import Requests
from .timeline_panel import timeline_section

if TYPE_CHECKING:
    import moderngl

VISIBLE_MOTIONS = 4
DOCKED_FLAGS = (
    imgui.WindowFlags_.no_title_bar
    | imgui.WindowFlags_.no_move
    | imgui.WindowFlags_.no_resize
    | imgui.WindowFlags_.no_collapse
    | imgui.WindowFlags_.no_saved_settings
)
TITLE_COLOR = imgui.ImVec4(0.16, 0.29, 0.48, 1.0)
ERROR_COLOR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
MUTED_COLOR = imgui.ImVec4(0.7, 0.75, 0.8, 1.0)


def button_width(label: str) -> float:
    """The width of a button showing ``label``, screen points."""
    return imgui.calc_text_size(label).x + 2 * imgui.get_style().frame_padding.x


def label_room(label: str) -> float:
    """The width to leave right of a widget for the label ``label``, screen points."""
    return imgui.calc_text_size(label).x + 2 * imgui.get_style().item_inner_spacing.x


def flow(label: str) -> None:
    """Put the next button of ``label`` on this line if it fits, else on the next line."""
    style = imgui.get_style()
    right = imgui.get_item_rect_max().x + style.item_spacing.x + button_width(label)
    edge = imgui.get_window_pos().x + imgui.get_window_width() - style.window_padding.x
    if right <= edge - style.scrollbar_size:
        imgui.same_line()


def show_message(state: ViewerState, place: str) -> None:
    """The message of ``place`` (see :data:`~viewer.model.state.PLACES`), wrapped, if any."""
    shown = state.messages.get(place)
    if shown is None:
        return
    imgui.push_style_color(imgui.Col_.text, ERROR_COLOR if shown.error else MUTED_COLOR)
    imgui.text_wrapped(shown.text)
    imgui.pop_style_color()


def begin_docked(
    title: str,
    side: str,
    is_open: bool,
    requests: Requests,
    menus: Callable[[], None] | None = None,
) -> bool:
    """Begin a panel docked at the window's ``side`` edge; returns its new open state.

    The panel's title is a header row: a single click opens or closes it. An
    open panel takes the whole window height and scrolls; a closed one shows
    only the title (under its menu bar, when ``menus`` draws one: it is
    called between ``begin_menu_bar`` and ``end_menu_bar``). Call
    ``imgui.end()`` after drawing the contents (only when the returned state
    is open). How much width the panel hides from the 3D view goes into ``requests``.
    """
    scale = imgui.get_style().font_scale_dpi
    io = imgui.get_io()
    window = (io.display_size.x, io.display_size.y)
    style = imgui.get_style()
    title_height = imgui.get_frame_height() + 2 * style.window_padding.y
    flags = DOCKED_FLAGS
    if menus is not None:
        title_height += imgui.get_frame_height()
        flags |= imgui.WindowFlags_.menu_bar
    rect = dock(side, window, is_open, title_height, scale)
    imgui.set_next_window_pos(imgui.ImVec2(rect.x, rect.y), imgui.Cond_.always)
    imgui.set_next_window_size(imgui.ImVec2(rect.width, rect.height), imgui.Cond_.always)
    # Opaque, but filled by the window (Requests.panel_rects), so ImGui draws no
    # background; the 3D view is not drawn under an open panel (Renderer.render's ``visible``).
    imgui.set_next_window_bg_alpha(0.0)
    requests.panel_rects.append(rect)
    imgui.begin(title, None, flags)
    if menus is not None and imgui.begin_menu_bar():
        menus()
        imgui.end_menu_bar()
    imgui.push_style_color(imgui.Col_.header, TITLE_COLOR)
    imgui.set_next_item_open(is_open, imgui.Cond_.always)
    now_open = imgui.collapsing_header(f"{title}##title")
    imgui.pop_style_color()
    requests.widget(f"{side}_title")
    width = covered(rect, now_open)
    if side == "left":
        requests.covered_left = width
    else:
        requests.covered_right = width
    if not now_open:
        imgui.end()
    return now_open


def fill_panels(target: moderngl.Framebuffer, rects: list[Rect], scale: float, height: int) -> None:
    """Clear the docked panels' rectangles to ImGui's window colour, before ImGui draws.

    Parameters
    ----------
    target : moderngl.Framebuffer
        What ImGui draws into next (the window's screen).
    rects : list of Rect
        :attr:`Requests.panel_rects`, window points, origin top left.
    scale : float
        Framebuffer pixels per window point.
    height : int
        The framebuffer's height in pixels.
    """
    color = imgui.get_style().color_(imgui.Col_.window_bg)
    for rect in rects:
        x, width = round(rect.x * scale), round(rect.width * scale)
        top, bottom = round(rect.y * scale), round((rect.y + rect.height) * scale)
        if width > 0 and bottom > top:
            viewport = (x, height - bottom, width, bottom - top)
            target.clear(color.x, color.y, color.z, 1.0, viewport=viewport)


def draw_panels(state: ViewerState) -> Requests:
    """Draw the side panel for this frame; returns what it asks the window to do."""
    requests = Requests()
    panels = state.panels
    panels.left_open = begin_docked(
        "Kinematics viewer",
        "left",
        panels.left_open,
        requests,
        lambda: (file_menu(state, requests), edit_menu(state, requests)),
    )
    if panels.left_open:
        files_panel(state, requests)
        playback_panel(state, requests)
        timeline_section(state, requests)
        edit_section(state, requests)
        curves_section(state, requests)
        view_panel(state, requests)
        stats_line(state)
        imgui.end()
    return requests


def file_menu(state: ViewerState, requests: Requests) -> None:
    """The menu bar's File menu: open, save, retarget, screenshot, quit (each also a button
    or key)."""
    opened = imgui.begin_menu("File")
    requests.widget("menu_file")
    if not opened:
        return
    if requests.widget("menu_open", imgui.menu_item_simple("Open ASF / AMC / BVH...")):
        requests.open_dialog = True
    saving = state.motion() is not None
    if requests.widget("menu_save", imgui.menu_item_simple("Save motion", None, False, saving)):
        requests.save_motion = True
    retargeting = imgui.menu_item_simple("Retarget onto...", None, False, saving)
    if requests.widget("menu_retarget", retargeting):
        requests.retarget_dialog = True
    if requests.widget("menu_screenshot", imgui.menu_item_simple("Screenshot", "F12")):
        requests.screenshot = True
    imgui.separator()
    if requests.widget("menu_quit", imgui.menu_item_simple("Quit", "Esc")):
        requests.quit = True
    imgui.end_menu()


def files_panel(state: ViewerState, requests: Requests) -> None:
    """Skeleton name, the motion list, the open button and the status line."""
    if not imgui.collapsing_header("Files", imgui.TreeNodeFlags_.default_open):
        return
    if requests.widget("open_files", imgui.button("Open ASF / AMC / BVH...")):
        requests.open_dialog = True
    flow("or drop them here")
    imgui.text_colored(MUTED_COLOR, "or drop them here")
    scene = state.scene
    if scene is None:
        imgui.text("Skeleton: none")
    else:
        count = len(scene.skeleton.visible_bones)
        kind = "joints" if scene.source == "bvh" else "bones"
        imgui.text_wrapped(f"Skeleton: {scene.name} ({count} {kind})")
        shown = state.messages.get("files")
        if scene.up_note and (shown is None or scene.up_note not in shown.text):
            # A Z-up file opened in the window: the open message does not say it.
            imgui.push_style_color(imgui.Col_.text, MUTED_COLOR)
            imgui.text_wrapped(scene.up_note)
            imgui.pop_style_color()
    rows = min(len(scene.motions), VISIBLE_MOTIONS) if scene else 0
    height = (
        rows * imgui.get_text_line_height_with_spacing() + imgui.get_style().frame_padding.y * 2
    )
    if rows and imgui.begin_list_box("##motions", imgui.ImVec2(-1, height)):
        for index, loaded in enumerate(scene.motions):
            label = f"{loaded.name}  ({loaded.motion.num_frames} frames)##{index}"
            if imgui.selectable(label, index == state.motion_index)[0]:
                state.select(index)
        imgui.end_list_box()
    retarget_row(state, requests)
    export_section(state, requests)
    show_message(state, "files")


def retarget_row(state: ViewerState, requests: Requests) -> None:
    """ "Retarget onto..." (a skeleton chosen in the file dialog) and the figures beside."""
    imgui.begin_disabled(state.motion() is None)
    if requests.widget("retarget", imgui.button("Retarget onto...")):
        requests.retarget_dialog = True
    imgui.end_disabled()
    if imgui.is_item_hovered(imgui.HoveredFlags_.allow_when_disabled):
        imgui.set_tooltip(
            "Play the selected motion on another skeleton (ASF or BVH): its bones paired by their "
            "names, its feet locked, shown beside the character (Ctrl+Z takes it away)"
        )
    for figure in state.scene.beside_of(state.motion()) if state.scene else ():
        imgui.text_colored(MUTED_COLOR, f"beside: {figure.name}")


def playback_panel(state: ViewerState, requests: Requests) -> None:
    """Play/pause, stepping, the frame slider (the file's frame numbers), speed and loop."""
    if not imgui.collapsing_header("Playback", imgui.TreeNodeFlags_.default_open):
        return
    playback, count = state.playback, state.num_frames()
    if imgui.button("|<"):
        playback.seek(0, count)
    imgui.same_line()
    if imgui.button("<"):
        playback.step(-1, count)
    imgui.same_line()
    if requests.widget("play", imgui.button("Pause" if playback.playing else "Play")):
        playback.toggle(count)
    imgui.same_line()
    if imgui.button(">"):
        playback.step(1, count)
    imgui.same_line()
    if imgui.button(">|"):
        playback.seek(count - 1, count)
    first, last = state.first_frame(), state.last_frame()
    changed, number = imgui.slider_int("Frame", state.frame_number(), first, last)
    requests.widget("frame")
    if changed:
        state.seek_number(number)
    rate = state.frame_rate()
    imgui.text_wrapped(f"frames {first}-{last}, t = {state.time():.2f} s, {rate:g} fps")
    changed, speed = imgui.slider_float(
        "Speed", playback.speed, MIN_SPEED, MAX_SPEED, "%.2fx", imgui.SliderFlags_.logarithmic
    )
    requests.widget("speed")
    if changed and math.isfinite(speed):  # "nan" typed after a Ctrl+click is ignored
        playback.speed = speed
    playback.loop = requests.widget("loop", imgui.checkbox("Loop", playback.loop))[1]


def view_panel(state: ViewerState, requests: Requests) -> None:
    """Display toggles, the files' up axis and camera buttons."""
    if not imgui.collapsing_header("View", imgui.TreeNodeFlags_.default_open):
        return
    if state.scene is not None:
        imgui.text("Up axis:")
        for axis in UP_AXES:
            imgui.same_line()
            chosen = requests.widget(
                f"up_{axis}", imgui.radio_button(f"{axis.upper()} up", state.scene.up == axis)
            )
            if chosen and state.scene.up != axis:
                requests.up = axis
        if imgui.is_item_hovered():
            imgui.set_tooltip("The files' vertical axis (Z for Blender and other Z-up exports)")
    display = state.display
    display.joints = imgui.checkbox("Joints", display.joints)[1]
    imgui.same_line()
    display.shadows = imgui.checkbox("Shadows", display.shadows)[1]
    imgui.same_line()
    display.grid = imgui.checkbox("Grid", display.grid)[1]
    display.follow_root = imgui.checkbox("Follow root", display.follow_root)[1]
    requests.frame_camera = imgui.button("Frame (F)")
    flow("Reset view")
    requests.reset_camera = imgui.button("Reset view")
    flow("Screenshot (F12)")
    requests.screenshot = requests.widget("screenshot", imgui.button("Screenshot (F12)"))
    flow("Keys and mouse (F1)")
    if requests.widget("help", imgui.button("Keys and mouse (F1)")):
        state.panels.help_open = not state.panels.help_open
    show_message(state, "view")


def help_window(state: ViewerState, requests: Requests) -> None:
    """The "Keys and mouse" window (F1): every shortcut and mouse action."""
    from .input import MOUSE_ACTIONS, SHORTCUTS

    if not state.panels.help_open:
        return
    display = imgui.get_io().display_size
    imgui.set_next_window_pos(
        imgui.ImVec2(display.x / 2, display.y / 2), imgui.Cond_.appearing, imgui.ImVec2(0.5, 0.5)
    )
    imgui.set_next_window_size_constraints(
        imgui.ImVec2(200, 100), imgui.ImVec2(display.x - 20, display.y - 20)
    )
    flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_saved_settings
    expanded, still_open = imgui.begin("Keys and mouse", True, flags)
    requests.window("help_window")
    if expanded:
        for title, rows in (("Keys", SHORTCUTS), ("Mouse", MOUSE_ACTIONS)):
            imgui.separator_text(title)
            if imgui.begin_table(f"##{title}", 2, imgui.TableFlags_.row_bg):
                for what, action in rows:
                    imgui.table_next_row()
                    imgui.table_next_column()
                    imgui.text(what)
                    imgui.table_next_column()
                    imgui.text(action)
                imgui.end_table()
    imgui.end()
    state.panels.help_open = bool(still_open)


def stats_line(state: ViewerState) -> None:
    """The frame-time readout."""
    imgui.separator()
    imgui.text(f"{state.stats.frame_ms:5.1f} ms   {state.stats.fps:5.0f} fps")
