"""Inverse kinematics: bend chains of bones so that their effectors reach targets.

Per iteration, for the effector points p_t of all (chain, target) pairs at
once (Buss 2004, "Introduction to inverse kinematics with Jacobian transpose,
pseudoinverse and damped least squares methods")::

    V      = target - p              (stacked, shape (3 T,))   stop when max_t |V_t| < epsilon
    J      = exact stacked Jacobian  (kinematics.ik.jacobian)
    dtheta = rule(J, step · V)       (kinematics.ik.rules: pinv, dls, transpose, sdls)
    theta += dtheta                   radians; then the joint limits

or, for ``ccd``, one sweep of cyclic coordinate descent (Wang and Chen 1991).

Oriented targets (:class:`kinematics.Target` with a ``rotation``). Each adds
three rows below the 3 T position rows: the angular velocity columns ``a_k``
of the dofs above its effector (projected as its ``keep`` says), and in V
the orientation error, the rotation vector ``log(R_target · G_b^T)``; both
times ``weight · rotation_weight`` (length units per radian, by default the
chain's length), so that a radian weighs like a displacement of that
length. A target's ``weight`` also multiplies its position rows. The error
of a pose is the worst over the targets of the distance and the orientation
angle times ``epsilon / angle_tolerance`` (in radians): it is below
``epsilon`` when every effector is within ``epsilon`` of its point and
within ``angle_tolerance`` degrees of its orientation. That error decides
convergence, the closest pose and the restarts below; with position-only
targets it is the worst distance.

Restarts. Every one of these rules is a local descent, and a chain whose
dofs meet their limits can settle in a constrained local minimum: a pose
where the dofs on limits would have to leave their range to get closer and
the free ones cannot. A descent has stalled when, shrinking at the rate of
its last ``STALL_WINDOW`` iterations, the error would not get below
``epsilon`` within the iterations left (a crawl that will arrive in time
goes on). Then, while ``restarts`` remain, the next iteration moves every dof
halfway from its start angle to a point of its range (the range's centre
first, then the points of Roberts' low-discrepancy sequence; the range is cut
to the start angle ± pi) and the descent goes on from there. The points are
fixed, so a solve is deterministic; ``restarts=0`` is the course method's
single descent. When the last restart's descent stalls as well, the solve goes on
from the closest pose found, to the end. Each restart, and that return,
takes one iteration; iterations and the budget ``max_iterations`` count over
all descents.

Joint limits, ``limits=`` (the modes of :data:`kinematics.ik.options.LIMIT_MODES`):

- ``"on"`` (or ``True``): clamp and resolve. A dof whose update would cross its limit is set
  on the limit and removed from the Jacobian, the part of the displacement it
  achieved is subtracted, and the step is solved again with the remaining
  dofs, until no free dof crosses (Baerlocher and Boulic 2004 call this the
  clamping loop). A dof on its limit that every step pushes out costs a
  solve each iteration; ``pinv`` and ``dls`` solve all of an iteration's
  passes from one factor when the last iteration took out the same few dofs
  (:func:`kinematics.ik.rules.held_update`).
- ``"clamp"``: the course method's plain clamp of every angle after the update.
- ``"off"`` (or ``False``): limits ignored.

With limits ``"on"`` or ``"clamp"``, dofs that start outside their limits are
first clamped, and no angle of a converged or kept result lies outside its
limit, exactly, in the posture's own unit: after the conversion back from
radians the chain's dofs are clamped to the limits in that unit (as the ASF
wrote them when the units agree), so a limit of 90 degrees gives at most 90.0,
never 90.00000000000001. A solve reverted under ``on_failure="revert"``
returns the start posture exactly as given, dofs outside their limits
included. CCD clamps each dof as it turns it, so ``"on"`` and ``"clamp"`` are
the same there.

A dof of a chain also moves the effectors of the other chains that lie below
it, and the stacked Jacobian has those entries, so chains may share bones.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..core.fk_kernel import PoseArrays, SkeletonArrays, pose_bones
from ..core.motion import Posture
from ..core.skeleton import ROTATION_DOFS, Skeleton
from ..core.validation import DofArrays, check_posture
from .chain import Chain, stack_chains
from .checks import check_target_range
from .codes import KEEP_CODES, LIMIT_CODES, LIMITS_OFF, SOLVERS
from .kernel import (
    BEST,
    ERROR,
    ITERATIONS,
    RESTARTED,
    STARTED,
    SolveSettings,
    TargetArrays,
    solve_kernel,
    solve_state,
)
from .options import IKOptions
from .target import Target, check_target_pairs, orientation_angles, rotation_weight

_DEFAULTS = IKOptions()


@dataclass(eq=False)
class IKResult:
    """The outcome of :func:`solve_ik`.

    Attributes
    ----------
    posture : Posture
        The solved posture: a new object in the input's unit, its arrays
        float64. On failure with ``on_failure="revert"`` a copy of the input
        with the same values (limits not applied); with ``"keep"`` the posture
        of least error found.
    converged : bool
        Whether every effector came within ``epsilon`` of its target point
        and within ``angle_tolerance`` degrees of its orientation.
    iterations : int
        Iterations performed, restarts included: 0 when the effectors
        already were on target or the chains have no rotational dof.
    restarts : int
        How many times a stalled descent started again (see the module docstring).
    error : float
        Worst error over the targets of the closest pose the solver
        reached (the returned one unless reverted; the final one when
        converged), file length units: the distance, or an orientation
        angle times ``epsilon / angle_tolerance`` when larger (see the
        module docstring; the distance alone without oriented targets).
    errors : ndarray, shape (iterations + 1,)
        Worst error before the first iteration and after each one.
    seconds : float
        Wall-clock time of the call.
    effectors : ndarray, shape (T, 3)
        Effector end points in ``posture``, one row per target.
    rotations : ndarray, shape (T, 3, 3)
        Global rotations G_b of the effector bones in ``posture``.
    position_errors : ndarray, shape (T,)
        Distance from each effector to its target point, file length units.
    orientation_errors : ndarray, shape (T,)
        Angle, degrees, between each effector's orientation and its target's
        (the part its ``keep`` holds); nan for a target without rotation.
    """

    posture: Posture
    converged: bool
    iterations: int
    restarts: int
    error: float
    errors: np.ndarray
    seconds: float
    effectors: np.ndarray
    rotations: np.ndarray
    position_errors: np.ndarray
    orientation_errors: np.ndarray


def solve_ik(
    skeleton: Skeleton,
    posture: Posture,
    targets,
    solver: str = _DEFAULTS.solver,
    step: float = _DEFAULTS.step,
    epsilon: float = _DEFAULTS.epsilon,
    max_iterations: int = _DEFAULTS.max_iterations,
    limits: bool | str = _DEFAULTS.limits,
    on_failure: str = _DEFAULTS.on_failure,
    damping: float = _DEFAULTS.damping,
    restarts: int = _DEFAULTS.restarts,
    angle_tolerance: float = _DEFAULTS.angle_tolerance,
) -> IKResult:
    """Move the chains' dofs so that each effector reaches its target.

    The keyword arguments are those of :class:`kinematics.IKOptions`, with
    its defaults; ``solve_ik(skeleton, posture, targets, **options.arguments())``
    solves with an options object.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
        The start posture; never modified. Its arrays must have the
        skeleton's shapes, (B, 3), (B, 3) and (B,), and hold finite real
        numbers (integers are taken as float64).
    targets : sequence of (Chain, Target or array_like of shape (3,))
        Chains with the world point (file length units) each effector's end
        should reach, or a :class:`kinematics.Target` that may also give the
        effector bone's global rotation. All pairs are solved together. A target may lie at
        most :data:`kinematics.ik.checks.TARGET_RANGE` (1e6) times the
        skeleton's size from the posture's root position, the size being the
        total length of the bones plus the absolute values of the posture's
        stretches and translations, at least one unit: no pose gets nearer a
        target farther away than that, and its distance could overflow.
        Chains without a rotational dof are not iterated (the result comes
        at once, converged when already on target).
    solver : {"pinv", "dls", "transpose", "ccd", "sdls"}
        Pseudo-inverse by SVD (the course method), damped least squares,
        Jacobian transpose, cyclic coordinate descent, or selectively damped
        least squares (see :mod:`kinematics.ik.rules`, :mod:`kinematics.ik.ccd`).
    step : float
        Fraction of the solver's update applied per iteration, > 0: the
        Jacobian rules solve for ``step`` times the error; CCD turns each dof
        by ``step`` times its best angle.
    epsilon : float
        Convergence distance, file length units, > 0.
    max_iterations : int
        1 to :data:`kinematics.ik.options.MAX_ITERATIONS`.
    limits : {"on", "clamp", "off"} or bool
        Clamp-and-resolve, plain clamp after the update, or no limits
        (``True`` is ``"on"``, ``False`` is ``"off"``).
    on_failure : {"revert", "keep"}
        When not converged: return the input posture, or the closest pose found.
    damping : float
        Damped least squares lambda, file length units, > 0 (``dls`` only).
        It trades accuracy near singularities for stability (Buss 2004,
        section 5) and depends on the skeleton's scale; 0.25 suits bones of a
        few units, as in the CMU skeletons.
    restarts : int
        At most this many new starts when a descent stalls short of the
        targets, >= 0 (see the module docstring); 0 is the course method's
        single descent.
    angle_tolerance : float
        Convergence angle of oriented targets, degrees, > 0.

    Returns
    -------
    result : IKResult

    Raises
    ------
    ValueError
        For a non-finite target or one out of range, a posture whose arrays
        have the wrong shape or type or hold non-finite values, a chain of
        another skeleton, or a parameter out of range; the message names it.
    """
    started = time.perf_counter()
    options = IKOptions(
        solver=solver,
        step=step,
        epsilon=epsilon,
        max_iterations=max_iterations,
        limits=limits,
        on_failure=on_failure,
        damping=damping,
        restarts=restarts,
        angle_tolerance=angle_tolerance,
    )
    return IKSolve(skeleton, posture, targets, options, started).run()


def check_solve(skeleton: Skeleton, posture: Posture, targets):
    """The checked arguments of a solve, as :func:`solve_ik` checks them.

    Returns
    -------
    chains : list of Chain
    goals : list of Target
    values : DofArrays
        The posture's arrays, float64.

    Raises
    ------
    ValueError
        As :func:`solve_ik`, for the targets, the posture and the targets' range.
    """
    chains, goals = check_target_pairs(skeleton, targets)
    points = np.array([goal.position for goal in goals])
    values = check_posture(skeleton, posture)
    check_target_range(skeleton, values, chains, points)
    return chains, goals, values


class PreparedSolve:
    """Solves of the same chains, kinds of targets and options, set up once.

    What a solve needs besides its start posture and its target points is
    built here once: the stacked chains, the kernel's target arrays, the
    limits (radians, and in each posture unit) and the solve state. Each
    solve then writes its points (:meth:`aim`) and start posture
    (:meth:`begin`) into those arrays and runs the compiled kernel
    (:meth:`advance`). :class:`IKSolve` (so :func:`solve_ik`) solves through
    one; :func:`kinematics.solve_frames` keeps one for a whole range of
    frames, so that per frame only the kernel runs.

    Parameters
    ----------
    skeleton : Skeleton
    chains : list of Chain
    goals : list of Target
        Checked (:func:`kinematics.ik.target.check_target_pairs`), one per chain.
    options : IKOptions

    Attributes
    ----------
    stacked : StackedChains
    goal : TargetArrays
        Its ``points`` (T, 3) and ``target_rotations`` (T, 3, 3) are written by :meth:`aim`.
    state : SolveState
        The kernel's state of the current solve.
    angles : ndarray, shape (B, 3)
        The pose of the current solve, radians: the start posture after
        :meth:`begin`, the pose reached as it advances.
    start_theta : ndarray, shape (D,)
        The stacked dofs' start angles, radians, before the limits.
    """

    def __init__(
        self, skeleton: Skeleton, chains: list[Chain], goals: list[Target], options: IKOptions
    ):
        self.skeleton, self.options = skeleton, options
        self.stacked = stack_chains(skeleton, chains)
        self.goal = target_arrays(skeleton, chains, goals, options)
        self.limit_code = LIMIT_CODES[options.limits]
        self._bones = SkeletonArrays(*skeleton.bone_arrays)
        self._settings = SolveSettings(
            SOLVERS[options.solver],
            self.limit_code,
            float(options.step),
            float(options.epsilon),
            int(options.max_iterations),
            int(options.restarts),
            float(options.damping),
            options.on_failure == "keep",
        )
        limits_of_dofs = self.stacked.limits
        if self.limit_code == LIMITS_OFF:
            limits_of_dofs = np.full(limits_of_dofs.shape, np.inf) * [-1.0, 1.0]
        self._lower = limits_of_dofs[:, 0].copy()
        self._upper = limits_of_dofs[:, 1].copy()
        dofs = len(self.stacked.dof_bone)
        self.state = solve_state(skeleton.num_bones, dofs, len(chains), options.max_iterations)
        self.angles = np.zeros((skeleton.num_bones, 3))
        self.start_theta = np.zeros(dofs)
        self._translation = self._stretch = None
        self._scale = 1.0
        self._unit_limits: dict[bool, tuple[np.ndarray, np.ndarray]] = {}

    def aim(self, points: np.ndarray) -> None:
        """Set the target points, shape (T, 3), file length units, of the next solves."""
        self.goal.points[:] = points

    def begin(
        self, angles: np.ndarray, translation: np.ndarray, stretch: np.ndarray, scale: float
    ) -> None:
        """Start a solve from the dof arrays of a posture (checked, float64 for the last two).

        ``angles`` (B, 3) is in radians times ``1 / scale``; ``translation``
        (B, 3) and ``stretch`` (B,) are kept, not copied, and must not change
        during the solve.
        """
        stacked, state = self.stacked, self.state
        # As new: the error history is zeroed only as far as the last solve wrote it.
        state.errors[: int(state.counters[ITERATIONS]) + 1] = 0.0
        for name, array in zip(state._fields, state, strict=True):
            if name == "pose":
                for part in array:
                    part.fill(0)
            elif name != "errors":
                array.fill(0)
        np.multiply(angles, scale, out=self.angles)
        self.start_theta[:] = self.angles[stacked.dof_bone, stacked.dof_axis]
        self._translation, self._stretch, self._scale = translation, stretch, scale

    def advance(self, iterations: int) -> bool:
        """Run at most ``iterations`` more iterations (>= 1); returns whether the solve is over."""
        return bool(
            solve_kernel(
                self.angles,
                self._translation,
                self._stretch,
                self._bones,
                self.stacked,
                self.goal,
                self._lower,
                self._upper,
                self._settings,
                self.state,
                max(int(iterations), 1),
            )
        )

    @property
    def converged(self) -> bool:
        """Whether the current pose is within ``epsilon`` of the targets (once finished)."""
        return bool(self.state.scores[ERROR] < self.options.epsilon)

    @property
    def iterations(self) -> int:
        """Iterations done so far, restarts included."""
        return int(self.state.counters[ITERATIONS])

    @property
    def error(self) -> float:
        """Error of the closest pose found, file length units (see :attr:`IKResult.error`)."""
        return float(self.state.scores[BEST])

    def write_solution(self, angles: np.ndarray, degrees: bool) -> None:
        """Write the solved dofs into ``angles`` (B, 3), a copy of the start's, in its unit.

        The dofs that moved take the reached angles; then the stacked dofs are
        clamped exactly to the limits in that unit (:meth:`clamp`).
        """
        stacked = self.stacked
        theta = self.angles[stacked.dof_bone, stacked.dof_axis]
        moved = theta != self.start_theta
        angles[stacked.dof_bone[moved], stacked.dof_axis[moved]] = theta[moved] / self._scale
        self.clamp(angles, degrees)

    def write_best(self, angles: np.ndarray, degrees: bool) -> None:
        """Write the closest pose found so far into ``angles`` (B, 3), in its unit (for display)."""
        stacked, state = self.stacked, self.state
        best = state.best_theta if state.counters[STARTED] else self.start_theta
        angles[stacked.dof_bone, stacked.dof_axis] = best / self._scale
        self.clamp(angles, degrees)

    def clamp(self, angles: np.ndarray, degrees: bool) -> None:
        """Clamp the stacked dofs of ``angles`` (B, 3) to the limits in its unit, unless off."""
        if self.limit_code == LIMITS_OFF:
            return
        stacked = self.stacked
        limits = self._unit_limits.get(bool(degrees))
        if limits is None:
            limits = limits_in_unit(self.skeleton, stacked.dof_bone, stacked.dof_axis, degrees)
            self._unit_limits[bool(degrees)] = limits
        angles[stacked.dof_bone, stacked.dof_axis] = np.clip(
            angles[stacked.dof_bone, stacked.dof_axis], *limits
        )


class IKSolve:
    """One :func:`solve_ik` call that can run in parts (a viewer spreads a long one over frames).

    ``IKSolve(skeleton, posture, targets, options)`` (an :class:`IKOptions`,
    the defaults if omitted; ``started``, a ``time.perf_counter()`` reading
    its ``seconds`` count from) checks its arguments as :func:`solve_ik`
    does; :meth:`advance` runs some iterations, and once
    :attr:`finished`, :meth:`result` is exactly what :func:`solve_ik` returns
    for the same arguments (the same iterations and the same posture,
    whatever the parts were), but for ``seconds``, which adds up the parts.

    Raises
    ------
    ValueError
        As :func:`solve_ik`.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        posture: Posture,
        targets,
        options: IKOptions | None = None,
        started: float | None = None,
    ):
        started = time.perf_counter() if started is None else started
        self.options = options or IKOptions()
        chains, goals, values = check_solve(skeleton, posture, targets)
        self._skeleton, self._posture, self._values = skeleton, posture, values
        self._prepared = PreparedSolve(skeleton, chains, goals, self.options)
        self._scale = math.pi / 180.0 if posture.degrees else 1.0
        self._prepared.begin(values.angles, values.translation, values.stretch, self._scale)
        self._finished = False
        self._seconds = time.perf_counter() - started

    @property
    def finished(self) -> bool:
        """Whether the solve is over (converged, or out of iterations)."""
        return self._finished

    @property
    def iterations(self) -> int:
        """Iterations done so far, restarts included."""
        return self._prepared.iterations

    def advance(self, iterations: int) -> bool:
        """Run at most ``iterations`` more iterations (>= 1); returns :attr:`finished`."""
        if self._finished:
            return True
        started = time.perf_counter()
        self._finished = self._prepared.advance(iterations)
        self._seconds += time.perf_counter() - started
        return self._finished

    def run(self) -> IKResult:
        """Run to the end and return :meth:`result`."""
        self.advance(self.options.max_iterations + 1)
        return self.result()

    def best_posture(self) -> Posture:
        """The closest pose found so far, a new posture in the input's unit (for display)."""
        shown = self._copy_of_input()
        self._prepared.write_best(shown.angles, shown.degrees)
        return shown

    def result(self) -> IKResult:
        """The outcome, once :attr:`finished`; ``ValueError`` before."""
        if not self._finished:
            raise ValueError("the solve is not finished: advance it first")
        prepared, options = self._prepared, self.options
        state, stacked = prepared.state, prepared.stacked
        iterations = prepared.iterations
        converged = prepared.converged
        result = self._copy_of_input()
        reached = state.points.copy()
        turned = state.pose.rotation[stacked.effectors]
        if converged or options.on_failure == "keep":
            prepared.write_solution(result.angles, result.degrees)
        else:
            reached, turned = effector_points(
                self._skeleton, self._values, stacked.active, stacked.effectors, self._scale
            )
        goal = prepared.goal
        return IKResult(
            posture=result,
            converged=converged,
            iterations=iterations,
            restarts=int(state.counters[RESTARTED]),
            error=prepared.error,
            errors=state.errors[: iterations + 1].copy(),
            seconds=self._seconds,
            effectors=reached,
            rotations=turned,
            position_errors=np.sqrt(((goal.points - reached) ** 2).sum(axis=1)),
            orientation_errors=orientation_angles(
                goal.keeps, goal.target_rotations, turned, goal.directions
            ),
        )

    def _copy_of_input(self) -> Posture:
        values = self._values
        return replace(
            self._posture,
            angles=values.angles.copy(),
            translation=values.translation.copy(),
            stretch=values.stretch.copy(),
        )


