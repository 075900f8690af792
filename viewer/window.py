"""The interactive window: GLFW, moderngl on its context, Dear ImGui, the frame loop.

One frame: poll input (mouse drags of IK targets first) -> advance the
playback clock -> the shown frame's posture -> IK from the previous solution
when targets are active -> forward kinematics -> write instance buffers ->
draw the scene -> draw ImGui -> swap.
"""

from __future__ import annotations

import ctypes
import gc
import shutil
import sys
import time
from pathlib import Path

# imgui_bundle must be imported before glfw so that both use imgui_bundle's libglfw.
from imgui_bundle import imgui, implot
from imgui_bundle import portable_file_dialogs as pfd

# isort: split
import glfw
import moderngl
import numpy as np

from kinematics.formats.errors import failure_text

from .edit.bake_save import bake_selected, output_folder, save_selected, save_unsaved
from .edit.commands import (
    add_chain,
    open_scene,
    remove_pin,
    remove_target,
    reset_posture,
    retarget_onto,
    set_orientation,
    set_priority,
    set_reference,
    target_to_effector,
    toggle_pin,
)
from .edit.motion_document import (
    cancel_lock,
    delete_key,
    detect,
    finish_lock,
    key_pose,
    move_key,
    start_lock,
)
from .edit.recovery import answer_recovery, end_autosave, poll_autosave
from .edit.undo import redo, travel_to, undo
from .export.job import ExportRunner
from .model.file_browser import FileBrowser
from .model.ik_session import FRAME_BUDGET
from .model.paths import shader_directory
from .model.scene import BonePoints, load_files
from .model.state import UnsavedPrompt, ViewerState
from .pacing import IDLE_WAKE, FramePacer
from .render.frame import current_points, frame_camera, update_ik, upload_points
from .render.headless import save_png
from .render.renderer import Renderer
from .trace import TraceWriter, frame_record
from .ui.browser_panel import draw_browser
from .ui.gizmo import draw_triads, gizmo, target_gizmo
from .ui.ik_panel import draw_ik_panel, recovery_prompt, unsaved_prompt
from .ui.input import KeyPresses, handle_keyboard, handle_mouse, hover_target
from .ui.panels import draw_panels, fill_panels, help_window
from .ui.posing_overlay import draw_posing
from .ui.requests import Requests

TITLE = "Kinematics viewer"
GLSL_VERSION = "#version 330"
FILE_FILTERS = [
    "Motion capture (ASF, AMC, BVH)",
    "*.asf *.amc *.bvh *.ASF *.AMC *.BVH",
    "Joint limits (JSON, TOML)",
    "*.json *.toml",
    "All files",
    "*",
]
SKELETON_FILTERS = ["Skeletons (ASF, BVH)", "*.asf *.bvh *.ASF *.BVH", "All files", "*"]
"""What the dialog of "Retarget onto..." offers."""
LINUX_DIALOG_TOOLS = ("zenity", "kdialog", "matedialog", "qarma")
MAX_CENTER_SHIFT = 0.5  # never push the character further right than this (NDC)
INPUT_CALLBACKS = (
    glfw.set_char_callback,
    glfw.set_mouse_button_callback,
    glfw.set_cursor_pos_callback,
    glfw.set_cursor_enter_callback,
    glfw.set_scroll_callback,
    glfw.set_window_size_callback,
    glfw.set_window_focus_callback,
    glfw.set_window_refresh_callback,
)
"""GLFW callbacks that wake the frame loop (keys, drops and closing have their own)."""
MOUSE_BUTTONS = (glfw.MOUSE_BUTTON_LEFT, glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_MIDDLE)


def file_dialog_available() -> bool:
    """Whether portable-file-dialogs can show a dialog (on Linux it runs zenity or kdialog)."""
    return not sys.platform.startswith("linux") or any(map(shutil.which, LINUX_DIALOG_TOOLS))


