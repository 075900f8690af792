"""The viewer's one undo history, as data: the steps done and undone, in order. No GL.

Ctrl+Z undoes the latest edit wherever it was made, as an animator expects
of one document. Each motion keeps what its own edits changed in its
:class:`kinematics.edit.history.History` (the cells of its arrays); this history
keeps the order of all edits:

- a :class:`MotionEntry` stands for the next step of one motion's history
  (a key, a bake, locking the feet); undoing it selects that motion;
- a :class:`SessionEntry` keeps the other side of an edit of the session:
  the IK chains, targets and pins with the IK posture shown (a few points,
  rotations and one posture: what changed), and for opening files the
  scene shown before with its motions as they were (kept, not copied).

A drag of a target sphere or of a joint, a gizmo move or turn, or a typed target position
is one step from press to release (a :class:`Gesture`), not one per mouse
move. Recording, undoing and redoing steps on the viewer's state is
:mod:`viewer.edit.undo`.
"""

from __future__ import annotations

from dataclasses import dataclass

from kinematics import Chain, IKResult, Posture
from kinematics.edit.history import History

from .ik_session import IKTarget
from .posing import IKPin
from .scene import HISTORY_BYTES, HISTORY_STEPS, Scene


@dataclass(frozen=True, eq=False)
class Session:
    """The IK chains, targets and pins, the IK posture shown and, for opens, the scene.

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
        Bytes it holds: the arrays of the targets and pins, the posture and
        the last result, and for an open the motions of ``scene`` no longer shown.
    pins : tuple of IKPin
        Copies of the session's pins.
    posed : tuple of Chain
        The chains posed by joint drags (:attr:`viewer.model.posing.Posing.posed`).
    posed_on : bytes or None
        The frame posture they were posed on.
    posed_posture : Posture or None
        The pose they show there.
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
    pins: tuple[IKPin, ...] = ()
    posed: tuple[Chain, ...] = ()
    posed_on: bytes | None = None
    posed_posture: Posture | None = None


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
        What moves the target: ``"drag"``, ``"gizmo"`` or ``"field_N"``;
        ``"pose"`` for a joint dragged with the whole body.
    name : str
        The step it becomes ("Move target lhand", "Pose lhand").
    before : Session
    """

    source: str
    name: str
    before: Session


class EditHistory:
    """Every edit of the viewer that can be undone or redone, in the order they were made.

    Parameters
    ----------
    limit : int, optional
        Most bytes the session steps may hold (the motions' own histories
        have their own limit); beyond it the oldest steps are dropped.
    steps : int, optional
        Most steps it keeps, the oldest dropped beyond.

    Attributes
    ----------
    done : list of MotionEntry or SessionEntry
        The steps that can be undone, the most recent last.
    undone : list of MotionEntry or SessionEntry
        The steps that can be redone, the next one last.
    gesture : Gesture or None
        The drag going on, recorded as one step when it ends.
    """

    def __init__(self, limit: int | None = HISTORY_BYTES, steps: int | None = HISTORY_STEPS):
        self.limit = limit
        self.steps = steps
        self.done: list[MotionEntry | SessionEntry] = []
        self.undone: list[MotionEntry | SessionEntry] = []
        self.gesture: Gesture | None = None

    @property
    def nbytes(self) -> int:
        """Bytes the session steps hold: what ``limit`` bounds."""
        return sum(entry.nbytes for entry in self.done + self.undone)

    @property
    def undo_names(self) -> list[str]:
        """Names of the edits that can be undone, the most recent last."""
        return [entry.name for entry in self.done]

    @property
    def redo_names(self) -> list[str]:
        """Names of the edits that can be redone, the next one last."""
        return [entry.name for entry in self.undone]

    def clear(self) -> None:
        """Forget every step (the state the command line set up is where editing starts)."""
        for entry in self.done + self.undone:
            if isinstance(entry, MotionEntry):
                entry.history.clear_redo()
                entry.history.forget_oldest(len(entry.history.undo_names))
        self.done.clear()
        self.undone.clear()
        self.gesture = None

    def dragging(self, source: str) -> bool:
        """Whether a drag by ``source`` is going on."""
        return self.gesture is not None and self.gesture.source == source

    def add(self, entry: MotionEntry | SessionEntry) -> None:
        """Append a new step: the undone steps can no longer be redone, the oldest may go.

        For a :class:`MotionEntry`, the steps its motion's history dropped
        (its own byte limit) are dropped here too.
        """
        for undone in self.undone:
            if isinstance(undone, MotionEntry):
                undone.history.clear_redo()
        self.undone.clear()
        self.done.append(entry)
        if isinstance(entry, MotionEntry):
            history = entry.history
            mine = [step for step in self.done if getattr(step, "history", None) is history]
            stale = {id(step) for step in mine[: len(mine) - len(history.undo_names)]}
            if stale:
                self.done = [step for step in self.done if id(step) not in stale]
        self._trim()

    def _trim(self) -> None:
        """Drop the oldest steps while there are over ``steps`` or they hold over ``limit``."""
        held = self.nbytes
        while len(self.done) > 1 and (
            (self.steps is not None and len(self.done) > self.steps)
            or (self.limit is not None and held > self.limit)
        ):
            entry = self.done.pop(0)
            held -= entry.nbytes
            if isinstance(entry, MotionEntry):
                entry.history.forget_oldest(1)
