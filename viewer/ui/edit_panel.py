"""The Edit section of the side panel: undo and redo, the history, keys and feet.

Plain ImGui functions over the state; the operations they ask for (:class:`Requests`)
are in :mod:`viewer.edit.motion_document` and :mod:`viewer.edit.undo`.
"""

from __future__ import annotations

import math

from imgui_bundle import imgui

from ..model.edit_controls import MAX_FALLOFF
from ..model.state import ViewerState
from .requests import Requests

MUTED_COLOR = imgui.ImVec4(0.7, 0.75, 0.8, 1.0)
HISTORY_ROWS = 5
MENU_STEPS = 20  # steps listed in the Edit menu on each side of now
"""Rows of the history list shown before it scrolls."""


def edit_section(state: ViewerState, requests: Requests) -> None:
    """Undo and redo buttons naming their step, the history list, keys and feet."""
    if not imgui.collapsing_header("Edit", imgui.TreeNodeFlags_.default_open):
        return
    history = state.history
    undo_names, redo_names = history.undo_names, history.redo_names
    imgui.begin_disabled(not undo_names)
    label = f"Undo {undo_names[-1]}" if undo_names else "Undo"
    if requests.widget("undo", imgui.button(f"{label}##undo")):
        requests.undo = True
    imgui.end_disabled()
    imgui.begin_disabled(not redo_names)
    label = f"Redo {redo_names[-1]}" if redo_names else "Redo"
    if requests.widget("redo", imgui.button(f"{label}##redo")):
        requests.redo = True
    imgui.end_disabled()
    history_list(state, requests)
    loaded = state.motion()
    if loaded is None:
        imgui.text_colored(MUTED_COLOR, "open a motion to key and lock it")
    else:
        keys_part(state, requests, loaded)
        feet_part(state, requests)
    message = state.messages.get("edit")
    if message is not None:
        color = imgui.ImVec4(1.0, 0.45, 0.4, 1.0) if message.error else MUTED_COLOR
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(color, message.text)
        imgui.pop_text_wrap_pos()


def edit_menu(state: ViewerState, requests: Requests) -> None:
    """The menu bar's Edit menu: undo and redo naming their step, then every step.

    Choosing a step undoes or redoes up to it, as in the history list
    (items ``menu_undo``, ``menu_redo`` and ``menu_history_N`` in the trace's widgets).
    """
    opened = imgui.begin_menu("Edit")
    requests.widget("menu_edit")
    if not opened:
        return
    undo_names, redo_names = state.history.undo_names, state.history.redo_names
    label = f"Undo {undo_names[-1]}" if undo_names else "Undo"
    if requests.widget(
        "menu_undo", imgui.menu_item_simple(label, "Ctrl+Z", False, bool(undo_names))
    ):
        requests.undo = True
    label = f"Redo {redo_names[-1]}" if redo_names else "Redo"
    shortcut = "Ctrl+Shift+Z"
    if requests.widget(
        "menu_redo", imgui.menu_item_simple(label, shortcut, False, bool(redo_names))
    ):
        requests.redo = True
    chosen = None
    if undo_names or redo_names:
        imgui.separator()
    latest = len(undo_names) - 1
    first = max(len(undo_names) - MENU_STEPS, 0)  # the steps nearest to now, either way
    for row in range(first, len(undo_names)):
        clicked = imgui.menu_item_simple(f"{undo_names[row]}##{row}", None, row == latest)
        if requests.widget(f"menu_history_{row}", clicked):
            chosen = row + 1
    undone = list(reversed(redo_names))[:MENU_STEPS]
    for row, name in enumerate(undone, start=len(undo_names)):
        clicked = imgui.menu_item_simple(f"(undone) {name}##{row}")
        if requests.widget(f"menu_history_{row}", clicked):
            chosen = row + 1
    imgui.end_menu()
    if chosen is not None:
        requests.history_step = chosen


