"""The Files panel's "Export video..." form: format, file, range, size, rate, overlays, progress.

Edits :class:`viewer.model.export_controls.ExportControls`; Export and Cancel
it asks for (:class:`Requests`), and the window's
:class:`viewer.export.job.ExportRunner` carries them out.
"""

from __future__ import annotations

import math
from pathlib import Path

from imgui_bundle import imgui

from ..edit.bake_save import output_folder
from ..export.encoders import FORMATS
from ..export.overlay import OVERLAYS
from ..model.export_controls import ExportControls
from ..model.state import ViewerState
from .requests import Requests

FORMAT_LABELS = {"mp4": "MP4", "gif": "GIF", "png": "PNG files", "glb": "glTF"}
OVERLAY_LABELS = {"frame": "Frame and time", "error": "IK error", "plot": "Convergence plot"}
SUFFIXES = {"mp4": ".mp4", "gif": ".gif", "png": "_%04d.png", "glb": ".glb"}
"""What ends an output name of each format."""


def output_name(path: str, kind: str) -> str:
    """``path`` ending as format ``kind`` asks instead (``walk.gif`` -> ``walk.mp4``)."""
    for suffix in SUFFIXES.values():
        if path.lower().endswith(suffix.lower()):
            return path[: -len(suffix)] + SUFFIXES[kind]
    return str(Path(path).with_suffix("")) + SUFFIXES[kind]


def open_form(state: ViewerState) -> None:
    """Fill the form for the selected motion: all its frames, a file beside it."""
    controls = state.export
    loaded = state.motion()
    stem = Path(loaded.name).stem if loaded else "kinematics"
    controls.path = str(output_folder(state) / (stem + SUFFIXES[controls.format]))
    controls.frames = [state.first_frame(), state.last_frame()]
    controls.open = True


def export_section(state: ViewerState, requests: Requests) -> None:
    """The "Export video..." button, then the form or the running export's progress."""
    controls = state.export
    running = controls.progress is not None
    if requests.widget("export_video", imgui.button("Export video...")) and not running:
        if controls.open:
            controls.open = False
        else:
            open_form(state)
    if running:
        progress_rows(controls, requests)
    elif controls.open:
        form_rows(state, controls, requests)


def progress_rows(controls: ExportControls, requests: Requests) -> None:
    """The progress bar and Cancel; the message under them gives the frame and time left."""
    progress = controls.progress
    overlay = "finishing..." if progress.finishing else f"{progress.done} / {progress.total}"
    imgui.progress_bar(progress.fraction, imgui.ImVec2(-1, 0), overlay)
    requests.widget("export_progress")
    if requests.widget("export_cancel", imgui.button("Cancel export")):
        requests.export_cancel = True


def form_rows(state: ViewerState, controls: ExportControls, requests: Requests) -> None:
    """Format, file, range, size, rate, overlays and the Export button."""
    for index, kind in enumerate(FORMATS):
        if index:
            imgui.same_line()
        if requests.widget(
            f"export_{kind}", imgui.radio_button(FORMAT_LABELS[kind], controls.format == kind)
        ):
            controls.path = output_name(controls.path, kind)
            controls.format = kind
    changed, path = imgui.input_text("File", controls.path)
    requests.widget("export_path")
    if changed:
        controls.path = path
    changed, frames = imgui.input_int2("Frames", controls.frames)
    requests.widget("export_frames")
    if changed:
        controls.frames = list(frames)
    changed, size = imgui.input_int2("Size", controls.size)
    requests.widget("export_size")
    if changed:
        controls.size = list(size)
    rate = f"%.4g fps (0: {state.frame_rate():g}, a GIF's 25)"
    changed, fps = imgui.input_float("Rate", controls.fps, 0.0, 0.0, rate)
    requests.widget("export_fps")
    if changed and math.isfinite(fps):  # "nan" typed after a Ctrl+click is ignored
        controls.fps = max(fps, 0.0)
    for name in OVERLAYS:
        checked = imgui.checkbox(OVERLAY_LABELS[name], controls.overlays[name])
        controls.overlays[name] = requests.widget(f"export_overlay_{name}", checked)[1]
    if requests.widget("export_start", imgui.button("Export")):
        requests.export_start = True