def open_files(state: ViewerState, paths: list[str | Path]) -> bool:
    """Open files (from a drop or the dialog) into ``state``.

    On failure the status line shows the error (``FILE:LINE: message`` for
    bad input) and the current scene stays loaded, whatever the failure: a
    defect met while reading (``MemoryError``, ``RecursionError``) is reported
    the same way and never ends the session.

    Returns
    -------
    opened : bool
    """
    try:
        scene = load_files(list(paths), state.scene)
    except Exception as error:  # whatever goes wrong, the session and its edits stay
        state.report(failure_text(error, paths), error=True)
        return False
    names = ", ".join(Path(p).name for p in paths)
    open_scene(state, scene, f"opened {names}", f"Open {names}")
    return True


def next_screenshot_path(directory: Path) -> Path:
    """The first unused ``kinematics-NNNN.png`` in ``directory``."""
    number = 1
    while (directory / f"kinematics-{number:04d}.png").exists():
        number += 1
    return directory / f"kinematics-{number:04d}.png"


class ViewerWindow:
    """A GLFW window showing ``state``, with ImGui panels.

    Parameters
    ----------
    state : ViewerState
        What to show; the window edits it.
    size : tuple of int
        Initial window size in screen points.
    trace_path : Path, optional
        Where to write the per-frame JSON trace.
    screenshot_path : Path, optional
        Where F12 saves; numbered files in the working directory by default.
    samples : int, optional
        MSAA samples per pixel; the renderer's default if omitted.
    """

    def __init__(
        self,
        state: ViewerState,
        size: tuple[int, int],
        trace_path: Path | None = None,
        screenshot_path: Path | None = None,
        samples: int | None = None,
    ):
        self.state = state
        self.screenshot_path = screenshot_path
        self._dropped: list[str] = []
        self._dialog: pfd.open_file | None = None
        self._retarget_dialog: pfd.open_file | None = None
        self._retargets: list[str] = []  # skeletons picked to retarget onto, for the next frame
        self._followed_root: np.ndarray | None = None
        self._covered = (0.0, 0.0)  # what the docked panels hide, left and right, window points
        if not glfw.init():
            raise RuntimeError("cannot open a window (no display?)")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, True)
        self.window = glfw.create_window(size[0], size[1], TITLE, None, None)
        if not self.window:
            glfw.terminate()
            raise RuntimeError("could not create an OpenGL 3.3 core window")
        glfw.make_context_current(self.window)
        glfw.swap_interval(1)
        glfw.set_drop_callback(self.window, self.on_drop)
        glfw.set_window_close_callback(self.window, self.on_close)
        self.pacer = FramePacer()
        # Installed before ImGui's, which calls them in turn: any input wakes the loop.
        for install in INPUT_CALLBACKS:
            install(self.window, self.pacer.note_event)
        self.keys = KeyPresses()
        glfw.set_key_callback(self.window, self.on_key)
        self.ctx = moderngl.create_context(require=330)
        # glFlush, which moderngl does not wrap: it hands the scene's draws to the
        # rasterizer while the panels are built (llvmpipe rasterizes in its own
        # threads, so the two overlap instead of waiting for the swap).
        self._flush = ctypes.CFUNCTYPE(None)(glfw.get_proc_address("glFlush"))

        imgui.create_context()
        implot.create_context()
        io = imgui.get_io()
        io.set_ini_filename("")
        imgui.style_colors_dark()
        scale = max(glfw.get_window_content_scale(self.window))
        style = imgui.get_style()
        style.scale_all_sizes(scale)
        style.font_scale_dpi = scale
        style.window_rounding = 6.0
        address = ctypes.cast(self.window, ctypes.c_void_p).value
        imgui.backends.glfw_init_for_opengl(address, True)
        imgui.backends.opengl3_init(GLSL_VERSION)

        self.renderer = Renderer(self.ctx, shader_directory(), self.framebuffer_size(), samples)
        self.trace = TraceWriter(trace_path) if trace_path else None
        self.exporter = ExportRunner(self.ctx)
        frame_camera(state)

    def framebuffer_size(self) -> tuple[int, int]:
        """Drawable size in pixels (larger than the window size on high-DPI screens)."""
        return glfw.get_framebuffer_size(self.window)

    def on_drop(self, _window, paths: list[str]) -> None:
        """GLFW drop callback: queue ``paths`` to be opened in the next frame."""
        self._dropped.extend(paths)
        self.pacer.note_event()

    def on_key(self, *event) -> None:
        """GLFW key callback: wake the loop and keep the press for the shortcuts."""
        self.pacer.note_event()
        self.keys.on_key(*event)

    def run(self) -> int:
        """Run the frame loop until the window closes; returns the exit code.

        Frames are drawn on demand (:mod:`viewer.pacing`): while nothing
        moves the loop waits for input instead of drawing.
        """
        # The imports and the loaded files leave some 10^5 objects; a full garbage
        # collection walking them all takes ~100 ms, a dropped frame in the middle of a
        # drag. Frozen, they are left out of every collection from now on.
        gc.freeze()
        previous = None  # the first frame, and the first after a wait, have no duration
        try:
            while not glfw.window_should_close(self.window):
                poll_autosave(self.state)  # a write, if any, goes on a worker thread
                busy = self.busy()
                if not self.pacer.must_draw(busy):
                    started = glfw.get_time()
                    glfw.wait_events_timeout(IDLE_WAKE)
                    self.pacer.waited_for(glfw.get_time() - started)
                    previous = None
                    continue
                now = glfw.get_time()
                seconds = 0.0 if previous is None else now - previous
                self.state.stats.record(seconds)
                self.frame(seconds)
                self.pacer.drew(busy)
                previous = now
            end_autosave(self.state)  # a clean quit; a crash leaves the autosave
        finally:
            self.close()
        return 0

    def busy(self) -> bool:
        """Whether the next frame differs from the last without any input.

        Something moves, or ImGui still holds input it has not taken (it takes
        queued events a little per frame: 43 characters typed in 0.35 s need
        about a hundred frames, and each must be drawn for the text to arrive).
        """
        state = self.state
        return (
            (state.playback.playing and state.num_frames() > 1)
            or state.ik_controls.dragging is not None
            or state.ik.posing.drag is not None
            or (state.ik.active() and state.ik.solving)
            or any(glfw.get_mouse_button(self.window, b) for b in MOUSE_BUTTONS)
            or self._dialog is not None
            or self._retarget_dialog is not None
            or bool(self._dropped or self._retargets)
            or self.exporter.running
            or state.edit.lock is not None
            or not imgui.get_current_context().input_events_queue.empty()
        )

    def frame(self, seconds: float) -> None:
        """Handle input and draw one frame, ``seconds`` after the previous one."""
        state = self.state
        began = time.perf_counter()
        glfw.poll_events()
        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        gizmo.begin_frame()
        requests = Requests()
        handle_keyboard(state, requests, self.keys.take())
        window_size, (width, height) = self._sizes()
        hover_target(state, window_size)
        handle_mouse(state, window_size, target_gizmo(state, window_size))
        draw_triads(state, window_size)
        self._take_files()

        state.playback.advance(seconds, state.frame_rate(), state.num_frames())
        update_ik(state, FRAME_BUDGET)
        points = current_points(state)
        self._follow_root(points)
        upload_points(self.renderer, state, points)
        draw_posing(state, window_size, points)

        if width > 0 and height > 0:
            self.renderer.resize((width, height))
            visible = self._visible(window_size, width, height)
            self.renderer.render(state.camera, self.ctx.screen, state.display, visible)
            self._flush()
        panel_requests = draw_panels(state)
        draw_ik_panel(state, panel_requests)
        help_window(state, panel_requests)
        draw_browser(state, panel_requests)
        unsaved_prompt(state, panel_requests)
        recovery_prompt(state, panel_requests)
        imgui.render()
        scale = height / max(window_size[1], 1)
        fill_panels(self.ctx.screen, panel_requests.panel_rects, scale, height)
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())
        # a few export frames, offscreen, after the window's
        self.exporter.advance(state, panel_requests.export_start, panel_requests.export_cancel)
        if panel_requests.cancel_lock:
            cancel_lock(state)
        finish_lock(state)
        self._carry_out(requests, points)
        self._carry_out(panel_requests, points)
        self._centre_beside_panel(
            window_size, panel_requests.covered_left, panel_requests.covered_right
        )
        self._covered = (panel_requests.covered_left, panel_requests.covered_right)
        state.rendered_frames += 1
        state.stats.waits, state.stats.waited = self.pacer.waits, self.pacer.waited
        state.stats.work_ms = (time.perf_counter() - began) * 1000.0
        if self.trace:
            self.trace.write(frame_record(state, window_size, panel_requests.widgets))
        # After the trace line, so that its widgets are those of the state it records:
        # the panels drawn next frame show what these edits did.
        self._edit(requests)  # the shortcut keys' (P pins)
        self._edit(panel_requests)
        glfw.swap_buffers(self.window)

    def _take_files(self) -> None:
        """Open what was dropped or picked in the dialog since the last frame; retarget onto
        the skeleton picked for it."""
        if self._retarget_dialog is not None and self._retarget_dialog.ready(0):
            self._retargets += self._retarget_dialog.result()[:1]
            self._retarget_dialog = None
        for path in self._retargets[:1]:
            if retarget_onto(self.state, path):
                frame_camera(self.state)
        self._retargets = []
        paths, self._dropped = self._dropped, []
        if self._dialog is not None and self._dialog.ready(0):
            paths, self._dialog = paths + self._dialog.result(), None
        if paths and self.state.unsaved():
            self.state.prompt = UnsavedPrompt("open", list(paths))
        elif paths:
            self._open(paths)

    def _open(self, paths: list[str]) -> None:
        """Open ``paths`` now and aim the camera at what was opened."""
        if open_files(self.state, paths):
            frame_camera(self.state)
            self._followed_root = None

    def on_close(self, window) -> None:
        """GLFW close callback: ask first when baked changes are unsaved."""
        self.pacer.note_event()
        if self.state.unsaved():
            glfw.set_window_should_close(window, False)
            self.state.prompt = UnsavedPrompt("quit")

    def _answer(self, answer: str) -> None:
        """Carry out the reply to the unsaved-changes prompt."""
        state = self.state
        prompt, state.prompt = state.prompt, None
        if prompt is None or answer == "cancel":
            return
        if answer == "save" and not save_unsaved(state):
            return
        for loaded in state.scene.motions:
            loaded.modified = False
        if prompt.action == "quit":
            glfw.set_window_should_close(self.window, True)
        else:
            self._open(prompt.paths)

    def _follow_root(self, points: BonePoints | None) -> None:
        """Move the camera target along with the root's ground position."""
        root = None if points is None else points.end[0] * np.array([1.0, 0.0, 1.0])
        if self.state.display.follow_root and root is not None and self._followed_root is not None:
            self.state.camera.target = self.state.camera.target + root - self._followed_root
        self._followed_root = root

    def _carry_out(self, requests: Requests, points: BonePoints | None) -> None:
        """Do what the panels or shortcut keys asked for."""
        if requests.open_dialog and not file_dialog_available():
            self.state.browser = self.state.browser or FileBrowser(output_folder(self.state))
        elif requests.open_dialog and self._dialog is None:
            self._dialog = pfd.open_file(
                "Open skeleton or motions",
                str(output_folder(self.state)),
                FILE_FILTERS,
                pfd.opt.multiselect,
            )
        self._dropped.extend(str(path) for path in requests.open_paths)
        if requests.retarget_dialog and not file_dialog_available():
            folder = output_folder(self.state)
            self.state.browser = self.state.browser or FileBrowser(folder, purpose="retarget")
        elif requests.retarget_dialog and self._retarget_dialog is None:
            self._retarget_dialog = pfd.open_file(
                "Retarget onto a skeleton", str(output_folder(self.state)), SKELETON_FILTERS
            )
        self._retargets.extend(str(path) for path in requests.retarget_paths)
        if requests.up is not None and self.state.scene is not None:
            self.state.scene = self.state.scene.with_up(requests.up)
            self.state.ik.up = requests.up
            frame_camera(self.state)
            self._followed_root = None
        if points is not None and requests.frame_camera:
            self.state.camera.frame(points.end)
        if points is not None and requests.reset_camera:
            self.state.camera.reset(points.end)
        if requests.screenshot:
            self.save_screenshot()
        if requests.undo:
            undo(self.state)
        if requests.redo:
            redo(self.state)
        if requests.bake:
            bake_selected(self.state)
        if requests.save_motion:
            save_selected(self.state)
        if requests.answer:
            self._answer(requests.answer)
        if requests.recovery:
            answer_recovery(self.state, requests.recovery)
        if requests.quit and self.state.unsaved():
            self.state.prompt = UnsavedPrompt("quit")
        elif requests.quit:
            glfw.set_window_should_close(self.window, True)

    def _edit(self, requests: Requests) -> None:
        """Carry out the edits the panels asked for: history steps, keys, feet, chains, targets."""
        state = self.state
        if requests.history_step is not None:
            travel_to(state, requests.history_step)
        if requests.key_pose:
            key_pose(state)
        if requests.move_key is not None:
            move_key(state, *requests.move_key)
        if requests.delete_key is not None:
            delete_key(state, requests.delete_key)
        if requests.detect_contacts:
            detect(state)
        if requests.lock_feet:
            start_lock(state)
        if requests.add_chain is not None:
            add_chain(state, requests.add_chain)
        if requests.reset_posture:
            reset_posture(state)
        targets = len(state.ik.targets)  # a target asked for by its row is still there
        if requests.reference is not None and requests.reference[0] < targets:
            set_reference(state, *requests.reference)
        if requests.orientation is not None and requests.orientation[0] < targets:
            set_orientation(state, *requests.orientation)
        if requests.priority is not None and requests.priority[0] < targets:
            set_priority(state, *requests.priority)
        if requests.to_effector is not None and requests.to_effector < targets:
            target_to_effector(state, requests.to_effector)
        if requests.remove_target is not None and requests.remove_target < targets:
            remove_target(state, requests.remove_target)
        if requests.toggle_pin is not None and state.scene is not None:
            toggle_pin(state, requests.toggle_pin)
        if requests.remove_pin is not None and requests.remove_pin < len(state.ik.posing.pins):
            remove_pin(state, requests.remove_pin)

    def _sizes(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """This frame's window size in points and framebuffer size in pixels.

        Read from what ImGui's GLFW backend asked the window system for at the
        start of the frame, so the frame makes no further round trips to the X server.
        """
        io = imgui.get_io()
        points = (round(io.display_size.x), round(io.display_size.y))
        scale = io.display_framebuffer_scale
        return points, (round(points[0] * scale.x), round(points[1] * scale.y))

    def _visible(
        self, window_size: tuple[int, int], width: int, height: int
    ) -> tuple[int, int, int, int]:
        """The pixels the docked panels leave to the 3D view (as they were last frame)."""
        scale = width / max(window_size[0], 1)
        left, right = (round(covered * scale) for covered in self._covered)
        return (left, 0, max(width - left - right, 1), height)

    def _centre_beside_panel(
        self, window_size: tuple[int, int], covered_left: float, covered_right: float
    ) -> None:
        """Shift the image so the camera target sits mid-way in the area the panels leave."""
        window_width = max(window_size[0], 1)
        shift = (covered_left - covered_right) / window_width
        self.state.camera.center_shift = min(max(shift, -MAX_CENTER_SHIFT), MAX_CENTER_SHIFT)

    def save_screenshot(self) -> Path:
        """Save what the window shows now (scene and panels) as PNG."""
        width, height = self.framebuffer_size()
        pixels = np.frombuffer(
            self.ctx.screen.read(viewport=(0, 0, width, height), components=3), dtype=np.uint8
        )
        path = self.screenshot_path or next_screenshot_path(output_folder(self.state))
        try:
            save_png(pixels.reshape(height, width, 3)[::-1], path)
        except OSError as error:
            self.state.report(f"could not save {path}: {error}", error=True, place="view")
            return path
        self.state.report(f"saved {path.absolute()}", place="view")
        return path

    def close(self) -> None:
        """Shut down ImGui, the trace and the window."""
        self.exporter.close()
        if self.trace:
            self.trace.close()
        imgui.backends.opengl3_shutdown()
        imgui.backends.glfw_shutdown()
        implot.destroy_context()
        imgui.destroy_context()
        glfw.terminate()