def limits_in_unit(
    skeleton: Skeleton, dof_bone: np.ndarray, dof_axis: np.ndarray, degrees: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper limits, shape (D,), of some dofs in degrees (``degrees``) or radians.

    In the ASF's own unit these are the numbers it wrote (``skeleton.dof_limits``),
    not the radian limits converted back, which can be a rounding step off
    (90.00000000000001 for 90).
    """
    if degrees != skeleton.degrees:
        limits = skeleton.limits[dof_bone, dof_axis]
        limits = np.degrees(limits) if degrees else limits
        return limits[:, 0], limits[:, 1]
    lower, upper = [], []
    for bone, axis in zip(dof_bone.tolist(), dof_axis.tolist(), strict=True):
        written = skeleton.dof_limits[bone]
        listed = skeleton.dofs[bone].index(ROTATION_DOFS[axis]) if written else None
        low, high = (-math.inf, math.inf) if listed is None else written[listed]
        lower.append(low)
        upper.append(high)
    return np.array(lower, dtype=np.float64), np.array(upper, dtype=np.float64)


def target_arrays(
    skeleton: Skeleton, chains: list[Chain], goals: list[Target], options: IKOptions
) -> TargetArrays:
    """The kernel's arrays of checked targets (:func:`kinematics.ik.target.check_target_pairs`)."""
    count = len(goals)
    target_rotations = np.tile(np.eye(3), (count, 1, 1))
    keeps = np.zeros(count, dtype=np.int64)
    row_weights = np.zeros(count)
    for t, (chain, goal) in enumerate(zip(chains, goals, strict=True)):
        if goal.oriented:
            target_rotations[t] = goal.rotation
            keeps[t] = KEEP_CODES[goal.keep]
            row_weights[t] = rotation_weight(skeleton, chain, goal)
    effectors = [chain.effector_index for chain in chains]
    return TargetArrays(
        np.array([goal.position for goal in goals]),
        np.array([goal.weight for goal in goals]),
        keeps,
        target_rotations,
        row_weights,
        np.ascontiguousarray(skeleton.direction[effectors]),
        options.epsilon / math.radians(options.angle_tolerance),
    )


def effector_points(
    skeleton: Skeleton, values: DofArrays, active, effectors, scale: float
) -> tuple[np.ndarray, np.ndarray]:
    """End points (T, 3) and rotations (T, 3, 3) of bones ``effectors`` (FK of ``active``)."""
    count = skeleton.num_bones
    start, end, rotation = np.zeros((count, 3)), np.zeros((count, 3)), np.zeros((count, 3, 3))
    pose = PoseArrays(start, end, rotation)
    bones = SkeletonArrays(*skeleton.bone_arrays)
    pose_bones(values.angles, scale, values.translation, values.stretch, bones, active, pose)
    return end[effectors], rotation[effectors]
