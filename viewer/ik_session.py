"""Interactive inverse kinematics: chains with targets, solver parameters, solving and baking.

Plain data and numpy, no GL and no ImGui. Targets live in file length units
(the skeleton's), like :func:`kinematics.solve_ik` wants them; the viewer
multiplies by the scene's display scale to draw and pick them.

Each rendered frame solves once, starting from the previous solution (see
:meth:`IKSession.solve`), so a drag stays smooth whatever the target: a
reachable target converges within a few frames of a jump and costs almost
nothing once reached, an unreachable one costs one bounded solve per frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kinematics import Chain, IKResult, Motion, Posture, Skeleton, forward_kinematics, solve_ik

PRESETS = {
    "left arm": "lclavicle:lhand",
    "left arm from shoulder": "lhumerus:lhand",
    "right arm": "rclavicle:rhand",
    "right arm from shoulder": "rhumerus:rhand",
    "left leg": "lfemur:lfoot",
    "right leg": "rfemur:rfoot",
    "spine to right fingers": "lowerback:rfingers",
}
SOLVERS = ("pinv", "dls", "transpose", "ccd", "sdls")
LIMIT_MODES = {"clamp and resolve": True, "plain clamp": "clamp", "off": False}
FAILURE_POLICIES = ("revert", "keep")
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


@dataclass
class IKParameters:
    """What :func:`kinematics.solve_ik` is called with, as the panel edits it.

    Attributes
    ----------
    solver : str
        One of :data:`SOLVERS`.
    step : float
        Fraction of the update applied per iteration.
    epsilon : float
        Convergence distance, file length units.
    max_iterations : int
    damping : float
        Damped least squares lambda, file length units (``dls``).
    limits : str
        A key of :data:`LIMIT_MODES`.
    on_failure : str
        One of :data:`FAILURE_POLICIES`.
    restarts : int
        New starts allowed when a descent stalls short of its targets.
    """

    solver: str = "pinv"
    step: float = 0.1
    epsilon: float = 1e-3
    max_iterations: int = 1000
    damping: float = 0.25
    limits: str = "clamp and resolve"
    on_failure: str = "revert"
    restarts: int = 4

    def solve_arguments(self) -> dict:
        """Keyword arguments for :func:`kinematics.solve_ik`."""
        return {
            "solver": self.solver,
            "step": float(self.step),
            "epsilon": float(self.epsilon),
            "max_iterations": int(self.max_iterations),
            "limits": LIMIT_MODES[self.limits],
            "on_failure": self.on_failure,
            "damping": float(self.damping),
            "restarts": int(self.restarts),
        }


@dataclass(eq=False)
class IKTarget:
    """A chain and the world point its effector should reach.

    Attributes
    ----------
    chain : Chain
    position : ndarray, shape (3,)
        Target point, file length units.
    color : ndarray, shape (3,)
        Display colour, linear RGB in [0, 1].
    result : IKResult or None
        The last solve that included this target.
    result_row : int
        This target's row in ``result.effectors``.
    """

    chain: Chain
    position: np.ndarray
    color: np.ndarray
    result: IKResult | None = None
    result_row: int = 0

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
    """Targets, parameters and the running solution.

    Attributes
    ----------
    enabled : bool
        Apply IK to the shown frame (and every frame while playing).
    targets : list of IKTarget
    parameters : IKParameters
    selected : int
        Index of the target the panel and the gizmo act on.
    hovered : int or None
        Target under the mouse cursor.
    dragging : int or None
        Target being dragged with the mouse.
    solution : Posture or None
        The last solved posture: the next solve starts from it, and it is
        what the viewer shows while IK is enabled.
    last : IKResult or None
        The last solve that iterated (all targets together), for the
        convergence plot.
    used : dict
        The :func:`kinematics.solve_ik` parameters of the latest solve.
    bake_range : list of int
        First and last frame (0-based, inclusive) to bake.
    save_path : str
        Where "Save as AMC" writes; empty for :func:`default_save_name`.
    preset : int
        Index into :data:`PRESETS` shown in the panel's combo.
    custom : list of int
        Base and effector bone indices shown in the panel's custom combos.
    show_gizmo : bool
        Show the translate gizmo on the selected target.
    solved_inputs : tuple or None
        What the last solve started from (seed posture, targets, parameters):
        the solver is deterministic, so the same inputs are not solved again,
        and a target left where it cannot be reached costs nothing per frame.
    """

    enabled: bool = True
    targets: list[IKTarget] = field(default_factory=list)
    parameters: IKParameters = field(default_factory=IKParameters)
    selected: int = 0
    hovered: int | None = None
    dragging: int | None = None
    solution: Posture | None = None
    last: IKResult | None = None
    used: dict = field(default_factory=dict)
    bake_range: list[int] = field(default_factory=lambda: [0, 0])
    save_path: str = ""
    preset: int = 0
    custom: list[int] = field(default_factory=lambda: [0, 0])
    show_gizmo: bool = True
    solved_inputs: tuple | None = None

    def active(self) -> bool:
        """Whether IK changes the shown posture."""
        return self.enabled and bool(self.targets)

    def add(self, skeleton: Skeleton, text: str, posture: Posture) -> IKTarget:
        """Add a chain ``BASE:EFFECTOR`` with its target on the effector of ``posture``.

        Raises
        ------
        ValueError
            For an unknown bone or a base that is not an ancestor of the effector.
        """
        chain = Chain.parse(skeleton, text)
        position = forward_kinematics(skeleton, self.seed(posture)).end[chain.effector_index]
        color = TARGET_COLORS[len(self.targets) % len(TARGET_COLORS)]
        target = IKTarget(chain, position.copy(), color)
        self.targets.append(target)
        self.selected = len(self.targets) - 1
        return target

    def remove(self, index: int) -> None:
        """Drop target ``index``; its chain follows the motion again from the next solve."""
        del self.targets[index]
        for rank, target in enumerate(self.targets):
            target.color = TARGET_COLORS[rank % len(TARGET_COLORS)]
        self.selected = min(self.selected, max(len(self.targets) - 1, 0))
        self.hovered = self.dragging = None
        if not self.targets:
            self.solution = self.last = None

    def clear(self) -> None:
        """Forget all targets and the solution (another skeleton was opened)."""
        self.targets.clear()
        self.selected, self.hovered, self.dragging = 0, None, None
        self.solution = self.last = None

    def seed(self, frame_posture: Posture) -> Posture:
        """Where the next solve starts: the frame's posture with the chains' dofs solved before.

        Parameters
        ----------
        frame_posture : Posture
            The motion's posture of the shown frame; not modified.

        Returns
        -------
        seed : Posture
            A copy of ``frame_posture`` whose chain dofs are those of the
            last solution, so that a drag continues from where it was and,
            during playback, the rest of the body follows the motion.
        """
        seed = frame_posture.copy()
        previous = self.solution
        if previous is None or previous.degrees != seed.degrees:
            return seed
        if previous.angles.shape != seed.angles.shape:
            return seed
        for target in self.targets:
            chain = target.chain
            seed.angles[chain.dof_bone, chain.dof_axis] = previous.angles[
                chain.dof_bone, chain.dof_axis
            ]
        return seed

    def solve(self, skeleton: Skeleton, frame_posture: Posture) -> Posture:
        """Solve all targets together from :meth:`seed` and keep the result.

        Parameters
        ----------
        skeleton : Skeleton
        frame_posture : Posture
            The motion's posture of the shown frame.

        Returns
        -------
        posture : Posture
            The solved posture (with ``on_failure="revert"`` the seed when
            not converged), also stored as :attr:`solution`.
        """
        seed = self.seed(frame_posture)
        inputs = self.solve_inputs(seed)
        if self.solution is not None and inputs == self.solved_inputs:
            return self.solution
        result = self.solve_from(skeleton, seed)
        self.solution, self.solved_inputs = result.posture, inputs
        return result.posture

    def solve_inputs(self, seed: Posture) -> tuple:
        """Everything a solve from ``seed`` depends on, comparable with ``==``."""
        return (
            seed.angles.tobytes(),
            seed.translation.tobytes(),
            tuple((str(t.chain), t.position.tobytes()) for t in self.targets),
            tuple(self.parameters.solve_arguments().items()),
        )

    def solve_from(self, skeleton: Skeleton, posture: Posture) -> IKResult:
        """One :func:`kinematics.solve_ik` call with every target, results stored per target."""
        pairs = [(target.chain, target.position) for target in self.targets]
        self.used = self.parameters.solve_arguments()
        result = solve_ik(skeleton, posture, pairs, **self.used)
        for row, target in enumerate(self.targets):
            target.result, target.result_row = result, row
        if result.iterations or self.last is None:
            self.last = result
        return result

    def restart(self) -> None:
        """Solve the next frame from the frame's own posture (after a parameter change)."""
        self.solution = None

    def reset_posture(self, skeleton: Skeleton, frame_posture: Posture) -> None:
        """Back to the frame's own posture, each target put on its effector there."""
        self.solution = None
        end = forward_kinematics(skeleton, frame_posture).end
        for target in self.targets:
            target.position = end[target.chain.effector_index].copy()
            target.result = None
        self.last = None

    def target_to_effector(self, index: int) -> None:
        """Move target ``index`` onto its effector in the current solution."""
        effector = self.targets[index].effector()
        if effector is not None:
            self.targets[index].position = effector.copy()


