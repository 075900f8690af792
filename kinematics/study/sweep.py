"""A measurable parameter study of the IK solvers (section 4.2 of the course report
the project started from).

Over a fixed, seeded set of reachable and unreachable targets for a chain and
a grid of solvers, step sizes, epsilons and iteration limits, solve every
target from the same posture and summarise convergence rate, iterations,
final error and time.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from ..core.fk import forward_kinematics
from ..core.motion import Posture
from ..core.skeleton import Skeleton
from ..ik.chain import Chain
from ..ik.options import SOLVER_NAMES, IKOptions
from ..ik.solve import solve_ik


@dataclass(frozen=True)
class StudyRow:
    """Summary of one grid point over all targets.

    Attributes
    ----------
    solver : str
    step, epsilon : float
    max_iterations : int
    reachable_rate, unreachable_rate : float
        Fraction of reachable / unreachable targets that converged.
    median_iterations : float
        Over the reachable targets.
    median_error : float
        Final (closest) distance over the reachable targets, length units.
    median_unreachable_error : float
        The same over the unreachable targets (nan when there are none).
    median_milliseconds : float
        Wall-clock time per solve over all targets.
    """

    solver: str
    step: float
    epsilon: float
    max_iterations: int
    reachable_rate: float
    unreachable_rate: float
    median_iterations: float
    median_error: float
    median_unreachable_error: float
    median_milliseconds: float


def study_targets(
    skeleton: Skeleton,
    posture: Posture,
    chain: Chain,
    reachable: int,
    unreachable: int,
    random_seed: int = 0,
    spread: float = 30.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Seeded targets for a chain.

    Reachable targets are the effector's end after turning every chain dof by
    a uniform random angle within ``±spread`` degrees, clamped to its limits.
    Unreachable ones lie in a random direction from the chain's base, 1.5
    times the chain's total bone length away.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
    chain : Chain
    reachable, unreachable : int
        How many of each, >= 0.
    random_seed : int
        Seed of the random number generator.
    spread : float
        Degrees.

    Returns
    -------
    targets : ndarray, shape (reachable + unreachable, 3)
        Length units, reachable ones first.
    is_reachable : ndarray of bool, shape (reachable + unreachable,)
    """
    if reachable < 0 or unreachable < 0 or reachable + unreachable == 0:
        raise ValueError("the study needs a positive number of targets")
    rng = np.random.default_rng(random_seed)
    scale = np.pi / 180.0 if posture.degrees else 1.0
    lower = skeleton.limits[chain.dof_bone, chain.dof_axis, 0] / scale
    upper = skeleton.limits[chain.dof_bone, chain.dof_axis, 1] / scale
    spread_unit = spread * np.pi / 180.0 / scale
    targets = []
    for _ in range(reachable):
        moved = posture.copy()
        values = moved.angles[chain.dof_bone, chain.dof_axis]
        values = values + rng.uniform(-spread_unit, spread_unit, values.shape)
        moved.angles[chain.dof_bone, chain.dof_axis] = np.clip(values, lower, upper)
        targets.append(forward_kinematics(skeleton, moved).end[chain.effector_index])
    pose = forward_kinematics(skeleton, posture)
    base = pose.start[chain.bones[0]]
    reach = float(skeleton.length[chain.bones].sum() + posture.stretch[chain.bones].sum())
    for _ in range(unreachable):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        targets.append(base + 1.5 * max(reach, 1.0) * direction)
    is_reachable = np.arange(reachable + unreachable) < reachable
    return np.array(targets).reshape(-1, 3), is_reachable


