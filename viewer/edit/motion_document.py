"""The selected motion as a document: its keys, contacts and foot locks, and commits. No GL.

Each :class:`~viewer.model.scene.LoadedMotion` is a document: its ``base`` motion
(before its keys), its :class:`~kinematics.edit.edits.Edits` and its own
:class:`~kinematics.edit.history.History`. What is shown, baked and saved is the
warped motion ``apply_keys(base, edits.keys)``, kept in ``loaded.motion``.
Every edit here is one undoable step (:func:`commit`, recorded by
:mod:`viewer.edit.undo`), named for the Edit section ("Key frame 120",
"Lock feet"; :mod:`viewer.edit.bake_save` commits "Bake frames 1-360").

An operation that rewrites the shown motion (a bake, locking the feet) takes
the keys' displacement back out of its result, so the keys stay editable on
top of it. Frame numbers in names and messages are the file's own.
"""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np

from kinematics import Motion, Skeleton
from kinematics.edit.contacts import Contacts, detect_contacts
from kinematics.edit.edits import Edits
from kinematics.edit.feet import lock_feet, plan_locks
from kinematics.edit.sidecar import read_pins, read_sidecar, sidecar_path
from kinematics.edit.warp import DisplacementKeys, apply_keys, key_from_posture
from kinematics.formats.errors import failure_text

from ..model.edit_controls import LockJob
from ..model.posing import IKPin
from ..model.scene import LoadedMotion
from ..model.state import ViewerState
from .undo import record_motion


def displacement(motion: Motion, keys: DisplacementKeys) -> Motion:
    """The keys' displacement alone: ``apply_keys`` of a motion of zeros shaped like ``motion``."""
    zeros = replace(
        motion,
        angles=np.zeros_like(motion.angles),
        translation=np.zeros_like(motion.translation),
        stretch=np.zeros_like(motion.stretch),
    )
    return apply_keys(zeros, keys)


def unwarp(motion: Motion, keys: DisplacementKeys) -> Motion:
    """The base that ``keys`` warp into ``motion``: ``motion`` minus their displacement.

    Frames no key reaches are kept bit for bit.
    """
    if not len(keys):
        return motion
    moved = displacement(motion, keys)
    return replace(
        motion,
        angles=motion.angles - moved.angles,
        translation=motion.translation - moved.translation,
        stretch=motion.stretch.copy(),
    )


def commit(state: ViewerState, loaded: LoadedMotion, name: str, base: Motion, edits: Edits) -> None:
    """Make ``base`` and ``edits`` the document of ``loaded`` as the undoable step ``name``.

    The step goes on ``loaded``'s own history and, in the order of all
    edits, on the viewer's (:class:`viewer.model.edit_history.EditHistory`).
    """
    loaded.history.record(name, loaded.base, base, loaded.edits)
    record_motion(state, loaded)
    loaded.show(base, edits)


def commit_motion(
    state: ViewerState, loaded: LoadedMotion, name: str, motion: Motion, edits: Edits | None = None
) -> None:
    """Make ``motion`` the shown motion of ``loaded`` (its keys kept on top) as step ``name``.

    Only the cells ``motion`` changes in the shown motion change in the base
    (the others stay bit for bit), so the step keeps only those.
    """
    commit(state, loaded, name, rebase(loaded, motion), edits or loaded.edits)


def rebase(loaded: LoadedMotion, motion: Motion) -> Motion:
    """The base whose keys warp into ``motion``, equal to ``loaded.base`` where ``motion``
    equals the shown motion."""
    base = unwarp(motion, loaded.edits.keys)
    shown = loaded.motion
    if base is motion or np.shape(shown.angles) != np.shape(motion.angles):
        return base
    arrays = {}
    for array in ("angles", "translation", "stretch"):
        new, old = getattr(motion, array), getattr(shown, array)
        same = new.view(np.uint64) == old.view(np.uint64)
        arrays[array] = np.where(same, getattr(loaded.base, array), getattr(base, array))
    return replace(base, **arrays)


def key_pose(state: ViewerState) -> bool:
    """ "Key this pose": the shown posture (the IK result) as a key at the shown frame.

    A key already at the frame is replaced (re-keyed).
    """
    loaded, posture = state.motion(), state.shown_posture()
    if loaded is None or posture is None:
        state.report("nothing to key: open a motion first", error=True, place="edit")
        return False
    frame = min(state.playback.frame, loaded.motion.num_frames - 1)
    key = key_from_posture(loaded.base, frame, posture, state.edit.falloff)
    verb = "Re-key" if loaded.edits.keys.at(frame) is not None else "Key"
    edits = replace(loaded.edits, keys=loaded.edits.keys.with_key(key))
    name = f"{verb} frame {loaded.motion.first_frame + frame}"
    commit(state, loaded, name, loaded.base, edits)
    state.edit.selected_key = frame
    state.report(f"{name} (falloff {key.falloff} frames)", place="edit")
    return True


def move_key(state: ViewerState, frame: int, number: int) -> bool:
    """Move the selected motion's key at ``frame`` (0-based) to the file's frame ``number``."""
    loaded = state.motion()
    if loaded is None or loaded.edits.keys.at(frame) is None:
        return False
    first = loaded.motion.first_frame
    to = int(np.clip(number - first, 0, loaded.motion.num_frames - 1))
    if to == frame:
        return False
    edits = replace(loaded.edits, keys=loaded.edits.keys.moved(frame, to))
    commit(state, loaded, f"Move key {first + frame} to {first + to}", loaded.base, edits)
    state.edit.selected_key = to
    return True


