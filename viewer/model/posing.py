"""Full-body posing: pins, a joint dragged with the whole body, balance. Plain data, no GL.

A joint pressed and dragged with the mouse moves with the whole body: the
chain from the root, with the root's translation, to the joint reaches for
the cursor (:func:`body_chain`), while pins hold bones where they were put.
Priorities order the goals (:class:`kinematics.Target`, strict priorities):
the pins come first (0) and never give; then the balance, when it is on
(:class:`kinematics.Balance` at its default priority, 1); then the targets
and the dragged joint, at 2 with the balance, 1 with pins and 0 without
(a target given a priority takes it), as the command line's ``kinematics
ik`` takes them: the centre of mass stays over its point while the body follows.

While a joint is dragged both feet are pinned where they were at the press
(:attr:`Posing.pin_feet`), but for a foot the dragged joint is on. Once let
go, the dofs the drag moved keep their solved values (:attr:`Posing.posed`)
on the frame it was posed on, until "Reset posture"; another frame, or the
motion playing, shows the motion's own posture, as a posing tool does until
the pose is keyed ("Key this pose"), and the pose is back when its frame is
shown again, paused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from kinematics import (
    Balance,
    Chain,
    Pose,
    Posture,
    SegmentMasses,
    Skeleton,
    Target,
    center_of_mass,
    forward_kinematics,
    pin,
    segment_masses,
)
from kinematics.edit.contacts import default_feet
from kinematics.edit.sidecar import PinPlace

PIN_PRIORITY = 0
"""The priority of every pin: first, never given up for another goal."""
BALANCE_PRIORITY = 1
"""The balance's priority (:class:`kinematics.Balance`'s default), after the pins."""


def root_name(skeleton: Skeleton) -> str:
    """The name of the skeleton's root bone (the first, without a parent)."""
    return skeleton.bone_names[int(np.flatnonzero(skeleton.parent < 0)[0])]


@lru_cache(maxsize=512)
def body_chain(skeleton: Skeleton, bone: str) -> Chain:
    """The chain from the root, with its translation, to ``bone``: the whole body moves it.

    ``Chain(skeleton, "root", "root", translate=True)`` for the root itself
    moves the hips. Made once per skeleton and bone (a drag asks every frame).
    """
    return Chain(skeleton, root_name(skeleton), bone, translate=True)


@lru_cache(maxsize=256)
def with_translation(chain: Chain) -> Chain:
    """``chain`` moving the root's translation too when its base is the root (else itself)."""
    skeleton = chain.skeleton
    if chain.translate or chain.base != root_name(skeleton):
        return chain
    return Chain(skeleton, chain.base, chain.effector, translate=True)


@lru_cache(maxsize=8)
def masses_of(skeleton: Skeleton) -> SegmentMasses:
    """:func:`kinematics.segment_masses` of ``skeleton``, found once."""
    return segment_masses(skeleton)


def body_center(skeleton: Skeleton, pose: Pose) -> np.ndarray:
    """The centre of mass of ``pose``, shape (3,), file length units."""
    return center_of_mass(skeleton, pose, masses_of(skeleton))


@lru_cache(maxsize=8)
def foot_bones(skeleton: Skeleton) -> tuple[tuple[str, ...], ...]:
    """The feet found by name (:func:`kinematics.edit.contacts.default_feet`): foot bone, toes.

    Empty for a skeleton whose feet are not found by name.
    """
    try:
        return tuple(default_feet(skeleton))
    except ValueError:
        return ()


