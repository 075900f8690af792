"""Interactive inverse kinematics: chains with targets, the solver's options, the running solution.

Plain data and numpy, no GL and no ImGui; what the mouse and the panel do
with the targets (selection, hover, drag, widget fields) lives in
:mod:`viewer.model.ik_controls`. Targets live in file length units
(the skeleton's), like :func:`kinematics.solve_ik` wants them; the viewer
maps them to display space to draw and pick them (:meth:`viewer.model.scene.Scene.to_display`).

Each rendered frame solves once, starting from the previous solution (see
:meth:`IKSession.solve`), so a drag stays smooth whatever the target: a
reachable target converges within a few frames of a jump and costs almost
nothing once reached, an unreachable one costs one bounded solve per frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from kinematics import (
    Chain,
    FramesResult,
    IKOptions,
    IKResult,
    IKSolve,
    Motion,
    Posture,
    Skeleton,
    Target,
    forward_kinematics,
    solve_frames,
    warm_start,
)
from kinematics.ik.reference import (
    character_frame,
    check_reference,
    from_character,
    to_character,
)

from .posing import Posing, with_translation

FRAME_BUDGET = 0.003
"""Seconds of IK solving a frame may take; a longer solve goes on in the next frames.

The rest of a dragging frame takes about 12-15 ms on a software renderer
(``benchmarks/bench_viewer.py``); 3 ms of solving keeps the frames that solve
well under the 33 ms a smooth drag allows.
"""
FIRST_PART = 16
"""Iterations of the first part of a solve in a frame (the time per iteration is not known yet)."""
ORIENTATIONS = ("free", "hold", "set")
"""Whether a target's orientation is free, held where it was, or set with the rotate gizmo."""
PLANTED = ("foot", "toe")
"""Effectors whose name holds one of these stay in the world by default; others follow."""
TARGET_COLORS = np.array(
    [
        [0.15, 0.75, 0.95],  # sky blue
        [0.90, 0.25, 0.75],  # magenta
        [0.45, 0.90, 0.30],  # green
        [0.98, 0.90, 0.20],  # yellow
        [0.55, 0.45, 1.00],  # violet
        [0.20, 0.95, 0.75],  # turquoise
        [1.00, 0.45, 0.50],  # coral
        [0.65, 0.85, 1.00],  # pale blue
    ]
)


def parse_target_text(skeleton: Skeleton, text: str) -> tuple[Chain, str]:
    """The chain and frame of reference of ``BASE:EFFECTOR[@world|@character]``.

    Without ``@``, a foot or toe effector stays in the world and any other
    follows the character (:data:`PLANTED`).

    Raises
    ------
    ValueError
        For a bad chain or an unknown frame of reference.
    """
    chain_text, at, reference = text.partition("@")
    chain = Chain.parse(skeleton, chain_text)
    if not at:
        reference = "world" if planted(chain) else "character"
    return chain, check_reference(reference.strip())


def planted(chain: Chain) -> bool:
    """Whether the chain ends in a foot or toe (:data:`PLANTED`): pinned and held flat."""
    return any(word in chain.effector.lower() for word in PLANTED)