def run_study(
    skeleton: Skeleton,
    posture: Posture,
    chain: Chain,
    targets: np.ndarray,
    is_reachable: np.ndarray,
    solvers=SOLVER_NAMES,
    steps=(0.05, 0.1, 0.2, 0.5, 1.0),
    epsilons=(1e-2, 1e-3, 1e-4),
    max_iterations=(100, 1000),
    options: IKOptions | None = None,
) -> list[StudyRow]:
    """Solve every target at every grid point and summarise.

    Parameters
    ----------
    skeleton, posture, chain
        As for :func:`kinematics.solve_ik`; every solve starts from ``posture``.
    targets : ndarray, shape (N, 3)
    is_reachable : ndarray of bool, shape (N,)
    solvers, steps, epsilons, max_iterations : sequences
        The grid (their Cartesian product).
    options : IKOptions, optional
        The rest of the solver's options (limits, damping, restarts, ...);
        the defaults if omitted.

    Returns
    -------
    rows : list of StudyRow
        One per grid point, in grid order.
    """
    rows = []
    base = options or IKOptions()
    for solver, step, epsilon, limit in itertools.product(solvers, steps, epsilons, max_iterations):
        point = replace(base, solver=solver, step=step, epsilon=epsilon, max_iterations=limit)
        results = [
            solve_ik(skeleton, posture, [(chain, target)], **point.arguments())
            for target in targets
        ]
        converged = np.array([r.converged for r in results])
        errors = np.array([r.error for r in results])
        rows.append(
            StudyRow(
                solver=solver,
                step=float(step),
                epsilon=float(epsilon),
                max_iterations=int(limit),
                reachable_rate=_mean(converged[is_reachable]),
                unreachable_rate=_mean(converged[~is_reachable]),
                median_iterations=_median(
                    [r.iterations for r, ok in zip(results, is_reachable, strict=True) if ok]
                ),
                median_error=_median(errors[is_reachable]),
                median_unreachable_error=_median(errors[~is_reachable]),
                median_milliseconds=_median([1e3 * r.seconds for r in results]),
            )
        )
    return rows


def format_table(rows: list[StudyRow]) -> str:
    """The study rows as a plain-text table with a header line."""
    header = (
        f"{'solver':<9} {'step':>6} {'epsilon':>8} {'max_it':>6} {'reach%':>7} {'unreach%':>8} "
        f"{'med_it':>7} {'med_err':>9} {'unr_err':>9} {'med_ms':>8}"
    )
    lines = [header]
    for row in rows:
        lines.append(
            f"{row.solver:<9} {row.step:>6g} {row.epsilon:>8g} {row.max_iterations:>6d} "
            f"{100 * row.reachable_rate:>7.1f} {100 * row.unreachable_rate:>8.1f} "
            f"{row.median_iterations:>7.1f} {row.median_error:>9.3g} "
            f"{row.median_unreachable_error:>9.3g} {row.median_milliseconds:>8.3f}"
        )
    return "\n".join(lines)


def error_curves(
    skeleton: Skeleton,
    posture: Posture,
    chain: Chain,
    target: np.ndarray,
    steps,
    options: IKOptions,
) -> dict[float, np.ndarray]:
    """Error history (length units, shape (iterations + 1,)) of one target for each step.

    ``options`` gives everything but the step.
    """
    return {
        float(step): solve_ik(
            skeleton, posture, [(chain, target)], **replace(options, step=step).arguments()
        ).errors
        for step in steps
    }


def iterations_by_epsilon(
    rows: list[StudyRow], step: float, max_iterations: int
) -> dict[str, list]:
    """Per solver, ``(epsilon, median iterations)`` pairs at one step and iteration limit."""
    series: dict[str, list] = {}
    for row in rows:
        if row.step == step and row.max_iterations == max_iterations:
            series.setdefault(row.solver, []).append((row.epsilon, row.median_iterations))
    return {solver: sorted(points) for solver, points in series.items()}


def _mean(values) -> float:
    values = np.asarray(values, dtype=np.float64)
    return float(values.mean()) if values.size else float("nan")


def _median(values) -> float:
    values = np.asarray(values, dtype=np.float64)
    return float(np.median(values)) if values.size else float("nan")