@dataclass(eq=False)
class IKPin:
    """A bone held where it was pinned: its end point and global rotation.

    Attributes
    ----------
    chain : Chain
        From the root, with its translation, to the pinned bone (:func:`body_chain`).
    position : ndarray, shape (3,)
        Where the bone's end stays, file length units, world axes.
    rotation : ndarray, shape (3, 3)
        The bone's global rotation that stays (``Pose.rotation``).
    """

    chain: Chain
    position: np.ndarray
    rotation: np.ndarray

    @classmethod
    def at(cls, skeleton: Skeleton, posture: Posture, bone: str) -> IKPin:
        """The pin of ``bone`` where it is in ``posture`` (:func:`kinematics.pin`).

        Raises
        ------
        ValueError
            For an unknown bone.
        """
        held = pin(skeleton, posture, bone)
        return cls(body_chain(skeleton, bone), held.position.copy(), held.rotation.copy())

    @classmethod
    def kept(cls, skeleton: Skeleton, bone: str, place: PinPlace) -> IKPin:
        """The pin of ``bone`` as a sidecar or an autosave kept it (its own arrays)."""
        return cls(body_chain(skeleton, bone), place.position.copy(), place.rotation.copy())

    @property
    def bone(self) -> str:
        """The pinned bone's name."""
        return self.chain.effector

    def place(self) -> PinPlace:
        """Where the pin holds its bone, as a sidecar or an autosave keeps it (copies)."""
        return PinPlace(self.position.copy(), self.rotation.copy())

    def copy(self) -> IKPin:
        """A pin with its own arrays (the chain is shared)."""
        return IKPin(self.chain, self.position.copy(), self.rotation.copy())

    def same(self, other: IKPin) -> bool:
        """Whether ``other`` holds the same bone at the same point and rotation."""
        return (
            self.bone == other.bone
            and np.array_equal(self.position, other.position)
            and np.array_equal(self.rotation, other.rotation)
        )

    def goal(self) -> tuple[Chain, Target]:
        """The pin's chain and target, priority 0."""
        return self.chain, Target(self.position, self.rotation, priority=PIN_PRIORITY)

    def drift(self, pose: Pose) -> tuple[float, float]:
        """How far ``pose`` has the bone from the pin: distance (file units) and angle (degrees)."""
        bone = self.chain.effector_index
        distance = float(np.linalg.norm(pose.end[bone] - self.position))
        turn = pose.rotation[bone].T @ self.rotation
        cosine = np.clip((np.trace(turn) - 1.0) / 2.0, -1.0, 1.0)
        return distance, float(np.degrees(np.arccos(cosine)))


@dataclass(eq=False)
class JointDrag:
    """A joint being dragged with the whole body.

    Attributes
    ----------
    chain : Chain
        From the root, with its translation, to the bone whose end point
        (the joint) is dragged.
    position : ndarray, shape (3,)
        Where the joint should go, file length units (the cursor's point).
    feet : tuple of IKPin
        The feet pinned for this drag, where they were at the press.
    pin : int or None
        When the joint is pinned: the pin's index (the drag moves the pin).
    center : ndarray, shape (3,) or None
        The centre of mass at the press, file units: where the balance keeps it.
    moved : bool
        Whether the joint was moved from where it was pressed.
    """

    chain: Chain
    position: np.ndarray
    feet: tuple[IKPin, ...] = ()
    pin: int | None = None
    center: np.ndarray | None = None
    moved: bool = False

    @property
    def bone(self) -> str:
        """The dragged bone's name."""
        return self.chain.effector


def frame_key(posture: Posture) -> bytes:
    """The dof values of ``posture`` as bytes, to tell one frame's posture from another's."""
    return posture.angles.tobytes() + posture.translation.tobytes() + posture.stretch.tobytes()


def free_foot(skeleton: Skeleton, foot: tuple[str, ...], bone: str) -> bool:
    """Whether dragging ``bone`` moves ``foot`` (one of its bones, or the ankle above it)."""
    index = skeleton.bone_index(bone)
    ankle = int(skeleton.parent[skeleton.bone_index(foot[0])])
    return bone in foot or index == ankle


