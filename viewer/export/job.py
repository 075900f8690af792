"""Exporting a range of the motion as video, GIF or PNG files, one frame at a time.

An :class:`Export` renders the frames of its own copy of the viewer state
offscreen (:class:`viewer.render.headless.OffscreenView`) and hands them to a writer
(:mod:`viewer.export.encoders`). Each :meth:`Export.step` makes one frame, so the
same job runs to the end headless (:func:`run_export`) or a few frames per
window frame in the viewer (:mod:`viewer.ui.export_panel`).

Frames are sampled in time: at ``fps`` frames per second the k-th frame
shows the motion at ``t = k / fps`` from the first frame of the range,
taking the nearest frame of the motion (:func:`sample_indices`); at the
motion's own rate that is every frame.
"""

from __future__ import annotations

import copy
import math
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from kinematics.core.frame_range import FrameRange
from kinematics.formats.atomic import check_writable
from kinematics.formats.gltf.write import write_gltf

from ..model.export_controls import Progress
from ..model.ik_controls import IKControls
from ..model.ik_session import IKSession
from ..model.state import Playback, ViewerState
from ..render.frame import current_points, frame_camera, update_ik
from ..render.headless import OffscreenView
from .encoders import WRITERS, check_gif_rate, export_format, gif_frame_rates
from .overlay import Overlays, draw_overlays

GIF_DEFAULT_FPS = 25.0
PANEL_WORDS = {"--frames": "Frames", "--size": "Size", "--fps": "Frame rate", "--video": "File"}
"""The export panel's names of the command line's options, for its messages."""
"""A GIF's frame rate when none is given (at most the motion's)."""
GROUND = np.array([1.0, 0.0, 1.0])
"""Keeps the ground-plane components of a point (the camera follows the root on the floor)."""


@dataclass(frozen=True)
class ExportSettings:
    """What to export and how.

    Attributes
    ----------
    path : Path
        ``OUT.mp4``, ``OUT.gif`` or ``OUT_%04d.png`` (:func:`viewer.export.encoders.export_format`).
    first, last : int
        The range, the motion file's frame numbers, ``last`` included.
    fps : float
        Frames per second of the export, at most the motion's.
    size : tuple of int
        Width and height in pixels.
    overlays : Overlays
    target_ends : tuple
        Per IK target, where it is dragged to over the export (file units,
        shape (3,)), or ``None`` to leave it where it is.
    """

    path: Path
    first: int
    last: int
    fps: float
    size: tuple[int, int]
    overlays: Overlays = field(default_factory=Overlays)
    target_ends: tuple = ()

    @property
    def format(self) -> str:
        """``mp4``, ``gif`` or ``png``."""
        return export_format(self.path)


def check_output(path: Path, size: tuple[int, int]) -> str:
    """Check what can be checked before any file is read; returns the format.

    Raises
    ------
    ValueError
        For an unknown extension, or an odd width or height for H.264.
    OSError
        When ``path`` cannot be written (a folder, a missing folder, no permission).
    """
    kind = export_format(path)
    if kind == "mp4" and (size[0] % 2 or size[1] % 2):
        raise ValueError(f"--size {size[0]}x{size[1]}: H.264 video needs an even width and height")
    check_writable(path)
    return kind


def default_fps(kind: str, motion_rate: float) -> float:
    """The export rate when none is given: the motion's, or the fastest GIF rate up to 25."""
    if kind == "gif":
        rates = gif_frame_rates(min(GIF_DEFAULT_FPS, motion_rate))
        return rates[0] if rates else 1.0
    return motion_rate


def check_fps(kind: str, fps: float, motion_rate: float, name: str) -> None:
    """``ValueError`` unless ``fps`` is positive, at most the motion's rate, and fits ``kind``."""
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"--fps must be a positive number of frames per second, got {fps:g}")
    if fps > motion_rate * (1 + 1e-9):
        raise ValueError(
            f"--fps {fps:g} is more than the {motion_rate:g} frames per second of {name}"
        )
    if kind == "gif":
        check_gif_rate(fps)


def sample_indices(first: int, last: int, motion_rate: float, fps: float) -> np.ndarray:
    """The motion frames of an export, 0-based indices.

    Frame ``k`` of the export shows time ``t = k / fps`` after frame
    ``first``: the nearest frame of the motion, ``first + round(k * motion_rate / fps)``,
    for every ``t`` up to frame ``last``.

    Parameters
    ----------
    first, last : int
        0-based indices, ``first <= last``.
    motion_rate, fps : float
        Frames per second of the motion and of the export (``fps <= motion_rate``).

    Returns
    -------
    indices : ndarray of int, shape (N,)
        Increasing, distinct, from ``first``; ``N = floor((last - first) * fps / motion_rate) + 1``.
    """
    spacing = motion_rate / fps
    count = math.floor((last - first) / spacing + 1e-9) + 1
    indices = first + np.floor(np.arange(count) * spacing + 0.5).astype(int)
    return np.minimum(indices, last)


