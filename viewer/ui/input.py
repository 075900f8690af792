"""Keyboard shortcuts, dragging IK targets and joints, mouse camera control, from ImGui's input.

Input that ImGui wants (typing in a widget, dragging a slider, the mouse over a
panel) is left to it. A left press on an IK target drags the target, and on a
joint poses the whole body (:mod:`viewer.model.posing`), instead of turning
the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import glfw
from imgui_bundle import imgui

from ..edit.undo import begin_gesture, finish_gesture
from ..model.state import ViewerState
from ..render.picking import (
    JOINT_PICK_RADIUS,
    PICK_RADIUS,
    cursor_ray,
    drag_point,
    pick_nearest,
    pick_sphere,
    target_points,
)
from .requests import Requests

SHORTCUTS = (
    ("Space", "play / pause (from the start again at the end without Loop)"),
    ("Left / Right", "step one frame back / forward (held: repeat)"),
    ("Home / End", "first / last frame"),
    ("F", "frame the character"),
    ("W / E", "the gizmo moves / turns the selected target (turning sets its orientation)"),
    ("P", "pin the joint under the mouse where it is, or unpin it"),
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
    ("Left-drag a joint", "pose: the whole body follows, the feet and pins stay"),
    ("Drag a gizmo arrow or square", "move the selected target along an axis or plane"),
    ("Click a panel's title", "open or close the panel"),
    ("Drop files on the window", "open skeletons (.asf), motions (.amc) or BVH files (.bvh)"),
)
"""Every mouse action, as the "Keys and mouse" window lists them."""


@dataclass(frozen=True)
class KeyPress:
    """One key press (or auto-repeat) as the window system sent it.

    Attributes
    ----------
    key : int
        GLFW key code; a letter key is the letter the keyboard layout gives it.
    mods : int
        GLFW modifier bits held at that press (``glfw.MOD_CONTROL``, ``glfw.MOD_SHIFT``).
    repeat : bool
        An auto-repeat of a held key.
    """

    key: int
    mods: int
    repeat: bool = False


class KeyPresses:
    """The key presses since the last frame, collected by the window's GLFW key callback.

    Shortcuts act on these events rather than on ImGui's key state of a frame:
    ImGui takes queued input a little per frame, and an input method may hand
    on a key after the release of its modifier, so a quick chord (``xdotool key
    ctrl+z``, a remote desktop, a macro tool: 12 ms between the events) would
    reach ImGui as a Z without Ctrl. Each event carries the modifiers that
    were down when the key went down, however fast the chord.
    """

    def __init__(self) -> None:
        self._presses: list[KeyPress] = []

    def on_key(self, _window, key: int, scancode: int, action: int, mods: int) -> None:
        """The GLFW key callback: keeps presses and repeats (releases are not shortcuts)."""
        if action == glfw.RELEASE:
            return
        name = glfw.get_key_name(key, scancode) if glfw.KEY_A <= key <= glfw.KEY_Z else None
        if name and len(name) == 1 and name.isascii() and name.isalpha():
            key = glfw.KEY_A + ord(name.upper()) - ord("A")  # the layout's letter
        self._presses.append(KeyPress(key, mods, action == glfw.REPEAT))

    def take(self) -> list[KeyPress]:
        """The presses collected since the last call, oldest first."""
        presses, self._presses = self._presses, []
        return presses


REPEATING = (glfw.KEY_LEFT, glfw.KEY_RIGHT)
"""Keys whose auto-repeat acts again (stepping frames while held)."""


def handle_keyboard(state: ViewerState, requests: Requests, presses: list[KeyPress]) -> None:
    """Apply this frame's shortcut key presses to the playback and ``requests``.

    The keys are those of :data:`SHORTCUTS`; a press with Ctrl held is only an
    undo or redo. Nothing is done while ImGui takes the keyboard (typing in a field).
    """
    if imgui.get_io().want_capture_keyboard:
        return
    for press in presses:
        if press.repeat and press.key not in REPEATING:
            continue
        if press.mods & glfw.MOD_CONTROL:
            undo_or_redo(press, requests)
        else:
            shortcut(press.key, state, requests)


def undo_or_redo(press: KeyPress, requests: Requests) -> None:
    """Ctrl+Z undoes; Ctrl+Shift+Z and Ctrl+Y redo."""
    if press.key == glfw.KEY_Z:
        shift = bool(press.mods & glfw.MOD_SHIFT)
        requests.redo, requests.undo = shift, not shift
    elif press.key == glfw.KEY_Y:
        requests.redo = True


def shortcut(key: int, state: ViewerState, requests: Requests) -> None:
    """The shortcut of a plain key press (no Ctrl), if ``key`` has one."""
    playback, count = state.playback, state.num_frames()
    if key == glfw.KEY_SPACE:
        playback.toggle(count)
    elif key in REPEATING:
        playback.step(1 if key == glfw.KEY_RIGHT else -1, count)
    elif key == glfw.KEY_HOME:
        playback.seek(0, count)
    elif key == glfw.KEY_END:
        playback.seek(count - 1, count)
    elif key == glfw.KEY_F:
        requests.frame_camera = True
    elif key == glfw.KEY_F12:
        requests.screenshot = True
    elif key in (glfw.KEY_W, glfw.KEY_E):
        state.ik_controls.gizmo_mode = "translate" if key == glfw.KEY_W else "rotate"
    elif key == glfw.KEY_P and state.scene is not None and state.ik.posing.drag is None:
        joint = state.ik_controls.hovered_joint  # none while a target is dragged
        if joint is not None:
            requests.toggle_pin = state.scene.skeleton.bone_names[joint]
    elif key == glfw.KEY_F1:
        state.panels.help_open = not state.panels.help_open
    elif key == glfw.KEY_ESCAPE:
        requests.quit = True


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
    if gizmo_busy or handle_target_drag(state, size) or handle_joint_drag(state, size):
        return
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


def over_panel() -> bool:
    """Whether the cursor is on an ImGui panel or a widget is being used.

    Unlike ``io.want_capture_mouse`` this ignores the gizmo's claim on the mouse.
    """
    return imgui.is_window_hovered(imgui.HoveredFlags_.any_window) or imgui.is_any_item_active()


def hover_target(state: ViewerState, size: tuple[float, float]) -> None:
    """Find the IK target sphere under the cursor (``state.ik_controls.hovered``), else the
    joint (``hovered_joint``); call first.

    Parameters
    ----------
    state : ViewerState
    size : tuple of float
        Window width and height in the mouse's coordinates (screen points).
    """
    ik, controls = state.ik, state.ik_controls
    if controls.dragging is not None or ik.posing.drag is not None:
        return
    controls.hovered = controls.hovered_joint = None
    usable = state.scene is not None and ik.enabled and imgui.is_mouse_pos_valid()
    if not usable or min(size) <= 0 or over_panel():
        return
    io = imgui.get_io()
    origin, direction = cursor_ray(state.camera, (io.mouse_pos.x, io.mouse_pos.y), size)
    if ik.active():
        places = target_points(ik.targets, state.scene)
        controls.hovered = pick_sphere(origin, direction, places, PICK_RADIUS)
    if controls.hovered is None:
        joints = state.scene.skeleton.visible_bones
        ends = state.scene.display_points(state.shown_posture()).end[joints]
        picked = pick_nearest(origin, direction, ends, JOINT_PICK_RADIUS)
        controls.hovered_joint = None if picked is None else joints[picked]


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


def handle_joint_drag(state: ViewerState, size: tuple[float, float]) -> bool:
    """Grab the hovered joint with the left button and pose the whole body with it.

    The joint moves in the plane through it that faces the camera, to where
    the ray through the cursor meets that plane; the body follows
    (:meth:`viewer.model.posing.Posing.start_drag`). From press to release
    it is one undoable step, "Pose BONE".

    Parameters
    ----------
    state : ViewerState
        Its posing's drag and the IK controls' ``pin_choice`` are updated.
    size : tuple of float
        Window width and height in the mouse's coordinates (screen points).

    Returns
    -------
    taken : bool
        Whether the mouse acted on a joint this frame (the camera must not move).
    """
    posing, controls, io = state.ik.posing, state.ik_controls, imgui.get_io()
    drag, scene = posing.drag, state.scene
    if drag is not None:
        usable = scene is not None and imgui.is_mouse_pos_valid() and min(size) > 0
        if not usable or not imgui.is_mouse_down(imgui.MouseButton_.left):
            posing.end_drag()
            finish_gesture(state, "pose")  # the drag is one undoable step
            return True
        through = scene.to_display(drag.position)
        point = drag_point(state.camera, (io.mouse_pos.x, io.mouse_pos.y), size, through)
        if point is not None:
            posing.move_drag(scene.from_display(point))
        return True
    joint = controls.hovered_joint
    if joint is not None and imgui.is_mouse_clicked(imgui.MouseButton_.left):
        bone = scene.skeleton.bone_names[joint]
        begin_gesture(state, "pose", f"Pose {bone}")
        posing.start_drag(scene.skeleton, state.shown_posture(), bone)
        controls.pin_choice = joint
        return True
    return False
