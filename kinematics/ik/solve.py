"""Inverse kinematics: bend chains of bones so that their effectors reach targets.

Per iteration, for the effector points p_t of all (chain, target) pairs at
once (Buss 2004, "Introduction to inverse kinematics with Jacobian transpose,
pseudoinverse and damped least squares methods")::

    V      = target - p              (stacked, shape (3 T,))   stop when max_t |V_t| < epsilon
    J      = exact stacked Jacobian  (kinematics.ik.jacobian)
    dtheta = rule(J, step · V)       (kinematics.ik.compiled.rules: pinv, dls, transpose, sdls)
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
  (:func:`kinematics.ik.compiled.rules.held_update`).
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

from ..core.motion import Posture
from ..core.skeleton import Skeleton
from ..core.validation import check_posture
from .balance import NO_BALANCE, Balance, balance_error
from .checks import check_target_range
from .compiled.bundles import RESTARTED
from .options import IKOptions
from .prepared import PreparedSolve, effector_points
from .target import check_target_pairs, orientation_angles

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
    priorities : ndarray of int, shape (L,)
        The priorities of the levels, ascending (the targets' and the balance's).
    level_errors : ndarray, shape (L,)
        Worst error of each level in ``posture``, file length units, as
        ``error`` counts it (the balance level's: the centre of mass's
        horizontal distance from its point).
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
    priorities: np.ndarray
    level_errors: np.ndarray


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
    balance: Balance | None = None,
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
        least squares (see :mod:`kinematics.ik.compiled.rules`, :mod:`kinematics.ik.compiled.ccd`).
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
    balance : Balance, optional
        Keep the centre of mass's horizontal coordinates at a point, at the
        balance's priority (:mod:`kinematics.ik.balance`).

    Targets of several priorities (:class:`kinematics.Target`'s
    ``priority``), or a balance, are solved in strict priority
    (:mod:`kinematics.ik.compiled.priority`), by the pseudo-inverse (``pinv``) or
    damped least squares (``dls``): each level in the null space of the
    levels before it, limits hard at every level. Converged means every
    level is within ``epsilon``; with ``on_failure="keep"`` the pose
    returned is the closest level by level, each as near as the levels
    before it allow. The pose returned then has its first level made
    exact (to 1e-10 of the skeleton's size) by Newton steps on it alone,
    as long as they bring it closer. All targets of one priority and no balance solve exactly as
    before priorities existed.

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
    return IKSolve(skeleton, posture, targets, options, started, balance).run()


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
        balance: Balance | None = None,
    ):
        started = time.perf_counter() if started is None else started
        self.options = options or IKOptions()
        chains, goals, values = check_solve(skeleton, posture, targets)
        if balance is not None and not isinstance(balance, Balance):
            raise ValueError(f"balance must be a kinematics.Balance or None; got {balance!r}")
        self._skeleton, self._posture, self._values = skeleton, posture, values
        self._prepared = PreparedSolve(skeleton, chains, goals, self.options, balance)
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
        self._prepared.write_best(shown.angles, shown.translation, shown.degrees)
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
            prepared.write_solution(result.angles, result.translation, result.degrees)
        else:
            reached, turned = effector_points(
                self._skeleton, self._values, stacked.active, stacked.effectors, self._scale
            )
        goal = prepared.goal
        position_errors = np.sqrt(((goal.points - reached) ** 2).sum(axis=1))
        orientation_errors = orientation_angles(
            goal.keeps, goal.target_rotations, turned, goal.directions
        )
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
            position_errors=position_errors,
            orientation_errors=orientation_errors,
            priorities=np.array(prepared.priorities, dtype=np.int64),
            level_errors=self._level_errors(result, position_errors, orientation_errors),
        )

    def _level_errors(self, posture, position_errors, orientation_errors) -> np.ndarray:
        """The worst error (L,) of each level in ``posture``, as :attr:`IKResult.error` counts."""
        prepared = self._prepared
        levels, angle_scale = prepared.levels, prepared.goal.angle_scale
        if levels.count == 1 and (prepared.converged or self.options.on_failure == "keep"):
            return np.array([prepared.error])  # the error of the pose returned
        angles = np.nan_to_num(np.radians(orientation_errors)) * angle_scale
        worst, errors = np.maximum(position_errors, angles), np.zeros(levels.count)
        if levels.count == 1:
            errors[0] = worst.max()
        else:
            np.maximum.at(errors, levels.levels, worst)
        balance = levels.balance
        if balance.level != NO_BALANCE:
            distance = balance_error(self._skeleton, posture, balance)
            errors[balance.level] = max(errors[balance.level], distance)
        return errors

    def _copy_of_input(self) -> Posture:
        values = self._values
        return replace(
            self._posture,
            angles=values.angles.copy(),
            translation=values.translation.copy(),
            stretch=values.stretch.copy(),
        )
