"""The viewer's one undo history: edits of motions, of the IK chains and targets, and opens. No GL.

Ctrl+Z undoes the latest edit wherever it was made, as an animator expects
of one document. Each motion keeps what its own edits changed in its
:class:`kinematics.edit.history.History` (the cells of its arrays); this history
keeps the order of all edits:

- a :class:`MotionEntry` stands for the next step of one motion's history
  (a key, a bake, locking the feet); undoing it selects that motion;
- a :class:`SessionEntry` keeps the other side of an edit of the session:
  the IK chains and targets with the IK posture shown (a few points,
  rotations and one posture: what changed), and for opening files the
  scene shown before with its motions as they were (kept, not copied).

A drag of a target sphere, a gizmo move or turn, or a typed target position
is one step from press to release (a :class:`Gesture`), not one per mouse
move: the targets are copied once when it starts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from kinematics import IKResult, Posture
from kinematics.edit.history import History

from ..model.ik_session import IKTarget
from ..model.scene import HISTORY_BYTES, HISTORY_STEPS, LoadedMotion, Scene
from .editing import show

if TYPE_CHECKING:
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
    """Whether two target lists have the same chains, points, rotations and frames of reference."""

    def same(a, b) -> bool:
        if a is None or b is None:
            return a is b
        return np.array_equal(a, b)

    return len(one) == len(other) and all(
        (a.name, a.reference, a.orientation) == (b.name, b.reference, b.orientation)
        and same(a.position, b.position)
        and same(a.rotation, b.rotation)
        for a, b in zip(one, other, strict=True)
    )


@dataclass(frozen=True, eq=False)
class Session:
    """The IK chains and targets, the IK posture shown and, for opens, the scene.

    Attributes
    ----------
    targets : tuple of IKTarget
        Copies of the session's targets.
    selected_target : int
    solution, solved_inputs, last, last_chains
        The session's running solution (:class:`viewer.model.ik_session.IKSession`):
        restored with the targets, they show the IK posture exactly as it was.
    scene : Scene or None
        The scene shown, when ``opened`` (else not restored).
    motion_index : int
        The selected motion, when ``opened``.
    opened : bool
        Whether the scene and the selected motion are part of it (opening files).
    nbytes : int
        Bytes it holds: the arrays of the targets, the posture and the last
        result, and for an open the motions of ``scene`` no longer shown.
    """

    targets: tuple[IKTarget, ...]
    selected_target: int
    solution: Posture | None
    solved_inputs: tuple | None
    last: IKResult | None
    last_chains: tuple[str, ...]
    scene: Scene | None = None
    motion_index: int = 0
    opened: bool = False
    nbytes: int = 0


def capture(state: ViewerState, opened: bool = False) -> Session:
    """The session of ``state`` now (with its scene and selected motion if ``opened``)."""
    ik = state.ik
    targets = tuple(copy_target(target) for target in ik.targets)
    held = sum(target_bytes(target) for target in targets)
    if ik.solution is not None:
        held += ik.solution.nbytes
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
    ik.solution, ik.solved_inputs = session.solution, session.solved_inputs
    ik.last, ik.last_chains = session.last, session.last_chains
    ik.pending = ik.pending_inputs = None
    controls.targets_changed(len(ik.targets))
    controls.selected_target = min(session.selected_target, max(len(ik.targets) - 1, 0))


@dataclass(frozen=True, eq=False)
class MotionEntry:
    """The next step of a motion's ``history``, named ``name``.

    The motion is the one of the scene shown with that history (switching
    the up axis shows the same motions as new objects sharing their histories).
    """

    history: History
    name: str

    @property
    def nbytes(self) -> int:
        """Nothing of its own: the motion's history holds the step."""
        return 0


@dataclass(frozen=True, eq=False)
class SessionEntry:
    """An edit of the session: the other side of it."""

    name: str
    session: Session

    @property
    def nbytes(self) -> int:
        return self.session.nbytes


@dataclass(frozen=True, eq=False)
class Gesture:
    """A drag, gizmo move or typed position going on: the session from before it started.

    Attributes
    ----------
    source : str
        What moves the target: ``"drag"``, ``"gizmo"`` or ``"field_N"``.
    name : str
        The step it becomes ("Move target lhand").
    before : Session
    """

    source: str
    name: str
    before: Session


