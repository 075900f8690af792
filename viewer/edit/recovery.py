"""Crash recovery: keeping the autosave of the session while it runs, offering it back at start.

The window calls :func:`poll_autosave` on every turn of its loop: when the
session's edits (the motions' documents and whether they are saved, the IK
targets, the pins) differ from what was last kept, and at least
:data:`~viewer.model.autosave.INTERVAL` seconds after the last autosave,
a snapshot is taken (references to the immutable motions and edits, copies
of the few target arrays) and written on a worker thread
(:mod:`viewer.edit.autosave_files`), so the frame never waits for it. A
clean quit removes the autosave (:func:`end_autosave`); a killed or crashed
viewer leaves it, and the next start with the same files offers it back
(:func:`start_autosave`, the prompt of :func:`viewer.ui.ik_panel.recovery_prompt`).

Recovering puts the motions' documents back, marked unsaved, the IK
targets with the frame shown, and the pins; the undo history starts from the recovered
session (nothing before it can be undone, and undoing later edits back to it
still leaves the motions unsaved).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from kinematics import Chain
from kinematics.formats.errors import failure_text
from kinematics.ik.reference import character_frame, to_character

from ..model.autosave import (
    INTERVAL,
    AutosaveJob,
    MotionSnapshot,
    RecoveryOffer,
    Snapshot,
    TargetSnapshot,
    autosave_folder,
)
from ..model.ik_session import TARGET_COLORS, IKTarget
from ..model.posing import IKPin
from ..model.scene import LoadedMotion
from ..model.state import ViewerState
from .autosave_files import MANIFEST, has_autosave, read_autosave, remove_autosave, write_autosave
from .motion_document import commit

MARK_DIGITS = 9
"""Decimals of a character target's anchor and rotation compared to notice a change
(they are recomputed as the character moves)."""


def take_snapshot(state: ViewerState) -> Snapshot:
    """The session of ``state`` as an autosave keeps it (the scene must be loaded)."""
    scene, pins = state.scene, state.ik.posing.pins
    motions = tuple(
        MotionSnapshot(loaded.name, loaded.path, loaded.modified, loaded.base, loaded.edits)
        for loaded in scene.motions
    )
    targets = tuple(
        TargetSnapshot(
            target.name,
            target.reference,
            target.orientation,
            target.position.copy(),
            None if target.rotation is None else target.rotation.copy(),
        )
        for target in state.ik.targets
    )
    return Snapshot(
        state.autosave.files,
        scene.name,
        scene.source,
        motions,
        targets,
        min(state.motion_index, max(len(motions) - 1, 0)),
        state.playback.frame,
        time.time(),
        {held.bone: held.place() for held in pins},
    )


def target_mark(target: IKTarget) -> tuple:
    """What of a target an autosave keeps, comparable with ``==``.

    A target that follows the character is compared in the character frame,
    so that playback, which moves it, is no change.
    """
    position, rotation = target.position, target.rotation
    if target.reference == "character" and target.frame is not None:
        heading = target.frame[0]
        position = np.round(to_character(position, target.frame), MARK_DIGITS)
        rotation = None if rotation is None else np.round(heading.T @ rotation, MARK_DIGITS)
    return (
        target.name,
        target.reference,
        target.orientation,
        position.tobytes(),
        None if rotation is None else rotation.tobytes(),
    )


def session_marks(state: ViewerState) -> tuple:
    """What the autosave depends on, comparable with ``==`` (cheap: called every frame).

    The motions are compared by the identity of their documents (a commit,
    an undo or a redo replaces them), which the kept snapshot holds on to.
    """
    motions = tuple(
        (loaded.name, loaded.path, id(loaded.base), id(loaded.edits), loaded.modified)
        for loaded in state.scene.motions
    )
    targets = tuple(target_mark(target) for target in state.ik.targets)
    pins = tuple(
        (held.bone, held.position.tobytes(), held.rotation.tobytes())
        for held in state.ik.posing.pins
    )
    return motions, targets, pins


def start_autosave(
    state: ViewerState, files: Sequence[str | Path], environ: Mapping[str, str] | None = None
) -> None:
    """Keep an autosave of this session, started with ``files``; offer back one left behind.

    An autosave that cannot be read (damaged, or of other files) is
    reported in one line and ignored (the next autosave replaces it).
    """
    auto = state.autosave
    if state.scene is None:
        return
    auto.files = tuple(str(Path(path).absolute()) for path in files)
    auto.folder = autosave_folder(auto.files, environ)
    auto.kept, auto.marks, auto.kept_at = take_snapshot(state), session_marks(state), None
    if not has_autosave(auto.folder):
        return
    try:
        snapshot = read_autosave(auto.folder, auto.files, state.scene.skeleton)
    except Exception as error:  # whatever the folder holds, the viewer opens all the same
        reason = failure_text(error, [auto.folder / MANIFEST])
        state.report(f"autosave ignored: {reason}", error=True)
        return
    if snapshot.holds_edits():
        auto.offer = RecoveryOffer(snapshot, offer_text(state, snapshot))


def poll_autosave(state: ViewerState, now: float | None = None) -> bool:
    """Start an autosave if the session changed and the last one is old enough.

    Parameters
    ----------
    state : ViewerState
    now : float, optional
        The monotonic clock, seconds (``time.monotonic()`` by default).

    Returns
    -------
    started : bool
        Whether a write started (or, with nothing left to recover, the autosave was removed).
    """
    auto = state.autosave
    if auto.folder is None or auto.offer is not None or state.scene is None:
        return False
    now = time.monotonic() if now is None else now
    if auto.job is not None:
        if auto.job.running:
            return False
        finish_job(state)
    if auto.kept_at is not None and now - auto.kept_at < INTERVAL:
        return False
    marks = session_marks(state)
    if marks == auto.marks:
        return False
    auto.kept, auto.marks, auto.kept_at = take_snapshot(state), marks, now
    if not auto.kept.holds_edits():  # all saved, no targets or pins: nothing to recover
        remove_autosave(auto.folder)
        return True
    job = AutosaveJob(auto.kept)
    folder, skeleton = auto.folder, state.scene.skeleton

    def work() -> None:
        try:
            write_autosave(folder, job.snapshot, skeleton)
        except Exception as error:  # reported in the window; editing goes on
            job.error = failure_text(error, [folder])

    job.thread = threading.Thread(target=work, name="autosave", daemon=True)
    auto.job = job
    job.thread.start()
    return True


def finish_job(state: ViewerState) -> None:
    """Wait for the autosave being written; report its failure (the first one only)."""
    auto = state.autosave
    job, auto.job = auto.job, None
    if job is None:
        return
    job.thread.join()
    if job.error is not None and not auto.failed:
        auto.failed = True
        state.report(
            f"could not keep an autosave of the edits ({job.error}); editing goes on without it",
            error=True,
        )


def end_autosave(state: ViewerState) -> None:
    """A clean quit: remove the autosave (kept while its offer from the start is unanswered)."""
    auto = state.autosave
    finish_job(state)
    if auto.offer is None:
        remove_autosave(auto.folder)


def answer_recovery(state: ViewerState, answer: str) -> None:
    """Carry out the reply to the recovery prompt: ``"recover"`` or ``"discard"``."""
    auto = state.autosave
    offer, auto.offer = auto.offer, None
    if offer is None:
        return
    if answer == "recover":
        recover(state, offer.snapshot)
    else:
        remove_autosave(auto.folder)
        state.report("discarded the autosaved edits")


def recover(state: ViewerState, snapshot: Snapshot) -> None:
    """Put the session of ``snapshot`` back: its motions marked unsaved, the targets, the pins,
    the frame.

    An edited motion replaces the document of the motion of the same name
    and file, or joins the scene (a motion opened during that session). The
    undo history starts here.
    """
    scene = state.scene
    names = []
    for saved in snapshot.edited:
        loaded = next(
            (m for m in scene.motions if (m.name, m.path) == (saved.name, saved.path)), None
        )
        if loaded is None:
            state.scene = scene = scene.with_motion(saved.name, saved.base, saved.path)
            loaded = scene.motions[-1]
        commit(state, loaded, "Recover edits", saved.base, saved.edits)
        loaded.floor_height = scene.floor_under(loaded.motion)
        names.append(saved.name)
    index = next((i for i, m in enumerate(scene.motions) if m.name == motion_name(snapshot)), None)
    if index is not None:
        state.select(index)
    state.playback.seek(snapshot.frame, state.num_frames())
    recover_targets(state, snapshot.targets)
    skeleton = scene.skeleton
    state.ik.posing.pins = [
        IKPin.kept(skeleton, bone, place) for bone, place in snapshot.pins.items()
    ]
    state.history.clear()  # also leaves the recovered motions unsaved until saved
    count, pinned = len(snapshot.targets), len(snapshot.pins)
    said = [", ".join(names)] if names else []
    said += [f"{count} IK target{'s' * (count != 1)}"] if count else []
    said += [f"{pinned} pin{'s' * (pinned != 1)}"] if pinned else []
    state.report(f"recovered {' and '.join(said)} from {when(snapshot.written)}", place="edit")


def motion_name(snapshot: Snapshot) -> str | None:
    """The name of the motion selected in ``snapshot``."""
    if not snapshot.motions:
        return None
    return snapshot.motions[min(snapshot.selected, len(snapshot.motions) - 1)].name


def recover_targets(state: ViewerState, targets: tuple[TargetSnapshot, ...]) -> None:
    """Make ``targets`` the IK targets, placed in the character frame of the frame shown."""
    skeleton, ik = state.scene.skeleton, state.ik
    posture = state.posture()
    frame = character_frame(skeleton, posture, ik.up)
    ik.targets = [
        IKTarget(
            Chain.parse(skeleton, saved.chain),
            saved.position.copy(),
            TARGET_COLORS[rank % len(TARGET_COLORS)],
            saved.reference,
            frame=frame,
            orientation=saved.orientation,
            rotation=None if saved.rotation is None else saved.rotation.copy(),
        )
        for rank, saved in enumerate(targets)
    ]
    ik.solution = ik.pending = ik.solved_inputs = ik.last = None
    state.ik_controls.targets_changed(len(ik.targets))
    state.panels.right_open = state.panels.right_open or bool(ik.targets)


def when(written: float, now: float | None = None) -> str:
    """``14:03:12 (5 minutes ago)``, with the date when not today."""
    now = time.time() if now is None else now
    local, today = time.localtime(written), time.localtime(now)
    shown = time.strftime("%H:%M:%S" if local[:3] == today[:3] else "%Y-%m-%d %H:%M", local)
    seconds = max(now - written, 0.0)
    for size, unit in ((86400, "day"), (3600, "hour"), (60, "minute"), (1, "second")):
        if seconds >= size or size == 1:
            count = int(seconds // size)
            return f"{shown} ({count} {unit}{'s' * (count != 1)} ago)"
    return shown


def frame_spans(frames: np.ndarray, first: int) -> str:
    """``1-40, 90`` for the sorted 0-based ``frames``, as the file numbers them."""
    spans, start = [], None
    for position, frame in enumerate(frames):
        if start is None:
            start = frame
        if position + 1 == len(frames) or frames[position + 1] != frame + 1:
            span = f"{first + start}" if start == frame else f"{first + start}-{first + frame}"
            spans.append(span)
            start = None
    return ", ".join(spans)


def motion_summary(saved: MotionSnapshot, opened: LoadedMotion | None) -> str:
    """What an autosaved motion holds: its keys, locks and frames changed from its file."""
    keys, locks = len(saved.edits.keys), len(saved.edits.locks)
    said = []
    if keys:
        said.append(f"{keys} key{'s' * (keys != 1)}")
    if locks:
        said.append(f"{locks} foot lock{'s' * (locks != 1)}")
    base = None if opened is None else opened.base
    if base is None:
        said.append("opened in that session")
    elif base.angles.shape == saved.base.angles.shape:
        changed = np.flatnonzero(
            ~np.isclose(base.angles, saved.base.angles, rtol=1e-9, atol=1e-9).all(axis=(1, 2))
            | ~np.isclose(base.translation, saved.base.translation, rtol=1e-9, atol=1e-9).all(
                axis=(1, 2)
            )
        )
        if len(changed):
            said.append(f"frames {frame_spans(changed, saved.base.first_frame)} baked")
    return f"{saved.name}: {', '.join(said) or 'edited'}"


def offer_text(state: ViewerState, snapshot: Snapshot) -> str:
    """The recovery prompt's text: what can be recovered, and from when."""
    lines = [f"The viewer did not quit cleanly; edits from {when(snapshot.written)} were kept:"]
    for saved in snapshot.edited:
        opened = next(
            (m for m in state.scene.motions if (m.name, m.path) == (saved.name, saved.path)),
            None,
        )
        lines.append(f"  {motion_summary(saved, opened)}")
    if snapshot.targets:
        chains = ", ".join(f"{t.chain} ({t.reference})" for t in snapshot.targets)
        lines.append(f"  IK targets: {chains}")
    if snapshot.pins:
        lines.append(f"  pins: {', '.join(snapshot.pins)}")
    lines.append("Recover them (unsaved), or discard them?")
    return "\n".join(lines)
