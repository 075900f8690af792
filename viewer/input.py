"""Keyboard shortcuts and mouse camera control, read from Dear ImGui's input state.

Input that ImGui wants (typing in a widget, dragging a slider, the mouse over a
panel) is left to it.
"""

from __future__ import annotations

from imgui_bundle import imgui

from .panels import Requests
from .state import ViewerState


def handle_keyboard(state: ViewerState, requests: Requests) -> None:
    """Apply this frame's shortcut keys to the playback and ``requests``.

    Space plays/pauses, left/right step a frame (repeating when held),
    Home/End go to the start/end, F frames the character, F12 saves a
    screenshot and Escape quits.
    """
    if imgui.get_io().want_capture_keyboard:
        return
    playback, count = state.playback, state.num_frames()
    if imgui.is_key_pressed(imgui.Key.space, False):
        playback.playing = not playback.playing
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
    if imgui.is_key_pressed(imgui.Key.escape, False):
        requests.quit = True


def handle_mouse(state: ViewerState, size: tuple[float, float]) -> None:
    """Orbit, pan and zoom the camera from this frame's mouse input.

    Parameters
    ----------
    state : ViewerState
        Its camera is moved.
    size : tuple of float
        Window width and height in the mouse's coordinates (screen points).
    """
    io = imgui.get_io()
    if io.want_capture_mouse:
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