def export_state(state: ViewerState, paused_at: int | None = None) -> ViewerState:
    """A copy of ``state`` that an export can play and solve without touching the original.

    The scene (skeletons and motions) is shared, read-only; playback, camera,
    display options and the IK targets, pins and solution are copies (a pose
    made by dragging a joint on one frame is left out: the video plays the
    motion), and nothing is hovered, selected or dragged. The camera's shift
    beside the panels is dropped.
    """
    ik = state.ik
    session = IKSession(
        enabled=ik.enabled,
        targets=[
            replace(target, position=np.array(target.position, dtype=float))
            for target in ik.targets
        ],
        options=ik.options,
        solution=ik.solution,
        # the motion as it plays: with the pins, without the pose of one frame
        posing=replace(
            ik.posing, pins=[held.copy() for held in ik.posing.pins], drag=None, posed=()
        ),
    )
    camera = copy.deepcopy(state.camera)
    camera.center_shift = 0.0
    return ViewerState(
        scene=state.scene,
        motion_index=state.motion_index,
        playback=Playback(position=float(state.playback.frame), playing=False),
        display=copy.copy(state.display),
        camera=camera,
        ik=session,
        ik_controls=IKControls(),
    )


class Export:
    """A running export of ``settings`` from ``state``.

    Parameters
    ----------
    state : ViewerState
        What to export: its scene, motion, IK targets, display options and
        camera as they are now (a copy is taken, :func:`export_state`).
    settings : ExportSettings
        Checked already (:func:`settings_for`).
    view : OffscreenView
        Where frames are drawn; resized to ``settings.size``. Not released here.
    """

    def __init__(self, state: ViewerState, settings: ExportSettings, view: OffscreenView):
        self.settings = settings
        self.state = export_state(state)
        first = settings.first - state.first_frame()
        last = settings.last - state.first_frame()
        self.indices = sample_indices(first, last, state.frame_rate(), settings.fps)
        self.starts = [np.array(t.position, dtype=float) for t in self.state.ik.targets]
        self.view = view
        view.resize(settings.size)
        self.progress = Progress(0, len(self.indices), settings.first)
        self._root = self._root_now()
        self._began: float | None = None
        self.writer = WRITERS[settings.format](settings.path, settings.size, settings.fps)

    @property
    def finished(self) -> bool:
        """Whether every frame was written (the file is not yet in place before :meth:`finish`)."""
        return self.progress.done >= self.progress.total

    def step(self) -> None:
        """Render and write the next frame."""
        k = self.progress.done
        if self._began is None:
            self._began = time.perf_counter()
        state = self.state
        state.playback.seek(int(self.indices[k]), state.num_frames())
        self._move_targets(k)
        update_ik(state)
        self._follow_root()
        image = draw_overlays(self.view.render(state), state, self.settings.overlays)
        self.writer.write(image, state.frame_number())
        done = k + 1
        elapsed = time.perf_counter() - self._began
        self.progress = Progress(
            done,
            self.progress.total,
            state.frame_number(),
            elapsed / done * (len(self.indices) - done),
        )

    def finish(self, cancelled=None) -> bool:
        """Put the file in place (call once :attr:`finished`); may run on another thread.

        Parameters
        ----------
        cancelled : callable, optional
            Asked before the file is put in place; when it returns True
            nothing is written (the temporary file goes).

        Returns
        -------
        written : bool
            Whether the file is in place.
        """
        return self.writer.finish(cancelled)

    def cancel(self) -> None:
        """Stop; whatever was written so far is removed."""
        self.writer.abort()

    def _move_targets(self, k: int) -> None:
        """Targets with an end in the settings are dragged there over the export.

        Along a straight line, eased in and out (smoothstep): the drag starts
        and stops gently, so the chain is seen settling on the target at the end.
        """
        u = k / max(len(self.indices) - 1, 1)
        share = u * u * (3.0 - 2.0 * u)
        for target, start, end in zip(
            self.state.ik.targets, self.starts, self.settings.target_ends, strict=False
        ):
            if end is not None:
                target.position = start + (np.asarray(end, dtype=float) - start) * share

    def _follow_root(self) -> None:
        """Move the camera with the root on the floor, as the window does with "Follow root"."""
        root = self._root_now()
        if self.state.display.follow_root and root is not None and self._root is not None:
            self.state.camera.target = self.state.camera.target + root - self._root
        self._root = root

    def _root_now(self) -> np.ndarray | None:
        """The root's ground position in the frame shown now, metres (``None``: no skeleton)."""
        points = current_points(self.state)
        return None if points is None else points.end[0] * GROUND