@dataclass(eq=False)
class IKTarget:
    """A chain and the world point its effector should reach.

    Attributes
    ----------
    chain : Chain
    position : ndarray, shape (3,)
        Target point in the world at the shown frame, file length units.
    color : ndarray, shape (3,)
        Display colour, linear RGB in [0, 1].
    reference : {"world", "character"}
        Whether the target stays in the world or moves with the character
        (:mod:`kinematics.ik.reference`).
    anchor : ndarray, shape (3,) or None
        The target in the character frame (``reference="character"``).
    frame : tuple of ndarray or None
        The character frame ``(heading, origin)`` of the shown frame.
    placed : ndarray, shape (3,) or None
        ``position`` as :meth:`follow` last left it: a different ``position``
        means the target was moved since, and is anchored where it now is.
    orientation : {"free", "hold", "set"}
        Whether the effector bone's orientation is free, held where it was
        when chosen, or set (by the rotate gizmo).
    rotation : ndarray, shape (3, 3) or None
        The effector bone's global rotation to reach (``Pose.rotation``, file
        axes) when not free; it turns with the heading of a character target.
    result : IKResult or None
        The last solve that included this target.
    result_row : int
        This target's row in ``result.effectors``.
    priority : int or None
        Its level of strict priority, 0 first (:class:`kinematics.Target`);
        None for the default: 2 with the balance, 1 with pins, else 0
        (:meth:`viewer.model.posing.Posing.target_priority`).
    """

    chain: Chain
    position: np.ndarray
    color: np.ndarray
    reference: str = "world"
    anchor: np.ndarray | None = None
    frame: tuple[np.ndarray, np.ndarray] | None = None
    placed: np.ndarray | None = None
    orientation: str = "free"
    rotation: np.ndarray | None = None
    result: IKResult | None = None
    result_row: int = 0
    priority: int | None = None

    def follow(self, frame: tuple[np.ndarray, np.ndarray]) -> None:
        """Take the character frame of the shown frame; a following target moves with it.

        A target moved since the last call (a drag, the gizmo, a typed value)
        is first anchored where it was put, in the frame it was put in.
        """
        if self.reference == "character":
            moved = self.placed is None or not np.array_equal(self.position, self.placed)
            if self.anchor is None or moved:
                self.anchor = to_character(self.position, self.frame or frame)
            self.position = from_character(self.anchor, frame)
            self.placed = self.position.copy()
            if self.rotation is not None and self.frame is not None:
                self.rotation = frame[0] @ self.frame[0].T @ self.rotation
        self.frame = frame

    def set_orientation(self, orientation: str, skeleton: Skeleton, posture: Posture) -> None:
        """Free the orientation, or hold or set it (from the effector's in ``posture``)."""
        if orientation not in ORIENTATIONS:
            raise ValueError(
                f"orientation is one of {', '.join(ORIENTATIONS)}; got {orientation!r}"
            )
        self.orientation = orientation
        if orientation == "free":
            self.rotation = None
        elif self.rotation is None:
            self.rotation = (
                forward_kinematics(skeleton, posture).rotation[self.chain.effector_index].copy()
            )

    def goal(self, priority: int = 0):
        """What the solver reaches for: the point, or a :class:`kinematics.Target` with rotation
        or at a later ``priority``."""
        free = self.orientation == "free" or self.rotation is None
        if free and priority == 0:
            return self.position
        return Target(self.position, None if free else self.rotation, priority=priority)

    def orientation_error(self) -> float | None:
        """Degrees between the effector's orientation and the target's (None when free)."""
        if self.result is None or self.orientation == "free":
            return None
        value = float(self.result.orientation_errors[self.result_row])
        return None if np.isnan(value) else value

    def set_reference(self, reference: str) -> None:
        """Switch the frame of reference, keeping the target where it is now."""
        self.reference = check_reference(reference)
        self.anchor = self.placed = None

    @property
    def name(self) -> str:
        """``BASE:EFFECTOR``."""
        return str(self.chain)

    def error(self) -> float | None:
        """Distance from the effector of the last solve to the target, file units."""
        if self.result is None:
            return None
        return float(np.linalg.norm(self.effector() - self.position))

    def effector(self) -> np.ndarray | None:
        """Effector end point of the last solve, shape (3,), file units."""
        if self.result is None:
            return None
        return self.result.effectors[self.result_row]