def delete_key(state: ViewerState, frame: int) -> bool:
    """Delete the selected motion's key at ``frame`` (0-based)."""
    loaded = state.motion()
    if loaded is None or loaded.edits.keys.at(frame) is None:
        return False
    edits = replace(loaded.edits, keys=loaded.edits.keys.without(frame))
    commit(state, loaded, f"Delete key {loaded.motion.first_frame + frame}", loaded.base, edits)
    state.edit.selected_key = None
    return True


def detect(state: ViewerState) -> Contacts | None:
    """ "Detect contacts" on the selected motion with the section's thresholds."""
    loaded, scene = state.motion(), state.scene
    if loaded is None:
        state.report("nothing to detect: open a motion first", error=True, place="edit")
        return None
    controls = state.edit
    try:
        contacts = detect_contacts(
            scene.skeleton,
            loaded.motion,
            height=controls.height,
            speed=controls.speed,
            up=scene.up,
        )
    except ValueError as error:
        state.report(f"cannot detect contacts: {error}", error=True, place="edit")
        return None
    controls.contacts, controls.contacts_of = contacts, loaded.motion
    controls.height, controls.speed = contacts.settings.height, contacts.settings.speed
    count = sum(len(runs) for runs in contacts.intervals.values())
    state.report(f"{count} contacts on {len(contacts.bones)} foot points", place="edit")
    return contacts


def start_lock(state: ViewerState) -> LockJob | None:
    """ "Lock feet": lock the selected motion's feet on its contacts, on a worker thread.

    The window keeps drawing; :func:`finish_lock` makes the result an
    undoable step when the thread is done.
    """
    loaded, scene, controls = state.motion(), state.scene, state.edit
    if controls.lock is not None:
        return None
    contacts = controls.shown_contacts(loaded) or detect(state)
    if contacts is None:
        return None
    locks = plan_locks(scene.skeleton, loaded.motion, contacts)
    if not locks:
        state.report("no contacts to lock: loosen the thresholds", error=True, place="edit")
        return None
    job = LockJob(loaded, loaded.motion)

    def work() -> None:
        try:
            result = lock_feet(
                scene.skeleton, job.source, locks, progress=job.progress, up=scene.up
            )
        except ValueError as error:
            job.error = str(error)
            return
        if not job.cancelled:
            job.result = result

    job.thread = threading.Thread(target=work, name="lock-feet", daemon=True)
    controls.lock = job
    job.thread.start()
    state.report(f"locking the feet on {len(locks)} contacts...", place="edit")
    return job


def cancel_lock(state: ViewerState) -> None:
    """Cancel the running foot lock: its solver stops at the next frame."""
    if state.edit.lock is not None:
        state.edit.lock.cancelled = True


def finish_lock(state: ViewerState, wait: bool = False) -> bool:
    """Take the finished lock job's result as the step "Lock feet" (``wait``: join it first).

    Returns
    -------
    finished : bool
        Whether a job ended now (locked, cancelled, failed or stale).
    """
    job = state.edit.lock
    if job is None or (job.running and not wait):
        return False
    job.thread.join()
    state.edit.lock = None
    # The motion shown now with the job's history (switching the up axis shows copies);
    # none when its scene was replaced meanwhile (an open, or undoing one).
    motions = state.scene.motions if state.scene is not None else []
    loaded = next((m for m in motions if m.history is job.loaded.history), None)
    if job.error is not None:
        state.report(f"could not lock the feet: {job.error}", error=True, place="edit")
    elif job.cancelled or job.result is None:
        state.report("locking the feet was cancelled; the motion is unchanged", place="edit")
    elif loaded is None:
        state.report("the motion was closed while locking the feet: locked nothing", place="edit")
    elif loaded.motion is not job.source:
        state.report("the motion changed while locking the feet: locked nothing", place="edit")
    else:
        result = job.result
        commit_motion(
            state, loaded, "Lock feet", result.motion, replace(loaded.edits, locks=result.locks)
        )
        missed = sum(len(frames) for frames in result.unreached.values())
        state.report(
            f"locked {len(result.locks)} contacts: foot skate "
            f"{result.skate_before['all']:.3g} -> {result.skate_after['all']:.3g} units/s"
            + (f", {missed} frames not reached" if missed else ""),
            place="edit",
        )
    return True


def restore_sidecar(loaded: LoadedMotion, skeleton: Skeleton) -> str | None:
    """Take the keys and locks of the sidecar beside ``loaded``'s file, if there is one.

    The file holds the edited motion, so the base is it without the keys.

    Returns
    -------
    error : str or None
        ``FILE:LINE: message`` for a sidecar that cannot be read (the motion
        is then left without edits).
    """
    path = None if loaded.path is None else sidecar_path(loaded.path)
    if path is None or not path.is_file():
        return None
    try:
        edits = read_sidecar(path, skeleton, loaded.motion)
    except Exception as error:  # the motion opens all the same, without its edits
        return failure_text(error, [path])
    loaded.edits = edits
    loaded.base = unwarp(loaded.motion, edits.keys)
    return None


def sidecar_pins(loaded: LoadedMotion, skeleton: Skeleton) -> list[IKPin]:
    """The pins kept in the sidecar beside ``loaded``'s file (none without one).

    A sidecar that cannot be read gives none: :func:`restore_sidecar` says why.
    """
    path = None if loaded.path is None else sidecar_path(loaded.path)
    if path is None or not path.is_file():
        return []
    try:
        pins = read_pins(path, skeleton, loaded.motion)
    except Exception:  # reported by restore_sidecar
        return []
    return [IKPin.kept(skeleton, bone, place) for bone, place in pins.items()]