def settings_for(
    state: ViewerState,
    path: Path,
    size: tuple[int, int],
    frames=None,
    fps: float | None = None,
    overlays: Overlays | None = None,
    target_ends: tuple = (),
) -> ExportSettings:
    """Check an export of the selected motion and fill in the defaults.

    Parameters
    ----------
    state : ViewerState
    path : Path
    size : tuple of int
    frames : kinematics.core.frame_range.FrameRange, optional
        The range (the motion file's frame numbers; a step sets the rate to
        the motion's divided by it); the whole motion by default.
    fps : float, optional
        The export's rate; see :func:`default_fps`.
    overlays : Overlays, optional
    target_ends : tuple
        See :attr:`ExportSettings.target_ends`.

    Raises
    ------
    ValueError
        No motion, a range outside the motion or empty, a bad rate, size or name.
    OSError
        When ``path`` cannot be written.
    """
    kind = check_output(path, size)
    loaded = state.motion()
    if loaded is None:
        raise ValueError("no motion is open to export")
    rate = state.frame_rate()
    if frames is not None:
        indices = frames.indices(loaded.motion, loaded.name)
        if len(indices) == 0:
            raise ValueError("--frames: the range holds no frame")
        first, last = int(indices[0]), int(indices[-1])
        if frames.step > 1:
            if fps is not None:
                raise ValueError("give either a --frames step or --fps, not both")
            fps = rate / frames.step
    else:
        first, last = 0, state.num_frames() - 1
    fps = default_fps(kind, rate) if fps is None else float(fps)
    check_fps(kind, fps, rate, loaded.name)
    if len(target_ends) > len(state.ik.targets):
        raise ValueError(f"{len(target_ends)} --target-to for {len(state.ik.targets)} --chain")
    return ExportSettings(
        path=Path(path),
        first=state.first_frame() + first,
        last=state.first_frame() + last,
        fps=fps,
        size=size,
        overlays=overlays or Overlays(),
        target_ends=tuple(target_ends),
    )


def run_export(state: ViewerState, settings: ExportSettings, samples: int | None = None) -> int:
    """Export headless: the camera framed on the first frame as ``--screenshot`` frames it.

    Returns
    -------
    frames : int
        Frames written.
    """
    state.seek_number(settings.first)
    update_ik(state)
    frame_camera(state)
    view = OffscreenView(settings.size, samples=samples)
    try:
        job = Export(state, settings, view)
        try:
            while not job.finished:
                job.step()
        except BaseException:
            job.cancel()
            raise
        job.finish()
        return job.progress.done
    finally:
        view.release()


FRAME_BUDGET = 0.04
"""Seconds of export work per window frame: the window keeps drawing at about 20 fps."""


class Finishing:
    """An export's :meth:`Export.finish` running on a worker thread.

    Ending the file (ffmpeg flushing its last frames, the rename) takes
    longer than a window frame, so the window only polls :attr:`done`.

    Parameters
    ----------
    job : Export
        Every frame written (:attr:`Export.finished`).
    """

    def __init__(self, job: Export):
        self.job = job
        self.cancelled = threading.Event()
        self.written = False
        self.error: Exception | None = None
        self._thread = threading.Thread(target=self._run, name="export-finish", daemon=True)
        self._thread.start()

    @property
    def done(self) -> bool:
        """Whether the worker has ended: the file is in place, or cancelled, or failed."""
        return not self._thread.is_alive()

    def cancel(self) -> None:
        """Ask for nothing to be written; the worker still ends on its own (poll :attr:`done`)."""
        self.cancelled.set()

    def wait(self) -> None:
        """Block until the worker has ended (the window is closing)."""
        self._thread.join()

    def _run(self) -> None:
        try:
            self.written = self.job.finish(self.cancelled.is_set)
        except Exception as error:  # any failure at all is the window's to report
            self.error = error