@dataclass
class IKSession:
    """Targets, the solver's options and the running solution.

    Attributes
    ----------
    enabled : bool
        Apply IK to the shown frame (and every frame while playing).
    targets : list of IKTarget
    options : IKOptions
        What every solve uses; replaced (it is frozen) when the panel edits it.
    solution : Posture or None
        The last solved posture: the next solve starts from it, and it is
        what the viewer shows while IK is enabled.
    last : IKResult or None
        The last solve that iterated, or the first after the chains changed
        (all targets together), for the convergence plot.
    last_chains : tuple of str
        The chains ``last`` solved, ``BASE:EFFECTOR``.
    used : IKOptions or None
        The options of the latest solve.
    solved_inputs : tuple or None
        What the last solve started from (start posture, targets, options):
        the solver is deterministic, so the same inputs are not solved again,
        and a target left where it cannot be reached costs nothing per frame.
    pending : IKSolve or None
        A solve that needed more than a frame's budget and goes on at the
        next frame (:attr:`solving`).
    pending_inputs : tuple or None
        What ``pending`` started from.
    up : {"y", "z"}
        The files' vertical axis (the scene's), for targets that follow the character.
    posing : Posing
        Pins, the joint dragged with the whole body, balance (:mod:`viewer.model.posing`).
    """

    enabled: bool = True
    targets: list[IKTarget] = field(default_factory=list)
    options: IKOptions = field(default_factory=IKOptions)
    solution: Posture | None = None
    last: IKResult | None = None
    last_chains: tuple[str, ...] = ()
    used: IKOptions | None = None
    solved_inputs: tuple | None = None
    pending: IKSolve | None = None
    pending_inputs: tuple | None = None
    up: str = "y"
    posing: Posing = field(default_factory=Posing)

    @property
    def solving(self) -> bool:
        """Whether a solve spread over frames is still going on."""
        return self.pending is not None

    def shown(self) -> Posture | None:
        """What the viewer shows: the closest pose so far of a solve going on, else the solution."""
        return self.pending.best_posture() if self.pending is not None else self.solution

    def active(self) -> bool:
        """Whether IK changes the shown posture (targets, pins, a joint dragged or posed)."""
        return self.enabled and (bool(self.targets) or self.posing.active())

    def chains(self) -> list[Chain]:
        """The chains whose dofs carry over from the last solution: the targets' (in target
        order), the pins' and the dragged joint's."""
        return [chain for chain, _ in self.pairs()]

    def pairs(self) -> list[tuple]:
        """The ``(chain, position or Target)`` pairs :func:`kinematics.solve_ik` takes.

        The targets first, in order (their chains from the root move its
        translation with ``posing.translate_root``), then the pins and the
        dragged joint (:meth:`viewer.model.posing.Posing.goals`).
        """
        posing = self.posing
        pairs = [
            (
                with_translation(target.chain) if posing.translate_root else target.chain,
                target.goal(posing.target_priority(target.priority)),
            )
            for target in self.targets
        ]
        return pairs + posing.goals()

    def solve_options(self) -> IKOptions:
        """The options of the next solve: :attr:`options`, but while a joint is dragged the
        closest pose is kept and no restart is made, so the body follows a cursor out of
        reach as far as it goes, smoothly."""
        if self.posing.drag is None:
            return self.options
        return replace(self.options, on_failure="keep", restarts=0)

    def add(self, skeleton: Skeleton, text: str, posture: Posture) -> IKTarget:
        """Add ``BASE:EFFECTOR[@REFERENCE]`` with its target on the effector of ``posture``.

        See :func:`parse_target_text` for the frame of reference; a foot or toe
        effector also holds its orientation (:func:`planted`).

        Raises
        ------
        ValueError
            For an unknown bone or a base that is not an ancestor of the effector.
        """
        chain, reference = parse_target_text(skeleton, text)
        position = forward_kinematics(skeleton, self.start_posture(posture)).end[
            chain.effector_index
        ]
        color = TARGET_COLORS[len(self.targets) % len(TARGET_COLORS)]
        target = IKTarget(chain, position.copy(), color, reference)
        target.follow(character_frame(skeleton, posture, self.up))
        if planted(chain):  # a planted foot stays flat
            target.set_orientation("hold", skeleton, self.start_posture(posture))
        self.targets.append(target)
        return target

    def remove(self, index: int) -> None:
        """Drop target ``index``; its chain follows the motion again from the next solve."""
        del self.targets[index]
        for rank, target in enumerate(self.targets):
            target.color = TARGET_COLORS[rank % len(TARGET_COLORS)]
        if not self.targets and not self.posing.active():
            self.solution = self.last = None

    def rebind(self, skeleton: Skeleton) -> None:
        """Make every chain anew on ``skeleton`` (the same bones, other limits); solve again."""
        for target in self.targets:
            target.chain = Chain(skeleton, target.chain.base, target.chain.effector)
        self.posing.rebind(skeleton)
        self.solution = self.pending = self.solved_inputs = None

    def clear(self) -> None:
        """Forget all targets, pins and the solution (another skeleton was opened)."""
        self.targets.clear()
        self.posing.clear()
        self.solution = self.last = None

    def start_posture(self, frame_posture: Posture) -> Posture:
        """Where the next solve starts: the frame's posture with the chains' dofs solved before.

        Parameters
        ----------
        frame_posture : Posture
            The motion's posture of the shown frame; not modified.

        Returns
        -------
        start : Posture
            A copy of ``frame_posture`` whose chain dofs are those of the
            last solution (:func:`kinematics.warm_start`), so that a drag
            continues from where it was and, during playback, the rest of
            the body follows the motion; on the frame a joint drag posed,
            the posed dofs are those of the pose (:mod:`viewer.model.posing`).
        """
        posing = self.posing
        if posing.here(frame_posture):
            frame_posture = warm_start(frame_posture, posing.posture, list(posing.posed))
        return warm_start(frame_posture, self.solution, self.chains())

    def solve(
        self,
        skeleton: Skeleton,
        frame_posture: Posture,
        budget: float | None = None,
        playing: bool = False,
    ) -> Posture:
        """Solve all targets together from :meth:`start_posture` and keep the result.

        With a ``budget``, a solve that needs longer stops when it is spent
        and goes on at the next call with the same inputs (:attr:`solving`),
        so no frame waits for it; what it returns in the end is what one
        call would return (:class:`kinematics.IKSolve`). Meanwhile the
        closest pose so far is returned. A solve overtaken by new inputs (a
        drag, playback) is dropped; under ``on_failure="keep"`` the next one
        starts from its closest pose.

        Parameters
        ----------
        skeleton : Skeleton
        frame_posture : Posture
            The motion's posture of the shown frame.
        budget : float, optional
            Seconds of solving allowed in this call; no limit if omitted.
        playing : bool
            The motion plays (a joint drag's pose is shown paused only).

        Returns
        -------
        posture : Posture
            The solved posture (with ``on_failure="revert"`` the start
            posture when not converged), also stored as :attr:`solution`;
            while :attr:`solving`, the closest pose so far.
        """
        self.follow(skeleton, frame_posture)
        self.posing.follow_frame(frame_posture, playing)
        start = self.start_posture(frame_posture)
        inputs = self.solve_inputs(start)
        if self.pending is not None and inputs != self.pending_inputs:
            overtaken, self.pending = self.pending, None
            if overtaken.options.on_failure == "keep":
                self.solution = overtaken.best_posture()
                self.posing.keep_posture(self.solution, frame_posture)
                start = self.start_posture(frame_posture)
                inputs = self.solve_inputs(start)
        if self.solution is not None and inputs == self.solved_inputs:
            return self.solution
        pairs = self.pairs()
        if not pairs:  # a posture posed by drags, nothing to reach: it is shown as it is
            self.solution, self.solved_inputs = start, inputs
            return start
        if self.pending is None:
            self.used = options = self.solve_options()
            balance = self.posing.balance_goal(self.up)
            self.pending = IKSolve(skeleton, start, pairs, options, balance=balance)
            self.pending_inputs = inputs
        if not advance_within(self.pending, budget):
            return self.pending.best_posture()
        result, self.pending = self.pending.result(), None
        self.keep_result(result)
        self.solution, self.solved_inputs = result.posture, inputs
        self.posing.keep_posture(result.posture, frame_posture)
        return result.posture

    def follow(self, skeleton: Skeleton, frame_posture: Posture) -> None:
        """Give every target the character frame of ``frame_posture`` (following ones move)."""
        if self.targets:
            frame = character_frame(skeleton, frame_posture, self.up)
            for target in self.targets:
                target.follow(frame)

    def solve_inputs(self, start: Posture) -> tuple:
        """Everything a solve from ``start`` depends on, comparable with ``==``."""
        return (
            start.angles.tobytes(),
            start.translation.tobytes(),
            tuple(
                (
                    str(t.chain),
                    t.position.tobytes(),
                    None if t.goal() is t.position else t.rotation.tobytes(),
                    t.priority,
                )
                for t in self.targets
            ),
            self.options,
            self.posing.inputs(),
        )

    def keep_result(self, result: IKResult) -> None:
        """Store a finished solve of every target: per target, and for the convergence plot."""
        for row, target in enumerate(self.targets):
            target.result, target.result_row = result, row
        chains = tuple(str(chain) for chain, _ in self.pairs())
        if result.iterations or self.last is None or chains != self.last_chains:
            self.last, self.last_chains = result, chains

    def bake(
        self, skeleton: Skeleton, motion: Motion, first: int, last: int, shown: int
    ) -> FramesResult:
        """:func:`kinematics.solve_frames` of the targets over frames ``first`` to ``last``.

        Starts from the current solution and keeps the last frame's solution.
        Targets that follow the character are where they are now at frame
        ``shown`` (0-based index); pins stay in the world. Its chains turn
        joints only (as :func:`kinematics.solve_frames` solves): the root's
        translation is each frame's own.

        Parameters
        ----------
        skeleton : Skeleton
        motion : Motion
            Not modified.
        first, last : int
            Frame range, 0-based indices, inclusive; clamped to the motion.
        shown : int
            The frame shown now, 0-based index.

        Returns
        -------
        result : FramesResult
        """
        self.used = self.options
        pairs = self.pairs()
        references = [target.reference for target in self.targets]
        result = solve_frames(
            skeleton,
            motion,
            pairs,
            first=first,
            last=last,
            options=self.options,
            start=self.solution,
            references=references + ["world"] * (len(pairs) - len(references)),
            placed_at=shown,
            up=self.up,
        )
        self.solution, self.solved_inputs = result.solution, None
        return result

    def restart(self) -> None:
        """Solve the next frame from the frame's own posture (after an options change)."""
        self.solution = self.pending = None

    def reset_posture(self, skeleton: Skeleton, frame_posture: Posture) -> None:
        """Back to the frame's own posture, each target and pin put on its bone there."""
        self.solution = None
        end = forward_kinematics(skeleton, frame_posture).end
        for target in self.targets:
            target.position = end[target.chain.effector_index].copy()
            target.result = None
        self.posing.reset(skeleton, frame_posture)
        self.last = None

    def target_to_effector(self, index: int) -> None:
        """Move target ``index`` onto its effector in the current solution."""
        effector = self.targets[index].effector()
        if effector is not None:
            self.targets[index].position = effector.copy()


def advance_within(solve: IKSolve, budget: float | None) -> bool:
    """Advance ``solve`` for about ``budget`` seconds (to the end if None); whether it finished.

    The first part is :data:`FIRST_PART` iterations; later parts are sized
    from the time per iteration so far to fit in what is left of the budget.
    """
    if budget is None:
        solve.advance(solve.options.max_iterations + 1)
        return True
    started, done = time.perf_counter(), solve.iterations
    part = FIRST_PART
    while not solve.advance(part):
        spent = time.perf_counter() - started
        if spent >= budget:
            return False
        per_iteration = spent / max(solve.iterations - done, 1)
        part = max(int((budget - spent) / per_iteration), 1)
    return True


def chain_angles(target: IKTarget, posture: Posture) -> list[float]:
    """The values of the target's chain dofs in ``posture`` (its unit), in column order."""
    chain = target.chain
    return posture.angles[chain.dof_bone, chain.dof_axis].tolist()
