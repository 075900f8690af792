"""The timeline: a frame ruler with the file's frame numbers, keys, contacts and the cursor.

Drawn in the side panel (so it stays inside the window with the docked
panels at any size down to :data:`viewer.model.layout.MIN_WINDOW`). Dragging on it
scrubs; a click on a key's marker selects the key.
"""

from __future__ import annotations

import math

from imgui_bundle import imgui

from ..model.state import ViewerState
from .requests import Requests

STRIP_HEIGHT = 44.0
"""Height of the strip, screen points at scale 1."""
KEY_PICK = 6.0
"""How near a click must be to a key's marker to select it, screen points."""
BAND_COLORS = (0x8040C080, 0x80C08040, 0x8040A0C0, 0x80C040A0)
"""Contact band colours (ABGR), one per foot point."""


def tick_step(frames: int, width: float, spacing: float = 48.0) -> int:
    """A round number of frames (1, 2, 5 times a power of ten) between labelled ticks.

    Parameters
    ----------
    frames : int
        Frames the ruler spans.
    width : float
        Ruler width, screen points.
    spacing : float
        Least room between labels, screen points.
    """
    least = max(frames * spacing / max(width, 1.0), 1.0)
    power = 10 ** math.floor(math.log10(least))
    return next(step * power for step in (1, 2, 5, 10) if step * power >= least)


def frame_at(x: float, left: float, width: float, frames: int) -> int:
    """The 0-based frame under screen x on a ruler of ``frames`` frames from ``left``."""
    if frames <= 1 or width <= 0:
        return 0
    return int(min(max(round((x - left) / width * (frames - 1)), 0), frames - 1))


def frame_x(frame: int, left: float, width: float, frames: int) -> float:
    """Screen x of the 0-based ``frame``."""
    return left + (width * frame / (frames - 1) if frames > 1 else 0.0)


def timeline_section(state: ViewerState, requests: Requests) -> None:
    """The strip: ruler, contact bands (detected, and the locks), key markers, the cursor."""
    loaded = state.motion()
    if loaded is None or not imgui.collapsing_header("Timeline", imgui.TreeNodeFlags_.default_open):
        return
    frames, first = loaded.motion.num_frames, loaded.motion.first_frame
    scale = imgui.get_font_size() / 13.0
    origin = imgui.get_cursor_screen_pos()
    width = max(imgui.get_content_region_avail().x, 10.0)
    height = STRIP_HEIGHT * scale
    imgui.invisible_button("##timeline", imgui.ImVec2(width, height))
    requests.widget("timeline")
    pad = 6.0 * scale
    left, right = origin.x + pad, origin.x + width - pad
    span = right - left
    mouse = imgui.get_io().mouse_pos
    keys = loaded.edits.keys
    if imgui.is_item_clicked():
        near = [f for f in keys.frames if abs(frame_x(f, left, span, frames) - mouse.x) <= KEY_PICK]
        if near:
            state.edit.selected_key = min(
                near, key=lambda f: abs(frame_x(f, left, span, frames) - mouse.x)
            )
    if imgui.is_item_active():
        state.playback.seek(frame_at(mouse.x, left, span, frames), frames)
    draw = imgui.get_window_draw_list()
    top, bottom = origin.y, origin.y + height
    draw.add_rect_filled(origin, imgui.ImVec2(origin.x + width, bottom), 0xFF302820)
    band_top, band_bottom = top + 2.0 * scale, top + 12.0 * scale
    contacts = state.edit.shown_contacts(loaded)
    if contacts is not None:
        for index, bone in enumerate(contacts.bones):
            color = BAND_COLORS[index % len(BAND_COLORS)]
            row = (band_bottom - band_top) / max(len(contacts.bones), 1)
            for begin, last in contacts.intervals[bone]:
                draw.add_rect_filled(
                    imgui.ImVec2(frame_x(begin, left, span, frames), band_top + index * row),
                    imgui.ImVec2(
                        frame_x(last, left, span, frames) + 1.0, band_top + (index + 1) * row
                    ),
                    color,
                )
    for lock in loaded.edits.locks:
        draw.add_rect_filled(
            imgui.ImVec2(frame_x(lock.first, left, span, frames), band_bottom),
            imgui.ImVec2(frame_x(lock.last, left, span, frames) + 1.0, band_bottom + 3.0 * scale),
            0xFF40C0FF,
        )
    ruler = bottom - 14.0 * scale
    draw.add_line(imgui.ImVec2(left, ruler), imgui.ImVec2(right, ruler), 0xFFA0A0A0)
    step = tick_step(frames, span)
    number = (first + step - 1) // step * step
    while number <= first + frames - 1:
        x = frame_x(number - first, left, span, frames)
        draw.add_line(imgui.ImVec2(x, ruler - 4.0 * scale), imgui.ImVec2(x, ruler), 0xFFA0A0A0)
        draw.add_text(imgui.ImVec2(x - 3.0 * scale, ruler + 1.0), 0xFFC0C0C0, str(number))
        number += step
    for frame in keys.frames:
        x = frame_x(frame, left, span, frames)
        color = 0xFF30D0FF if frame == state.edit.selected_key else 0xFF3090FF
        y = ruler - 10.0 * scale
        size = 5.0 * scale
        draw.add_quad_filled(
            imgui.ImVec2(x, y - size),
            imgui.ImVec2(x + size, y),
            imgui.ImVec2(x, y + size),
            imgui.ImVec2(x - size, y),
            color,
        )
    cursor = frame_x(min(state.playback.frame, frames - 1), left, span, frames)
    draw.add_line(imgui.ImVec2(cursor, top), imgui.ImVec2(cursor, bottom), 0xFF4040FF, 2.0)
    requests.widgets["timeline_ruler"] = [left, top, span, height]