class ExportRunner:
    """Runs the export the Files panel asks for in the window, a few frames per window frame.

    Frames are drawn on the window's own GL context into an offscreen target,
    between two window frames, and the writers encode them as they come
    (ffmpeg in its own process); so the window thread only renders and hands
    over pixels, and the window stays responsive (:data:`FRAME_BUDGET`).
    Once every frame is written the file is finished on a worker thread
    (:class:`Finishing`), the panel showing "finishing..." meanwhile; Cancel
    still writes nothing then.

    Parameters
    ----------
    ctx : moderngl.Context
        The window's context.
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self.view: OffscreenView | None = None
        self.job: Export | None = None
        self.finishing: Finishing | None = None

    @property
    def running(self) -> bool:
        """Whether an export is under way, finishing included (the window keeps drawing)."""
        return self.job is not None

    def advance(
        self,
        state: ViewerState,
        start: bool = False,
        cancel: bool = False,
        budget: float = FRAME_BUDGET,
    ) -> None:
        """Start, step, finish or cancel the export, for about ``budget`` seconds.

        ``start`` and ``cancel``: the panel asked for them this frame.
        """
        controls = state.export
        if cancel and self.finishing is not None:
            self.finishing.cancel()
        elif cancel and self.job is not None:
            self._stop(state, f"export cancelled; {self.job.settings.path} was not written")
        if start and self.job is None:
            self._start(state)
        if self.finishing is not None:
            self._poll_finishing(state)
        if self.job is None or self.finishing is not None:
            return
        began = time.perf_counter()
        try:
            while not self.job.finished and time.perf_counter() - began < budget:
                self.job.step()
            if self.job.finished:
                self.finishing = Finishing(self.job)
                controls.progress = replace(self.job.progress, finishing=True)
                state.report(f"finishing {self.job.settings.path.name}...")
            else:
                controls.progress = self.job.progress
                state.report("exporting " + self.job.progress.describe())
        except (OSError, ValueError) as error:
            self._stop(state, f"export failed: {error}", error=True)
        finally:
            self.ctx.screen.use()

    def close(self) -> None:
        """Cancel a running export (the window is closing); a finishing one is waited for."""
        if self.finishing is not None:
            self.finishing.cancel()
            self.finishing.wait()
        elif self.job is not None:
            self.job.cancel()
        self.job, self.finishing = None, None

    def _poll_finishing(self, state: ViewerState) -> None:
        """Report the finished file once the worker has ended."""
        finishing = self.finishing
        if not finishing.done:
            return
        path = self.job.settings.path
        if finishing.error is not None:
            state.report(f"export failed: {finishing.error}", error=True)
        elif finishing.written:
            count = self.job.progress.done
            fps = self.job.settings.fps
            state.report(f"saved {path.absolute()} ({count} frames, {fps:g} fps)")
        else:
            state.report(f"export cancelled; {path} was not written")
        self.job, self.finishing, state.export.progress = None, None, None

    def _start(self, state: ViewerState) -> None:
        controls = state.export
        try:
            settings = settings_for(
                state,
                Path(controls.path).expanduser(),
                (int(controls.size[0]), int(controls.size[1])),
                FrameRange(*controls.frames),
                controls.fps or None,
                Overlays(**controls.overlays),
            )
            if settings.format == "glb":  # the motion itself, at once: nothing to render
                state.report(write_gltf_range(state, settings))
                return
            if self.view is None:
                self.view = OffscreenView(settings.size, ctx=self.ctx)
            self.job = Export(state, settings, self.view)
        except (OSError, ValueError) as error:
            state.report(in_panel_words(str(error)), error=True)
            return
        controls.progress = self.job.progress
        state.report("exporting " + self.job.progress.describe())

    def _stop(self, state: ViewerState, message: str, error: bool = False) -> None:
        self.job.cancel()
        self.job, state.export.progress = None, None
        state.report(message, error=error)


def write_gltf_range(state: ViewerState, settings: ExportSettings) -> str:
    """Write the export's range of the selected motion as glTF (with the capsule mesh).

    Every frame of the range at the motion's own rate (the form's rate and
    size are for video); the file is written atomically. Returns the message.
    """
    loaded = state.motion()
    motion = loaded.motion
    first = settings.first - motion.first_frame
    last = settings.last - motion.first_frame
    done = write_gltf(
        settings.path,
        state.scene.skeleton,
        {Path(loaded.name).stem: motion.frames(first, last)},
        mesh=True,
    )
    return (
        f"exported frames {settings.first}-{settings.last} to {settings.path} "
        f"(glTF, {done.metres_per_unit:.4g} m per file unit, {done.up} up)"
    )


def in_panel_words(message: str) -> str:
    """A check's message with the command line's option names as the export panel names them."""
    for option, field_name in PANEL_WORDS.items():
        message = message.replace(option, field_name)
    return message
