"""What the side panel's Edit section holds between frames, and the running foot lock.

Plain data, no GL and no ImGui: the panel (:mod:`viewer.ui.edit_panel`) edits
it, and the operations on the selected motion (:mod:`viewer.edit.motion_document`)
detect contacts into it and run the foot lock it shows.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

from kinematics import Motion
from kinematics.edit.contacts import Contacts
from kinematics.edit.feet import LockResult

from .scene import LoadedMotion

DEFAULT_FALLOFF = 30
"""Frames a new key eases out over on each side, by default."""
MAX_FALLOFF = 600
"""The falloff slider's largest value, frames."""


@dataclass
class LockJob:
    """Locking the feet of one motion on a worker thread, with its progress and Cancel.

    Attributes
    ----------
    loaded : LoadedMotion
        The motion being locked.
    source : Motion
        ``loaded.motion`` when the job started: the result is dropped if it changed since.
    done, total : int
        Frames solved so far, and of all.
    cancelled : bool
        Set by Cancel; the solver stops at the next frame.
    result : LockResult or None
        Once the thread finished without being cancelled.
    error : str or None
        Why the thread failed.
    """

    loaded: LoadedMotion
    source: Motion
    done: int = 0
    total: int = 0
    cancelled: bool = False
    result: LockResult | None = None
    error: str | None = None
    thread: threading.Thread | None = field(default=None, repr=False)

    def progress(self, done: int, total: int) -> bool:
        """The solver's progress callback: note how far it is; ``False`` stops it."""
        self.done, self.total = done, total
        return not self.cancelled

    @property
    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    @property
    def fraction(self) -> float:
        return self.done / self.total if self.total else 0.0


@dataclass
class EditControls:
    """The Edit section's fields and the contacts previewed on the timeline.

    Attributes
    ----------
    falloff : int
        Frames a new key eases out over on each side.
    selected_key : int or None
        Frame (0-based) of the selected key of the selected motion.
    height, speed : float or None
        Contact thresholds (file units above the ground, file units per
        second); None until contacts are first detected (then the library's defaults).
    contacts : Contacts or None
        The latest detected contacts, of ``contacts_of``.
    contacts_of : Motion or None
        The motion the contacts were detected on (they are shown only for it).
    lock : LockJob or None
        Locking the feet, while it runs.
    curve_bone : int or None
        The bone whose dofs the Curves section plots; None until chosen (then
        the selected target's effector, or the first bone below the root with rotations).
    """

    falloff: int = DEFAULT_FALLOFF
    selected_key: int | None = None
    height: float | None = None
    speed: float | None = None
    contacts: Contacts | None = None
    contacts_of: Motion | None = field(default=None, repr=False)
    lock: LockJob | None = None
    curve_bone: int | None = None

    def shown_contacts(self, loaded: LoadedMotion | None) -> Contacts | None:
        """The detected contacts, when they belong to ``loaded``'s shown motion."""
        if loaded is None or self.contacts_of is not loaded.motion:
            return None
        return self.contacts