def history_list(state: ViewerState, requests: Requests) -> None:
    """The steps done (oldest first, the latest highlighted) and, greyed, those undone.

    Clicking a step undoes or redoes up to it (rows ``history_N`` in the trace's widgets).
    """
    undo_names, redo_names = state.history.undo_names, state.history.redo_names
    if not undo_names and not redo_names:
        imgui.text_colored(MUTED_COLOR, "no edits yet")
        return
    rows = min(len(undo_names) + len(redo_names), HISTORY_ROWS)
    height = (
        rows * imgui.get_text_line_height_with_spacing() + imgui.get_style().frame_padding.y * 2
    )
    chosen = None
    if imgui.begin_list_box("##history", imgui.ImVec2(-1, height)):
        latest = len(undo_names) - 1
        for row, name in enumerate(undo_names):
            if requests.widget(f"history_{row}", imgui.selectable(f"{name}##{row}", row == latest))[
                0
            ]:
                chosen = row + 1
        for row, name in enumerate(reversed(redo_names), start=len(undo_names)):
            imgui.push_style_color(imgui.Col_.text, MUTED_COLOR)
            clicked = imgui.selectable(f"(undone) {name}##{row}", False)[0]
            imgui.pop_style_color()
            if requests.widget(f"history_{row}", clicked):
                chosen = row + 1
        if not redo_names:
            imgui.set_scroll_here_y(1.0)  # the latest step in view
        imgui.end_list_box()
    if chosen is not None:
        requests.history_step = chosen


def keys_part(state: ViewerState, requests: Requests, loaded) -> None:
    """ "Key this pose" with its falloff, and the selected key's frame and Delete."""
    controls = state.edit
    imgui.separator_text("Keys")
    if requests.widget("key_pose", imgui.button("Key this pose")):
        requests.key_pose = True
    imgui.same_line()
    imgui.set_next_item_width(-60)
    changed, falloff = imgui.slider_int("Falloff", controls.falloff, 0, MAX_FALLOFF)
    requests.widget("falloff")
    if changed:
        controls.falloff = max(int(falloff), 0)
    keys = loaded.edits.keys
    first = loaded.motion.first_frame
    if not len(keys):
        imgui.text_colored(MUTED_COLOR, "no keys: pose the character with IK, then key it")
        return
    count = f"{len(keys)} key{'s' if len(keys) != 1 else ''}"
    imgui.text(f"{count} at " + ", ".join(str(first + f) for f in keys.frames[:8]))
    selected = controls.selected_key
    if selected is None or keys.at(selected) is None:
        imgui.text_colored(MUTED_COLOR, "click a key on the timeline to select it")
        return
    key = keys.at(selected)
    imgui.set_next_item_width(110)
    changed, number = imgui.input_int(
        "Key frame", first + selected, 1, 10, imgui.InputTextFlags_.enter_returns_true
    )
    requests.widget("key_frame")
    if changed:
        requests.move_key = (selected, number)
    imgui.same_line()
    if requests.widget("delete_key", imgui.button("Delete key")):
        requests.delete_key = selected
    imgui.text_colored(MUTED_COLOR, f"falloff {key.falloff} frames; re-key: pose, Key this pose")


def feet_part(state: ViewerState, requests: Requests) -> None:
    """ "Detect contacts" with its thresholds, and "Lock feet" with progress and Cancel."""
    controls = state.edit
    imgui.separator_text("Feet")
    job = controls.lock
    if job is not None:
        imgui.progress_bar(job.fraction, imgui.ImVec2(-70, 0), f"{job.done}/{job.total} frames")
        requests.widget("lock_progress")
        imgui.same_line()
        if requests.widget("cancel_lock", imgui.button("Cancel")):
            requests.cancel_lock = True
        return
    if requests.widget("detect_contacts", imgui.button("Detect contacts")):
        requests.detect_contacts = True
    imgui.same_line()
    if requests.widget("lock_feet", imgui.button("Lock feet")):
        requests.lock_feet = True
    if controls.height is None:
        return
    changed = False
    imgui.set_next_item_width(-90)
    moved, height = imgui.slider_float(
        "Height", controls.height, 0.0, max(4.0 * controls.height, 1.0), "%.3g"
    )
    changed |= moved
    imgui.set_next_item_width(-90)
    moved, speed = imgui.slider_float(
        "Speed##contact", controls.speed, 0.0, max(4.0 * controls.speed, 1.0), "%.3g"
    )
    changed |= moved
    if changed and math.isfinite(height) and math.isfinite(speed):  # "nan" typed: ignored
        controls.height, controls.speed = float(height), float(speed)
        requests.detect_contacts = True  # a live preview of the bands on the timeline