def bake(
    session: IKSession, skeleton: Skeleton, motion: Motion, first: int, last: int
) -> tuple[Motion, int]:
    """The motion with IK applied to frames ``first`` to ``last``, targets fixed in the world.

    Frames are solved in order, each from the frame's own posture with the
    chains' dofs of the previous frame's solution (as during playback).
    A frame whose solve fails under ``on_failure="revert"`` is left as it was.

    Parameters
    ----------
    session : IKSession
        Its targets and parameters are used; its solution is updated.
    skeleton : Skeleton
    motion : Motion
        Not modified.
    first, last : int
        Frame range, 0-based, inclusive; clamped to the motion.

    Returns
    -------
    baked : Motion
        A new motion.
    failed : int
        Number of frames left unchanged because IK did not converge.
    """
    baked = motion.copy()
    first, last = max(first, 0), min(last, motion.num_frames - 1)
    failed = 0
    for frame in range(first, last + 1):
        result = session.solve_from(skeleton, session.seed(motion.posture(frame)))
        if result.converged or session.parameters.on_failure == "keep":
            baked.set_posture(frame, result.posture)
            session.solution = result.posture
        else:
            failed += 1
    return baked, failed


def chain_angles(target: IKTarget, posture: Posture) -> list[float]:
    """The values of the target's chain dofs in ``posture`` (its unit), in column order."""
    chain = target.chain
    return posture.angles[chain.dof_bone, chain.dof_axis].tolist()


def default_save_name(motion_name: str) -> str:
    """``walk.amc`` -> ``walk-ik.amc``: the default file for a baked motion."""
    stem = motion_name[:-4] if motion_name.lower().endswith(".amc") else motion_name
    return f"{stem}-ik.amc"
