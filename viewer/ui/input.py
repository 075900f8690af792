"""Keyboard shortcuts, dragging IK targets and mouse camera control, from ImGui's input state.

Input that ImGui wants (typing in a widget, dragging a slider, the mouse over a
panel) is left to it. A left press on an IK target drags the target instead of
turning the camera.
"""

from __future__ import annotations

from imgui_bundle import imgui

from ..edit.undo import begin_gesture, finish_gesture
from ..model.state import ViewerState
from ..render.picking import PICK_RADIUS, cursor_ray, drag_point, pick_sphere, target_points
from .requests import Requests

SHORTCUTS = (
    ("Space", "play / pause (from the start again at the end without Loop)"),
    ("Left / Right", "step one frame back / forward (held: repeat)"),
    ("Home / End", "first / last frame"),
    ("F", "frame the character"),
    ("W / E", "the gizmo moves / turns the selected target (turning sets its orientation)"),
    ("Ctrl+Z", "undo the selected motion's latest edit"),
    ("Ctrl+Shift+Z or Ctrl+Y", "redo"),
    ("F1", "show / hide this list"),
    ("F12", "screenshot (PNG next to the motion)"),
    ("Escape", "quit (asking first about unsaved changes)"),
)
"""Every shortcut key and what it does, as the "Keys and mouse" window lists them."""

MOUSE_ACTIONS = (
    ("Left-drag on empty space", "orbit the camera"),
    ("Middle-drag, or Shift + left-drag", "pan"),
    ("Wheel", "zoom towards the cursor"),
    ("Left-drag a target sphere", "move the target in the plane facing the camera"),
    ("Drag a gizmo arrow or square", "move the selected target along an axis or plane"),
    ("Click a panel's title", "open or close the panel"),
    ("Drop files on the window", "open skeletons (.asf), motions (.amc) or BVH files (.bvh)"),
)
"""Every mouse action, as the "Keys and mouse" window lists them."""


def handle_keyboard(state: ViewerState, requests: Requests) -> None:
    """Apply this frame's shortcut keys to the playback and ``requests``.

    The keys are those of :data:`SHORTCUTS`.
    """
    if imgui.get_io().want_capture_keyboard:
        return
    playback, count = state.playback, state.num_frames()
    if imgui.is_key_pressed(imgui.Key.space, False):
        playback.toggle(count)
    if imgui.is_key_pressed(imgui.Key.right_arrow):
        playback.step(1, count)
    if imgui.is_key_pressed(imgui.Key.left_arrow):
        playback.step(-1, count)
    if imgui.is_key_pressed(imgui.Key.home, False):
        playback.seek(0, count)
    if imgui.is_key_pressed(imgui.Key.end, False):
        playback.seek(count - 1, count)
    if imgui.is_key_pressed(imgui.Key.f, False):
        requests.frame_camera = True
    if imgui.is_key_pressed(imgui.Key.f12, False):
        requests.screenshot = True
    if imgui.is_key_pressed(imgui.Key.w, False):
        state.ik_controls.gizmo_mode = "translate"
    if imgui.is_key_pressed(imgui.Key.e, False):
        state.ik_controls.gizmo_mode = "rotate"
    if imgui.is_key_pressed(imgui.Key.f1, False):
        state.panels.help_open = not state.panels.help_open
    if imgui.is_key_pressed(imgui.Key.escape, False):
        requests.quit = True
    io = imgui.get_io()
    if io.key_ctrl and imgui.is_key_pressed(imgui.Key.z, False):
        requests.redo, requests.undo = io.key_shift, not io.key_shift
    if io.key_ctrl and imgui.is_key_pressed(imgui.Key.y, False):
        requests.redo = True


