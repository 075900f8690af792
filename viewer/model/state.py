"""Everything the user interface edits, in one plain object without GL.

The render loop reads it and the panels and input handlers write it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from kinematics import Posture
from kinematics.core.motion import CMU_FRAME_RATE

from .autosave import AutosaveControls
from .camera import OrbitCamera
from .edit_controls import EditControls
from .edit_history import EditHistory
from .export_controls import ExportControls
from .file_browser import FileBrowser
from .ik_controls import IKControls
from .ik_session import IKSession
from .layout import PanelState
from .scene import LoadedMotion, Scene

MIN_SPEED = 0.1
MAX_SPEED = 4.0
FPS_SMOOTHING = 0.1


@dataclass
class Playback:
    """A playback clock counted in (fractional) frames of the motion.

    Attributes
    ----------
    position : float
        Current place in frames from the first frame (0-based).
    playing : bool
    speed : float
        Playback rate relative to the motion's own frame rate, 0.1 to 4.
    loop : bool
        Wrap around at the end instead of stopping.
    """

    position: float = 0.0
    playing: bool = True
    speed: float = 1.0
    loop: bool = True

    @property
    def frame(self) -> int:
        """The frame shown now (0-based)."""
        return int(self.position)

    def advance(self, seconds: float, frame_rate: float, num_frames: int) -> None:
        """Move the clock on by ``seconds`` of real time if playing.

        Parameters
        ----------
        seconds : float
            Real time since the previous frame.
        frame_rate : float
            The motion's frames per second.
        num_frames : int
            Length of the motion.
        """
        if not self.playing or num_frames < 1:
            return
        self.position += seconds * frame_rate * self.speed
        if self.position >= num_frames:
            if self.loop:
                self.position %= num_frames
            else:
                self.position = num_frames - 1
                self.playing = False

    def seek(self, frame: int, num_frames: int) -> None:
        """Jump to frame ``frame`` (clamped to the motion)."""
        self.position = float(min(max(frame, 0), max(num_frames - 1, 0)))

    def toggle(self, num_frames: int) -> None:
        """Play or pause; playing from the last frame without looping starts again at the first."""
        if not self.playing and not self.loop and self.frame >= num_frames - 1:
            self.seek(0, num_frames)
        self.playing = not self.playing

    def step(self, frames: int, num_frames: int) -> None:
        """Pause and move by whole ``frames`` (negative steps back), wrapping if looping."""
        self.playing = False
        target = self.frame + frames
        if self.loop and num_frames:
            target %= num_frames
        self.seek(target, num_frames)


@dataclass
class DisplayOptions:
    """What is drawn and how the camera behaves.

    Attributes
    ----------
    joints : bool
        Spheres at the joints.
    shadows : bool
        The character's shadow.
    grid : bool
        Grid lines on the floor.
    follow_root : bool
        The camera target moves with the root.
    """

    joints: bool = True
    shadows: bool = True
    grid: bool = True
    follow_root: bool = True


@dataclass
class FrameStats:
    """Frame-time readout, exponentially smoothed.

    Attributes
    ----------
    frame_ms : float
        Wall time between rendered frames, milliseconds.
    fps : float
        Frames per second, ``1000 / frame_ms``.
    last_ms : float
        The last frame's own duration, milliseconds (0 after a wait).
    work_ms : float
        The work of the frame drawn now, milliseconds, from polling its input
        to its trace record: what it costs before the swap, which waits for
        the display (the headroom is the display's frame time less this).
    waits : int
        Times the window waited for input instead of drawing (render on demand).
    waited : float
        Seconds waited since the frame before this one.
    """

    frame_ms: float = 0.0
    fps: float = 0.0
    last_ms: float = 0.0
    work_ms: float = 0.0
    waits: int = 0
    waited: float = 0.0

    def record(self, seconds: float) -> None:
        """Fold the duration of the last frame into the readout (0: none, e.g. after a wait)."""
        self.last_ms = max(seconds, 0.0) * 1000.0
        if seconds <= 0.0:
            return
        ms = seconds * 1000.0
        self.frame_ms = (
            ms if self.frame_ms == 0.0 else self.frame_ms + FPS_SMOOTHING * (ms - self.frame_ms)
        )
        self.fps = 1000.0 / self.frame_ms


PLACES = ("files", "chains", "pins", "ik", "bake", "view", "edit")
"""Where the panels show messages: under the files list, the chain rows, the pins, the IK
switch, the bake and save buttons, the view buttons, and the Edit section (undo, keys, feet)."""


@dataclass(frozen=True)
class Message:
    """A line shown next to the control it is about.

    Attributes
    ----------
    text : str
    error : bool
    """

    text: str
    error: bool = False


@dataclass
class UnsavedPrompt:
    """A question waiting for the user: what to do with unsaved (baked) motions.

    Attributes
    ----------
    action : {"quit", "open"}
        What the user asked for when the prompt came up.
    paths : list of str
        Files to open once answered (``action="open"``).
    """

    action: str
    paths: list[str] = field(default_factory=list)


@dataclass
class ViewerState:
    """The viewer's whole editable state.

    Attributes
    ----------
    scene : Scene or None
        What is loaded; ``None`` when nothing could be opened.
    motion_index : int
        Index into ``scene.motions`` of the motion played.
    playback : Playback
    display : DisplayOptions
    camera : OrbitCamera
    messages : dict of str to Message
        The latest message of each place of the panels (:data:`PLACES`),
        shown next to the control it is about.
    latest : str or None
        The place of the latest message.
    stats : FrameStats
    rendered_frames : int
        Number of frames drawn since start.
    ik : IKSession
        Chains, targets, the solver's options and the running solution.
    ik_controls : IKControls
        Target selection, hover and drag, and the IK panel's fields.
    prompt : UnsavedPrompt or None
        The unsaved-changes question shown now, if any.
    panels : PanelState
        Which docked panels are open.
    browser : FileBrowser or None
        The in-window file browser, while it is shown.
    export : ExportControls
        The "Export video..." form and the running export's progress.
    edit : EditControls
        The Edit section's fields, detected contacts and the running foot lock.
    history : EditHistory
        Undo and redo of every edit, in the order they were made.
    autosave : AutosaveControls
        The autosave of the session's edits and, at start, the offer of one
        a killed viewer left (:mod:`viewer.edit.recovery`).
    """

    scene: Scene | None = None
    motion_index: int = 0
    playback: Playback = field(default_factory=Playback)
    display: DisplayOptions = field(default_factory=DisplayOptions)
    camera: OrbitCamera = field(default_factory=OrbitCamera)
    messages: dict[str, Message] = field(default_factory=dict)
    latest: str | None = None
    stats: FrameStats = field(default_factory=FrameStats)
    rendered_frames: int = 0
    ik: IKSession = field(default_factory=IKSession)
    ik_controls: IKControls = field(default_factory=IKControls)
    prompt: UnsavedPrompt | None = None
    panels: PanelState = field(default_factory=PanelState)
    browser: FileBrowser | None = None
    export: ExportControls = field(default_factory=ExportControls)
    edit: EditControls = field(default_factory=EditControls)
    history: EditHistory = field(default_factory=EditHistory)
    autosave: AutosaveControls = field(default_factory=AutosaveControls)

    def motion(self) -> LoadedMotion | None:
        """The selected motion, or ``None`` without any."""
        if self.scene is None or not self.scene.motions:
            return None
        return self.scene.motions[min(self.motion_index, len(self.scene.motions) - 1)]

    def num_frames(self) -> int:
        """Frames in the selected motion (0 without one)."""
        loaded = self.motion()
        return loaded.motion.num_frames if loaded else 0

    def first_frame(self) -> int:
        """The file's number of the selected motion's first frame (1 without a motion).

        Every frame number the viewer shows or takes (slider, fields, options,
        messages, trace) is the motion file's own number; ``playback.frame``
        is the 0-based index.
        """
        loaded = self.motion()
        return loaded.motion.first_frame if loaded else 1

    def frame_number(self) -> int:
        """The file's number of the frame shown now."""
        return self.first_frame() + self.playback.frame

    def last_frame(self) -> int:
        """The file's number of the selected motion's last frame."""
        return self.first_frame() + max(self.num_frames() - 1, 0)

    def seek_number(self, number: int) -> None:
        """Show the frame numbered ``number`` in the file (clamped to the motion)."""
        self.playback.seek(number - self.first_frame(), self.num_frames())

    def frame_rate(self) -> float:
        """Frames per second of the selected motion (CMU's 120 without one)."""
        loaded = self.motion()
        return loaded.motion.frame_rate if loaded else CMU_FRAME_RATE

    def posture(self) -> Posture | None:
        """The posture of the frame shown now, the rest posture without motions."""
        if self.scene is None:
            return None
        loaded = self.motion()
        if loaded is None:
            return Posture.rest(self.scene.skeleton)
        return loaded.motion.posture(min(self.playback.frame, loaded.motion.num_frames - 1))

    def shown_posture(self) -> Posture | None:
        """What is drawn: the IK solution (or the closest pose of a solve going on) while IK
        is active, else :meth:`posture`."""
        shown = self.ik.shown() if self.ik.active() else None
        return shown if shown is not None else self.posture()

    def unsaved(self) -> list[str]:
        """Names of the motions with baked changes not yet saved."""
        if self.scene is None:
            return []
        return [loaded.name for loaded in self.scene.motions if loaded.modified]

    def floor_height(self) -> float:
        """Floor y of the selected motion (or the rest posture), metres."""
        loaded = self.motion()
        if loaded is not None:
            return loaded.floor_height
        return self.scene.rest_floor_height if self.scene else 0.0

    def select(self, index: int) -> None:
        """Play motion ``index`` from its start."""
        self.motion_index = index
        self.playback.seek(0, self.num_frames())

    def report(self, message: str, error: bool = False, place: str = "files") -> None:
        """Show ``message`` at ``place`` (one of :data:`PLACES`), replacing what was there."""
        self.messages[place] = Message(message, error)
        self.latest = place

    def resolve(self, place: str) -> None:
        """Clear an error shown at ``place``: what caused it was put right."""
        if place in self.messages and self.messages[place].error:
            del self.messages[place]

    @property
    def message(self) -> str:
        """The latest message's text ("" for none); for a failed open ``FILE:LINE: message``."""
        shown = self.messages.get(self.latest)
        return shown.text if shown else ""

    @property
    def message_is_error(self) -> bool:
        """Whether the latest message is an error."""
        shown = self.messages.get(self.latest)
        return bool(shown and shown.error)

    def time(self) -> float:
        """Time of the shown frame in seconds from the motion's start."""
        return self.playback.frame / self.frame_rate()
