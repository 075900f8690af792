"""Recording, undoing and redoing the viewer's edits on its state. No GL.

The steps are kept, in order, in the state's
:class:`~viewer.model.edit_history.EditHistory`; here the session's side of
a step is captured (the IK chains, targets and pins with the IK posture
shown, and for opening files the scene) and put back. A drag of a target
sphere or of a joint, a gizmo move or turn, or a typed target position is
one step from press to release (:func:`begin_gesture`,
:func:`finish_gesture`): the targets are copied once when it starts.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from kinematics import IKResult, Posture

from ..model.edit_history import Gesture, MotionEntry, Session, SessionEntry
from ..model.ik_session import IKSession, IKTarget
from ..model.scene import LoadedMotion, Scene
from ..model.state import ViewerState


def copy_target(target: IKTarget) -> IKTarget:
    """A target whose arrays are copies (the chain, colour and last result are shared)."""

    def copied(array):
        return None if array is None else array.copy()

    frame = None if target.frame is None else tuple(part.copy() for part in target.frame)
    return replace(
        target,
        position=target.position.copy(),
        anchor=copied(target.anchor),
        frame=frame,
        placed=copied(target.placed),
        rotation=copied(target.rotation),
    )


def target_bytes(target: IKTarget) -> int:
    """Bytes of a target's own arrays."""
    arrays = (target.position, target.anchor, target.placed, target.rotation, *(target.frame or ()))
    return sum(array.nbytes for array in arrays if array is not None)


def result_bytes(result: IKResult | None) -> int:
    """Bytes of an IK result's arrays (its posture, error history and effectors)."""
    if result is None:
        return 0
    arrays = (
        result.errors,
        result.effectors,
        result.rotations,
        result.position_errors,
        result.orientation_errors,
    )
    return result.posture.nbytes + sum(array.nbytes for array in arrays)


def same_targets(one: tuple[IKTarget, ...], other: list[IKTarget]) -> bool:
    """Whether two target lists have the same chains, points, rotations, frames of reference
    and priorities."""

    def same(a, b) -> bool:
        if a is None or b is None:
            return a is b
        return np.array_equal(a, b)

    return len(one) == len(other) and all(
        (a.name, a.reference, a.orientation, a.priority)
        == (b.name, b.reference, b.orientation, b.priority)
        and same(a.position, b.position)
        and same(a.rotation, b.rotation)
        for a, b in zip(one, other, strict=True)
    )


def same_session(before: Session, ik: IKSession, posture: bool = False) -> bool:
    """Whether ``ik`` holds what ``before`` did: the targets, the pins, the chains posed
    and, with ``posture``, the IK posture (what a joint drag changes)."""
    pins, posing = before.pins, ik.posing
    solved = ik.solution
    return (
        same_targets(before.targets, ik.targets)
        and len(pins) == len(posing.pins)
        and all(a.same(b) for a, b in zip(pins, posing.pins, strict=True))
        and [str(c) for c in before.posed] == [str(c) for c in posing.posed]
        and (not posture or same_posture(before.solution, solved))
    )


def same_posture(one: Posture | None, other: Posture | None) -> bool:
    """Whether two postures (or None) hold the same dof values."""
    if one is None or other is None:
        return one is other
    return all(
        np.array_equal(getattr(one, name), getattr(other, name))
        for name in ("angles", "translation", "stretch")
    )


def capture(state: ViewerState, opened: bool = False) -> Session:
    """The session of ``state`` now (with its scene and selected motion if ``opened``)."""
    ik = state.ik
    targets = tuple(copy_target(target) for target in ik.targets)
    pins = tuple(held.copy() for held in ik.posing.pins)
    held = sum(target_bytes(target) for target in targets)
    held += sum(pinned.position.nbytes + pinned.rotation.nbytes for pinned in pins)
    if ik.solution is not None:
        held += ik.solution.nbytes
    if ik.posing.posture is not None and ik.posing.posture is not ik.solution:
        held += ik.posing.posture.nbytes
    held += result_bytes(ik.last)
    return Session(
        targets,
        state.ik_controls.selected_target,
        ik.solution,
        ik.solved_inputs,
        ik.last,
        ik.last_chains,
        state.scene if opened else None,
        state.motion_index,
        opened,
        held,
        pins,
        ik.posing.posed,
        ik.posing.posed_on,
        ik.posing.posture,
    )


def motion_bytes(scene: Scene | None, beside: Scene | None) -> int:
    """Bytes of the motions (with their histories) of ``scene`` that ``beside`` does not show."""
    if scene is None:
        return 0
    shown = set() if beside is None else {id(loaded.history) for loaded in beside.motions}
    return sum(loaded.nbytes for loaded in scene.motions if id(loaded.history) not in shown)