class EditHistory:
    """Undo and redo of every edit of the viewer, in the order they were made.

    Parameters
    ----------
    limit : int, optional
        Most bytes the session steps may hold (the motions' own histories
        have their own limit); beyond it the oldest steps are dropped.
    steps : int, optional
        Most steps it keeps, the oldest dropped beyond.

    Attributes
    ----------
    gesture : Gesture or None
        The drag going on, recorded as one step when it ends.
    """

    def __init__(self, limit: int | None = HISTORY_BYTES, steps: int | None = HISTORY_STEPS):
        self.limit = limit
        self.steps = steps
        self._undo: list[MotionEntry | SessionEntry] = []
        self._redo: list[MotionEntry | SessionEntry] = []
        self.gesture: Gesture | None = None

    @property
    def nbytes(self) -> int:
        """Bytes the session steps hold: what ``limit`` bounds."""
        return sum(entry.nbytes for entry in self._undo + self._redo)

    @property
    def undo_names(self) -> list[str]:
        """Names of the edits that can be undone, the most recent last."""
        return [entry.name for entry in self._undo]

    @property
    def redo_names(self) -> list[str]:
        """Names of the edits that can be redone, the next one last."""
        return [entry.name for entry in self._redo]

    def clear(self) -> None:
        """Forget every step (the state the command line set up is where editing starts)."""
        for entry in self._undo + self._redo:
            if isinstance(entry, MotionEntry):
                entry.history.clear_redo()
                entry.history.forget_oldest(len(entry.history.undo_names))
        self._undo.clear()
        self._redo.clear()
        self.gesture = None

    def record_motion(self, state: ViewerState, loaded: LoadedMotion) -> None:
        """Note that ``loaded.history`` just recorded a step (``editing.commit``)."""
        self.finish(state)
        self._drop_redo()
        history = loaded.history
        self._undo.append(MotionEntry(history, history.undo_names[-1]))
        mine = [entry for entry in self._undo if getattr(entry, "history", None) is history]
        stale = {id(entry) for entry in mine[: len(mine) - len(history.undo_names)]}
        if stale:  # the motion's history dropped its oldest steps (its byte limit)
            self._undo = [entry for entry in self._undo if id(entry) not in stale]
        self._trim()

    def record(self, state: ViewerState, name: str, before: Session) -> None:
        """Record an edit of the session named ``name`` that started from ``before``."""
        self.finish(state)
        self._drop_redo()
        if before.opened:
            before = replace(before, nbytes=before.nbytes + motion_bytes(before.scene, state.scene))
        self._undo.append(SessionEntry(name, before))
        self._trim()

    def begin(self, state: ViewerState, source: str, name: str) -> None:
        """A drag by ``source`` starts (nothing if it goes on): keep the session before it."""
        if self.gesture is not None and self.gesture.source == source:
            return
        self.finish(state)
        self.gesture = Gesture(source, name, capture(state))

    def dragging(self, source: str) -> bool:
        """Whether a drag by ``source`` is going on."""
        return self.gesture is not None and self.gesture.source == source

    def finish(self, state: ViewerState, source: str | None = None) -> None:
        """End the drag going on (only one by ``source``, if given): a step if it moved a target."""
        gesture = self.gesture
        if gesture is None or (source is not None and gesture.source != source):
            return
        self.gesture = None
        if not same_targets(gesture.before.targets, state.ik.targets):
            self.record(state, gesture.name, gesture.before)

    def undo(self, state: ViewerState) -> bool:
        """Undo the latest edit; the Edit section says which."""
        return self._travel(state, self._undo, self._redo, "undo")

    def redo(self, state: ViewerState) -> bool:
        """Redo the latest undone edit."""
        return self._travel(state, self._redo, self._undo, "redo")

    def travel_to(self, state: ViewerState, done: int) -> None:
        """Undo or redo until ``done`` steps are done (a click on a step of the list)."""
        while len(self._undo) > done and self.undo(state):
            pass
        while len(self._undo) < done and self.redo(state):
            pass

    def _travel(self, state: ViewerState, source: list, other: list, way: str) -> bool:
        self.finish(state)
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
                show(loaded, base, edits)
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

    def _drop_redo(self) -> None:
        for entry in self._redo:
            if isinstance(entry, MotionEntry):
                entry.history.clear_redo()
        self._redo.clear()

    def _trim(self) -> None:
        """Drop the oldest steps while there are over ``steps`` or they hold over ``limit``."""
        held = self.nbytes
        while len(self._undo) > 1 and (
            (self.steps is not None and len(self._undo) > self.steps)
            or (self.limit is not None and held > self.limit)
        ):
            entry = self._undo.pop(0)
            held -= entry.nbytes
            if isinstance(entry, MotionEntry):
                entry.history.forget_oldest(1)


def open_scene(state: ViewerState, scene: Scene, message: str, name: str) -> None:
    """Show ``scene``, just loaded from files, as the undoable step ``name`` ("Open walk.amc").

    Undone, the scene shown before comes back as it was: the motion list
    without the motions opened (a motion opened beside the others), or the
    skeleton and motions it replaced (another skeleton), with their keys,
    locks and histories, the IK chains and targets, and the selected motion.
    """
    before = capture(state, opened=True)
    state.open(scene, message)
    state.history.record(state, name, before)


def change_targets(state: ViewerState, name: str, change: Callable[[], object]) -> None:
    """Do ``change`` to the IK targets as the undoable step ``name`` (none if nothing changed)."""
    before = capture(state)
    change()
    if not same_targets(before.targets, state.ik.targets):
        state.history.record(state, name, before)
