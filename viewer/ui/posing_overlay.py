"""Pins, the joint under the cursor and the balance, drawn over the scene and under the panels.

Drawn into ImGui's background draw list (as the gizmo is) from the points
of the shown posture: each pin a small square at the point it holds (filled
for a pin, outlined for a foot pinned only while a joint is dragged), the
joint under the cursor a ring, and with "Balance" the centre of mass, a line
down to its ground projection and the support polygon of the pinned feet on
the floor (:mod:`viewer.model.balance`).
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from ..model.balance import balance_shape
from ..model.scene import BonePoints
from ..model.state import ViewerState

PIN_HALF = 5.0
"""Half the side of a pin's square, screen points (at a scale of 1)."""
RING_RADIUS = 9.0
"""Radius of the ring round the joint under the cursor, screen points."""
CENTER_RADIUS = 6.0
"""Radius of the centre of mass's disc, screen points."""
# ImGui colours are ABGR: 0xAABBGGRR.
PIN_COLOR = 0xFF2A9BF5  # orange
PIN_EDGE = 0xFF1A1A1A
RING_COLOR = 0xE6FFFFFF
CENTER_COLOR = 0xFF30E0FF  # yellow
SUPPORT_COLOR = 0xFF50D070  # green
SUPPORT_FILL = 0x5050D070  # the same, faint


def draw_posing(state: ViewerState, size: tuple[float, float], points: BonePoints | None) -> None:
    """Draw the pins, the hovered joint's ring and, with "Balance", the centre of mass.

    Parameters
    ----------
    state : ViewerState
    size : tuple of float
        Window width and height in screen points.
    points : BonePoints or None
        The shown posture's bones in display space (:func:`viewer.render.frame.current_points`).
    """
    scene, ik = state.scene, state.ik
    if scene is None or points is None or min(size) <= 0 or not ik.enabled:
        return
    draw = imgui.get_background_draw_list()
    scale = imgui.get_style().font_scale_dpi
    camera, posing = state.camera, ik.posing
    joint = state.ik_controls.hovered_joint
    if joint is not None:
        x, y = camera.project(points.end[joint][None], size)[0]
        draw.add_circle(imgui.ImVec2(x, y), RING_RADIUS * scale, RING_COLOR, 0, 2.0 * scale)
    if posing.balance:
        draw_balance(state, size, draw, scale)
    held = posing.holding()
    if held:
        places = camera.project(scene.to_display(np.array([h.position for h in held])), size)
        for index, (x, y) in enumerate(places):
            low = imgui.ImVec2(x - PIN_HALF * scale, y - PIN_HALF * scale)
            high = imgui.ImVec2(x + PIN_HALF * scale, y + PIN_HALF * scale)
            if index < len(posing.pins):
                draw.add_rect_filled(low, high, PIN_COLOR)
                draw.add_rect(low, high, PIN_EDGE, 0.0, 1.0 * scale)
            else:
                draw.add_rect(low, high, PIN_COLOR, 0.0, 2.0 * scale)


def draw_balance(state: ViewerState, size: tuple[float, float], draw, scale: float) -> None:
    """The centre of mass, the line down to its ground projection and the support polygon."""
    scene, posing = state.scene, state.ik.posing
    shape = balance_shape(
        scene, state.shown_posture(), posing.support_feet(scene.skeleton), state.floor_height()
    )
    camera = state.camera
    if len(shape.support):
        corners = [imgui.ImVec2(*corner) for corner in camera.project(shape.support, size)]
        if len(corners) >= 3:
            draw.add_convex_poly_filled(corners, SUPPORT_FILL)
        draw.add_polyline(corners, SUPPORT_COLOR, 2.0 * scale, imgui.ImDrawFlags_.closed)
    center, ground = (imgui.ImVec2(*p) for p in camera.project(np.array(shape[:2]), size))
    draw.add_line(center, ground, CENTER_COLOR, 1.5 * scale)
    draw.add_circle_filled(ground, CENTER_RADIUS * 0.8 * scale, CENTER_COLOR)
    draw.add_circle(ground, CENTER_RADIUS * 0.8 * scale, PIN_EDGE, 0, 1.0 * scale)
    draw.add_circle_filled(center, CENTER_RADIUS * scale, CENTER_COLOR)
    draw.add_circle(center, CENTER_RADIUS * scale, PIN_EDGE, 0, 1.0 * scale)