@dataclass
class Posing:
    """Pins, the joint being dragged and the posing switches of the IK panel.

    Attributes
    ----------
    pins : list of IKPin
        The bones pinned with P or the panel, in the order pinned.
    pin_feet : bool
        Pin both feet where they are while a joint is dragged.
    balance : bool
        Keep the centre of mass over its point (:class:`kinematics.Balance`)
        while solving, and show it with the support of the pinned feet.
    translate_root : bool
        The chains from the root move its translation too (``--translate-root``).
    drag : JointDrag or None
        The joint being dragged now.
    posed : tuple of Chain
        The chains of the drags since the posture was last reset: their dofs
        keep the solved values.
    posed_on : bytes or None
        The frame posture they were posed on (its dof values' bytes,
        :func:`frame_key`): only there are they shown (:meth:`here`).
    posture : Posture or None
        The posture last solved on that frame: where the posed dofs come from.
    playing : bool
        The motion plays: it is shown as it is, the pose of its frame too.
    """

    pins: list[IKPin] = field(default_factory=list)
    pin_feet: bool = True
    balance: bool = False
    translate_root: bool = False
    drag: JointDrag | None = None
    posed: tuple[Chain, ...] = ()
    posed_on: bytes | None = None
    posture: Posture | None = None
    playing: bool = False

    def follow_frame(self, frame_posture: Posture, playing: bool) -> None:
        """The frame shown is ``frame_posture``, playing or not: a drag poses it (a pose of
        another is let go)."""
        self.playing = playing
        key = frame_key(frame_posture)
        if self.drag is not None and key != self.posed_on:
            self.posed, self.posture, self.posed_on = (), None, key

    def here(self, frame_posture: Posture) -> bool:
        """Whether the posed chains are shown: ``frame_posture`` is the frame posed on, paused."""
        return (
            not self.playing
            and bool(self.posed)
            and self.posture is not None
            and frame_key(frame_posture) == self.posed_on
        )

    def keep_posture(self, posture: Posture, frame_posture: Posture) -> None:
        """``posture`` was solved on ``frame_posture``: kept as :attr:`posture` while a joint is
        dragged there or the frame is the one posed on."""
        if self.drag is not None or self.here(frame_posture):
            self.posture = posture

    def pinned(self, bone: str) -> int | None:
        """The index of the pin of ``bone``, or None."""
        return next((i for i, held in enumerate(self.pins) if held.bone == bone), None)

    def holding(self) -> list[IKPin]:
        """Every pin a solve holds now: the pins, then the feet of the drag going on."""
        return self.pins + list(self.drag.feet if self.drag is not None else ())

    def target_priority(self, priority: int | None) -> int:
        """A target's priority: the one given, else :meth:`drag_priority` (as ``kinematics ik``
        takes a target without ``--priority``)."""
        return self.drag_priority() if priority is None else priority

    def drag_priority(self) -> int:
        """The dragged joint's priority: after the balance when it is on (2), else after the
        pins (1), else 0."""
        return (BALANCE_PRIORITY + 1) if self.balance else int(bool(self.holding()))

    def active(self) -> bool:
        """Whether posing changes the shown posture (pins, a drag, or a posture made by one)."""
        return bool(self.pins) or self.drag is not None or bool(self.posed)

    def support_feet(self, skeleton: Skeleton) -> set[str]:
        """The foot bones the support is drawn from: pinned now, or pinned by a drag to come.

        The feet held now (pins, and the feet of the drag going on); when no
        joint is dragged and :attr:`pin_feet` is on, every foot.
        """
        held = {pinned.bone for pinned in self.holding()}
        feet = {foot[0] for foot in foot_bones(skeleton)}
        if self.drag is None and self.pin_feet:
            return feet
        return held & feet

    def goals(self) -> list[tuple[Chain, Target]]:
        """The pins' pairs and the dragged joint's, as :func:`kinematics.solve_ik` takes them."""
        pairs = [held.goal() for held in self.holding()]
        drag = self.drag
        if drag is not None and drag.pin is None:
            pairs.append((drag.chain, Target(drag.position, priority=self.drag_priority())))
        return pairs

    def balance_goal(self, up: str) -> Balance | None:
        """The balance a solve keeps when it is on (:class:`kinematics.Balance`), else None.

        While a joint is dragged the centre of mass stays where it was at the
        press; else where it is in the start posture of each solve. ``up`` is
        the files' vertical axis.
        """
        if not self.balance:
            return None
        point = None if self.drag is None else self.drag.center
        return Balance(priority=BALANCE_PRIORITY, point=point, up=up)

    def start_drag(self, skeleton: Skeleton, posture: Posture, bone: str) -> JointDrag:
        """Grab the joint at the end of ``bone`` where ``posture`` has it.

        The feet are pinned there too with :attr:`pin_feet` (but a foot the
        joint is on, or one pinned already); a pinned joint is moved with its pin.
        """
        pose = forward_kinematics(skeleton, posture)
        feet = []
        if self.pin_feet:
            for foot in foot_bones(skeleton):
                if self.pinned(foot[0]) is None and not free_foot(skeleton, foot, bone):
                    feet.append(IKPin.at(skeleton, posture, foot[0]))
        position = pose.end[skeleton.bone_index(bone)].copy()
        chain = body_chain(skeleton, bone)
        center = body_center(skeleton, pose)
        self.drag = JointDrag(chain, position, tuple(feet), self.pinned(bone), center)
        return self.drag

    def move_drag(self, position: np.ndarray) -> None:
        """Move the dragged joint's goal (or its pin) to ``position``, file length units."""
        drag = self.drag
        drag.moved = drag.moved or not np.array_equal(position, drag.position)
        drag.position = np.asarray(position, dtype=float)
        if drag.pin is not None:
            self.pins[drag.pin].position = drag.position.copy()

    def end_drag(self) -> None:
        """Let go: the chains of a drag that moved join :attr:`posed`, so the posture it made
        stays."""
        drag, self.drag = self.drag, None
        if drag is None or not drag.moved:
            return
        made = [drag.chain] + [held.chain for held in drag.feet]
        names = {str(chain) for chain in self.posed}
        self.posed += tuple(chain for chain in made if str(chain) not in names)

    def add_pin(self, skeleton: Skeleton, posture: Posture, bone: str) -> IKPin:
        """Pin ``bone`` where ``posture`` has it (again, if it is pinned already).

        Raises
        ------
        ValueError
            For an unknown bone.
        """
        held = IKPin.at(skeleton, posture, bone)
        index = self.pinned(bone)
        if index is None:
            self.pins.append(held)
        else:
            self.pins[index] = held
        return held

    def toggle_pin(self, skeleton: Skeleton, posture: Posture, bone: str) -> bool:
        """Pin ``bone`` where ``posture`` has it, or unpin it; whether it is pinned now.

        Raises
        ------
        ValueError
            For an unknown bone.
        """
        index = self.pinned(bone)
        if index is not None:
            del self.pins[index]
            return False
        self.add_pin(skeleton, posture, bone)
        return True

    def reset(self, skeleton: Skeleton, posture: Posture) -> None:
        """Back to ``posture``: nothing posed, each pin put on its bone there."""
        self.posed, self.posture, self.posed_on = (), None, None
        for index, held in enumerate(self.pins):
            self.pins[index] = IKPin.at(skeleton, posture, held.bone)

    def rebind(self, skeleton: Skeleton) -> None:
        """Make the chains anew on ``skeleton`` (the same bones, other limits); the drag ends."""
        self.posed = tuple(body_chain(skeleton, chain.effector) for chain in self.posed)
        for held in self.pins:
            held.chain = body_chain(skeleton, held.bone)
        self.drag = None

    def clear(self) -> None:
        """Forget the pins, the drag and the posed chains (another skeleton was opened)."""
        self.pins.clear()
        self.drag, self.posed, self.posture, self.posed_on = None, (), None, None

    def inputs(self) -> tuple:
        """What a solve depends on of the posing, comparable with ``==``."""
        drag = self.drag
        return (
            tuple((h.bone, h.position.tobytes(), h.rotation.tobytes()) for h in self.holding()),
            None if drag is None else (drag.bone, drag.position.tobytes(), drag.pin),
            self.balance,
            self.translate_root,
            tuple(str(chain) for chain in self.posed),
        )