def handle_mouse(state: ViewerState, size: tuple[float, float], gizmo_busy: bool = False) -> None:
    """Drag IK targets, or orbit, pan and zoom the camera, from this frame's mouse input.

    Parameters
    ----------
    state : ViewerState
        Its IK targets or its camera are moved.
    size : tuple of float
        Window width and height in the mouse's coordinates (screen points).
    gizmo_busy : bool
        The target gizmo has the mouse: leave it alone.
    """
    io = imgui.get_io()
    if gizmo_busy or handle_target_drag(state, size) or io.want_capture_mouse:
        return
    camera = state.camera
    dx, dy = io.mouse_delta.x, io.mouse_delta.y
    moved = dx != 0.0 or dy != 0.0
    shift = io.key_shift
    if moved and imgui.is_mouse_down(imgui.MouseButton_.left) and not shift:
        camera.orbit(dx, dy)
    elif moved and (
        imgui.is_mouse_down(imgui.MouseButton_.middle)
        or (shift and imgui.is_mouse_down(imgui.MouseButton_.left))
    ):
        camera.pan(dx, dy, size[1])
    if io.mouse_wheel != 0.0:
        camera.zoom(io.mouse_wheel, (io.mouse_pos.x, io.mouse_pos.y), size)


def over_panel() -> bool:
    """Whether the cursor is on an ImGui panel or a widget is being used.

    Unlike ``io.want_capture_mouse`` this ignores the gizmo's claim on the mouse.
    """
    return imgui.is_window_hovered(imgui.HoveredFlags_.any_window) or imgui.is_any_item_active()


def hover_target(state: ViewerState, size: tuple[float, float]) -> None:
    """Find the IK target sphere under the cursor (``state.ik_controls.hovered``); call first.

    Parameters
    ----------
    state : ViewerState
    size : tuple of float
        Window width and height in the mouse's coordinates (screen points).
    """
    ik, controls = state.ik, state.ik_controls
    if controls.dragging is not None:
        return
    controls.hovered = None
    usable = state.scene is not None and ik.active() and imgui.is_mouse_pos_valid()
    if not usable or min(size) <= 0 or over_panel():
        return
    io = imgui.get_io()
    origin, direction = cursor_ray(state.camera, (io.mouse_pos.x, io.mouse_pos.y), size)
    places = target_points(ik.targets, state.scene)
    controls.hovered = pick_sphere(origin, direction, places, PICK_RADIUS)


def handle_target_drag(state: ViewerState, size: tuple[float, float]) -> bool:
    """Grab the hovered IK target with the left button, move it, release it.

    While dragging, the target moves in the plane through it that faces the
    camera, to where the ray through the cursor meets that plane. From press
    to release it is one undoable step, "Move target EFFECTOR".

    Parameters
    ----------
    state : ViewerState
        Its IK controls' ``dragging`` and ``selected_target`` and the dragged
        target's position are updated.
    size : tuple of float
        Window width and height in the mouse's coordinates (screen points).

    Returns
    -------
    taken : bool
        Whether the mouse acted on a target this frame (the camera must not move).
    """
    ik, controls, io = state.ik, state.ik_controls, imgui.get_io()
    dragged = controls.dragging
    if dragged is not None:
        usable = state.scene is not None and dragged < len(ik.targets)
        usable = usable and imgui.is_mouse_pos_valid() and min(size) > 0
        if not usable or not imgui.is_mouse_down(imgui.MouseButton_.left):
            controls.dragging = None
            finish_gesture(state, "drag")  # the drag is one undoable step
            return True
        scene = state.scene
        through = scene.to_display(ik.targets[dragged].position)
        point = drag_point(state.camera, (io.mouse_pos.x, io.mouse_pos.y), size, through)
        if point is not None:
            ik.targets[dragged].position = scene.from_display(point)
        return True
    if controls.hovered is not None and imgui.is_mouse_clicked(imgui.MouseButton_.left):
        controls.dragging = controls.selected_target = controls.hovered
        name = f"Move target {ik.targets[controls.dragging].chain.effector}"
        begin_gesture(state, "drag", name)
        return True
    return False
