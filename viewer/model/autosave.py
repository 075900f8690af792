"""The autosave of the session's edits, as data: where it lives, what it holds, the offer. No GL.

While the window is open, the edited motions (their base and keys and
locks), the IK targets, the pins and the frame shown are kept in the user's state
folder, ``$XDG_STATE_HOME/kinematics-viewer/`` (``~/.local/state/kinematics-viewer/``
by default), in one folder per set of files the viewer was started with
(:func:`autosave_folder`). A viewer killed or crashed leaves it behind, and
the next start with the same files offers it back (:class:`RecoveryOffer`).
Writing and reading the folder is :mod:`viewer.edit.autosave_files`; when
it is written, offered and recovered, :mod:`viewer.edit.recovery`.
"""

from __future__ import annotations

import hashlib
import os
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinematics import Motion
from kinematics.edit.edits import Edits
from kinematics.edit.sidecar import PinPlace

APP_FOLDER = "kinematics-viewer"
"""The viewer's folder in the user's state folder."""
INTERVAL = 2.0
"""Seconds at least between two autosaves (an edit waits at most this long to be kept)."""


def state_home(environ: Mapping[str, str] | None = None) -> Path:
    """The user's state folder: ``$XDG_STATE_HOME``, else ``~/.local/state``.

    A relative ``XDG_STATE_HOME`` is ignored, as the XDG base directory
    specification asks.
    """
    environ = os.environ if environ is None else environ
    home = environ.get("XDG_STATE_HOME", "")
    if home and Path(home).is_absolute():
        return Path(home)
    return Path(environ.get("HOME") or Path.home()) / ".local" / "state"


def autosave_key(files: Sequence[str | Path]) -> str:
    """The name of the autosave folder of ``files``: the first one's stem and a hash of all.

    The hash is of the files' absolute paths in the order given, so the
    same files opened from another working folder share the folder.
    """
    paths = [str(Path(path).absolute()) for path in files]
    digest = hashlib.sha256("\n".join(paths).encode("utf-8", "surrogateescape")).hexdigest()
    first = Path(paths[0]).stem if paths else "none"
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in first)[:32]
    return f"{stem or 'files'}-{digest[:16]}"


def autosave_folder(files: Sequence[str | Path], environ: Mapping[str, str] | None = None) -> Path:
    """Where the autosave of a session started with ``files`` lives."""
    return state_home(environ) / APP_FOLDER / autosave_key(files)


@dataclass(frozen=True, eq=False)
class MotionSnapshot:
    """One motion of the scene as the autosave keeps it.

    Attributes
    ----------
    name : str
        Its name in the motion list.
    path : Path or None
        The file it was read from (None for the bundled files).
    modified : bool
        Edited and not saved: only such a motion's data is written.
    base : Motion or None
        The motion before its keys (the shown one is ``apply_keys(base, edits.keys)``);
        None when read back for a motion without unsaved edits (its data is not kept).
    edits : Edits
        Its keys and locks.
    """

    name: str
    path: Path | None
    modified: bool
    base: Motion | None
    edits: Edits


@dataclass(frozen=True, eq=False)
class TargetSnapshot:
    """One IK target as the autosave keeps it.

    Attributes
    ----------
    chain : str
        ``BASE:EFFECTOR``.
    reference : {"world", "character"}
    orientation : {"free", "hold", "set"}
    position : ndarray, shape (3,)
        At the frame shown, file units.
    rotation : ndarray, shape (3, 3) or None
        The effector's rotation to reach, when not free.
    """

    chain: str
    reference: str
    orientation: str
    position: np.ndarray
    rotation: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Snapshot:
    """What an autosave holds: the scene's motions, the IK targets, the pins and the frame shown.

    Attributes
    ----------
    files : tuple of str
        The absolute paths the viewer was started with (the folder's key).
    skeleton : str
        The scene's name (its skeleton file's name).
    source : {"asf", "bvh", "gltf"}
        The format of the skeleton: motions are kept as AMC or BVH.
    motions : tuple of MotionSnapshot
    targets : tuple of TargetSnapshot
    selected : int
        The selected motion.
    frame : int
        The frame shown, 0-based (where the targets' positions are).
    written : float
        When it was taken, seconds since the epoch.
    pins : dict of str to PinPlace
        The pinned bones by name, in the order pinned, and where each is held.
    """

    files: tuple[str, ...]
    skeleton: str
    source: str
    motions: tuple[MotionSnapshot, ...]
    targets: tuple[TargetSnapshot, ...]
    selected: int = 0
    frame: int = 0
    written: float = 0.0
    pins: Mapping[str, PinPlace] = field(default_factory=dict)

    @property
    def edited(self) -> tuple[MotionSnapshot, ...]:
        """The motions with unsaved edits."""
        return tuple(motion for motion in self.motions if motion.modified)

    def holds_edits(self) -> bool:
        """Whether there is anything to recover: an unsaved motion, an IK target or a pin."""
        return bool(self.edited or self.targets or self.pins)


@dataclass(frozen=True, eq=False)
class RecoveryOffer:
    """An autosave found at start, offered back until the user answers.

    Attributes
    ----------
    snapshot : Snapshot
        What it holds (motions read back from the folder).
    text : str
        The prompt's text: what can be recovered and from when.
    """

    snapshot: Snapshot
    text: str


@dataclass
class AutosaveJob:
    """Writing one snapshot on a worker thread.

    Attributes
    ----------
    snapshot : Snapshot
    error : str or None
        Why the write failed, once the thread is done.
    thread : threading.Thread or None
    """

    snapshot: Snapshot
    error: str | None = None
    thread: threading.Thread | None = field(default=None, repr=False)

    @property
    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()


@dataclass
class AutosaveControls:
    """The autosave of this session: its folder, what was last kept, the offer at start.

    Attributes
    ----------
    folder : Path or None
        Where it is kept; None keeps none (``--headless``, tests).
    files : tuple of str
        The absolute paths of the files the viewer was started with.
    kept : Snapshot or None
        The session as last kept (or as it started): an autosave is written
        only when the session differs from it.
    marks : tuple or None
        What of the session ``kept`` was taken from, comparable with ``==``
        (:func:`viewer.edit.recovery.session_marks`).
    kept_at : float or None
        When ``kept`` was last written (the monotonic clock, seconds); None before.
    job : AutosaveJob or None
        A write going on.
    offer : RecoveryOffer or None
        An autosave found at start, until the user recovers or discards it
        (nothing is written meanwhile).
    failed : bool
        A write failed and was reported (once: editing goes on without it).
    """

    folder: Path | None = None
    files: tuple[str, ...] = ()
    kept: Snapshot | None = None
    marks: tuple | None = None
    kept_at: float | None = None
    job: AutosaveJob | None = None
    offer: RecoveryOffer | None = None
    failed: bool = False