def restore(state: ViewerState, session: Session) -> None:
    """Put ``session`` back into ``state``: the targets and posture, and for an open the scene."""
    ik, controls = state.ik, state.ik_controls
    if session.opened:
        old, scene = state.scene, session.scene
        if old is not None and scene is not None and scene.up != old.up:
            scene = scene.with_up(old.up)  # the up axis is a view setting, not an edit
        state.scene, state.motion_index = scene, session.motion_index
        if scene is not None:
            ik.up = scene.up
        if old is None or scene is None or old.skeleton is not scene.skeleton:
            controls.custom = None
        for loaded in state.scene.motions if state.scene is not None else ():
            loaded.modified = not loaded.history.at_saved  # unsaved even if discarded to open
        state.playback.seek(state.playback.frame, state.num_frames())
    ik.targets = [copy_target(target) for target in session.targets]
    ik.posing.pins = [held.copy() for held in session.pins]
    ik.posing.posed, ik.posing.posed_on = session.posed, session.posed_on
    ik.posing.posture, ik.posing.drag = session.posed_posture, None
    ik.solution, ik.solved_inputs = session.solution, session.solved_inputs
    ik.last, ik.last_chains = session.last, session.last_chains
    ik.pending = ik.pending_inputs = None
    controls.targets_changed(len(ik.targets))
    controls.selected_target = min(session.selected_target, max(len(ik.targets) - 1, 0))


def record(state: ViewerState, name: str, before: Session) -> None:
    """Record an edit of the session named ``name`` that started from ``before``."""
    finish_gesture(state)
    if before.opened:
        before = replace(before, nbytes=before.nbytes + motion_bytes(before.scene, state.scene))
    state.history.add(SessionEntry(name, before))


def record_motion(state: ViewerState, loaded: LoadedMotion) -> None:
    """Note that ``loaded.history`` just recorded a step (``motion_document.commit``)."""
    finish_gesture(state)
    history = loaded.history
    state.history.add(MotionEntry(history, history.undo_names[-1]))


def begin_gesture(state: ViewerState, source: str, name: str) -> None:
    """A drag by ``source`` starts (nothing if it goes on): keep the session before it."""
    history = state.history
    if history.dragging(source):
        return
    finish_gesture(state)
    history.gesture = Gesture(source, name, capture(state))


def finish_gesture(state: ViewerState, source: str | None = None) -> None:
    """End the drag going on (only one by ``source``, if given): a step if it moved a target,
    a pin or, dragging a joint, the posture."""
    gesture = state.history.gesture
    if gesture is None or (source is not None and gesture.source != source):
        return
    state.history.gesture = None
    if not same_session(gesture.before, state.ik, posture=gesture.source == "pose"):
        record(state, gesture.name, gesture.before)


def undo(state: ViewerState) -> bool:
    """Undo the latest edit (of any motion, chain or target); the Edit section says which."""
    return travel(state, "undo")


def redo(state: ViewerState) -> bool:
    """Redo the latest undone edit."""
    return travel(state, "redo")


def travel_to(state: ViewerState, done: int) -> None:
    """Undo or redo until ``done`` steps are done (a click on a step of the list)."""
    history = state.history
    while len(history.done) > done and undo(state):
        pass
    while len(history.done) < done and redo(state):
        pass


def travel(state: ViewerState, way: str) -> bool:
    """Undo (``way="undo"``) or redo the next step that can be; the Edit section says which."""
    finish_gesture(state)
    history = state.history
    source, other = (
        (history.done, history.undone) if way == "undo" else (history.undone, history.done)
    )
    while source:
        entry = source.pop()
        if isinstance(entry, SessionEntry):
            now = capture(state, entry.session.opened)
            restore(state, entry.session)
            if now.opened:
                now = replace(now, nbytes=now.nbytes + motion_bytes(now.scene, state.scene))
            other.append(SessionEntry(entry.name, now))
            place = ""
        else:
            motions = [] if state.scene is None else state.scene.motions
            index = next(
                (i for i, shown in enumerate(motions) if shown.history is entry.history), None
            )
            if index is None or not getattr(entry.history, f"{way}_names"):
                continue  # dropped by the motion's own byte limit
            loaded = motions[index]
            base, edits, name = getattr(entry.history, way)(loaded.base, loaded.edits)
            loaded.show(base, edits)
            loaded.modified = not entry.history.at_saved  # back where it was saved
            place = "" if loaded is state.motion() else f" ({loaded.name})"
            state.motion_index = index
            state.playback.seek(state.playback.frame, loaded.motion.num_frames)
            other.append(MotionEntry(entry.history, name))
        loaded = state.motion()
        if loaded is None or state.edit.selected_key not in loaded.edits.keys.frames:
            state.edit.selected_key = None
        state.report(f"{way.capitalize()} {entry.name}{place}", place="edit")
        return True
    state.report(f"nothing to {way}", error=True, place="edit")
    return False
