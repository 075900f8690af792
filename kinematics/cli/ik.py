"""The ``ik`` and ``study`` subcommands of the ``kinematics`` command line."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..core.motion import Motion, Posture
from ..core.rotations import euler_rotation
from ..core.skeleton import Skeleton
from ..edit.warp import DisplacementKeys, apply_keys, key_from_posture
from ..formats.atomic import check_writable
from ..formats.dispatch import holds_skeleton, write_motion
from ..formats.joint_limits import read_joint_limits
from ..ik.chain import Chain
from ..ik.options import SOLVER_NAMES, IKOptions
from ..ik.solve import IKResult, solve_ik
from ..ik.target import Target, hold_orientation
from ..study.plot import PLOT_FORMATS, draw_study
from ..study.sweep import (
    error_curves,
    format_table,
    iterations_by_epsilon,
    run_study,
    study_targets,
)
from .convert import motion_output, read_motion
from .options import (
    KEEP_ROTATION,
    add_posing_options,
    add_rotation_options,
    add_solver_options,
    add_target_option,
    count_of,
    solver_options,
)
from .posing import (
    pin_pairs,
    posing_balance,
    posing_chains,
    posing_summary,
    target_priorities,
    with_priority,
)

STUDY_OPTIONS = ("limits", "damping", "restarts")
"""The solver options of ``study`` that are not part of its grid."""


def _words(text: str) -> tuple[str, ...]:
    return tuple(word.strip() for word in text.split(",") if word.strip())


def _comma_separated(kind, what: str):
    """An argparse type for ``A,B,C`` lists of ``kind`` values (``what`` names them in errors)."""

    def parse(text: str) -> tuple:
        try:
            values = tuple(kind(word) for word in _words(text))
        except ValueError:
            values = ()
        if not values:
            raise argparse.ArgumentTypeError(f"expected comma-separated {what}, got {text!r}")
        return values

    return parse


_numbers = _comma_separated(float, "numbers")
_integers = _comma_separated(int, "integers")


GRID = (
    ("--steps", "step", _numbers, (0.05, 0.1, 0.2, 0.5, 1.0), "step values"),
    ("--epsilons", "epsilon", _numbers, (1e-2, 1e-3, 1e-4), "convergence distances, length units"),
    ("--max-iterations", "max_iterations", _integers, (100, 1000), "iteration budgets"),
)
"""The numeric axes of the study grid: option, IKOptions field, parser, defaults, what they are."""


def register(subparsers) -> None:
    """Add the ``ik`` and ``study`` subcommands to an argparse subparsers object."""
    ik = subparsers.add_parser(
        "ik",
        help="bend chains so their effectors reach targets; write the posture as BVH or AMC",
        description="Solve inverse kinematics for one frame of an ASF/AMC or BVH motion, write "
        "the solved posture as a one-frame BVH or AMC (by the output's extension) and print a "
        "JSON summary (each effector's distance and, when oriented, its orientation error "
        "in degrees). Exit status 0 when converged, 1 when not.",
    )
    ik.add_argument(
        "--blend",
        type=count_of("a number of frames"),
        metavar="W",
        help="write the whole motion with the edit of --frame blended in and out over W frames "
        "on each side (a displacement key; without --blend: the one solved frame)",
    )
    _add_common(ik)
    add_target_option(
        ik, "target point of the matching --chain's effector (file length units)", required=True
    )
    add_rotation_options(ik)
    add_posing_options(ik)
    add_solver_options(ik)
    ik.add_argument(
        "-o",
        "--output",
        required=True,
        type=motion_output,
        help="file to write: .bvh, .glb, .gltf, or .amc (for a BVH or glTF input its .asf is "
        "written beside it)",
    )
    ik.set_defaults(run=run_ik)

    study = subparsers.add_parser(
        "study",
        help="measure solvers over seeded targets and a parameter grid",
        description="Over seeded reachable and unreachable targets and a grid of solvers, steps, "
        "epsilons and iteration limits, print a table and optionally plot the error per "
        "iteration and the iterations per epsilon.",
    )
    _add_common(study)
    study.add_argument(
        "--solvers",
        type=_words,
        default=SOLVER_NAMES,
        help=f"solvers to compare, comma-separated (default {','.join(SOLVER_NAMES)})",
    )
    for option, _, parse, default, what in GRID:
        study.add_argument(
            option,
            type=parse,
            default=default,
            help=f"{what}, comma-separated (default {','.join(f'{v:g}' for v in default)})",
        )
    study.add_argument(
        "--reachable", type=int, default=10, help="number of reachable targets (default 10)"
    )
    study.add_argument(
        "--unreachable", type=int, default=4, help="number of unreachable targets (default 4)"
    )
    study.add_argument(
        "--spread",
        type=float,
        default=30.0,
        help="a reachable target turns each chain dof by up to this many degrees, "
        "more than 0 and at most 180 (default 30)",
    )
    study.add_argument(
        "--random-seed", type=int, default=0, help="seed of the random targets (default 0)"
    )
    add_solver_options(study, STUDY_OPTIONS)
    study.add_argument(
        "--plot",
        help=f"file for the error and epsilon plots: {', '.join(PLOT_FORMATS)} "
        "(one file per chain, numbered, for several chains)",
    )
    study.set_defaults(run=run_study_command)


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("skeleton", type=Path, help="ASF skeleton, or a BVH or glTF file")
    parser.add_argument(
        "motion", type=Path, nargs="?", help="AMC motion holding the start posture (with an ASF)"
    )
    parser.add_argument(
        "--frame",
        type=int,
        help="frame number of the start posture, as the file numbers them (BVH: from 1; "
        "default: the first frame)",
    )
    parser.add_argument(
        "--chain",
        action="append",
        required=True,
        help="BASE:EFFECTOR, e.g. lowerback:rfingers or LeftArm:LeftHand",
    )
    parser.add_argument(
        "--joint-limits",
        type=Path,
        metavar="FILE",
        help="JSON or TOML file of joint limits in degrees, such as "
        '{"LeftForeArm": {"rx": [-10, 150]}} (BVH files hold none)',
    )


def run_ik(args: argparse.Namespace) -> int:
    """The ``ik`` subcommand; returns 0 when converged, 1 when not."""
    check_writable(args.output)
    skeleton, motion, posture, chains = _load(args)
    if len(args.target) != len(chains):
        raise ValueError(
            f"got {len(chains)} --chain but {len(args.target)} --target; give one each"
        )
    if len(args.rotation) > len(chains):
        raise ValueError(
            f"got {len(chains)} --chain but {len(args.rotation)} --rotation or --keep-rotation; "
            "give at most one each, in --chain order"
        )
    options = solver_options(args)
    chains = posing_chains(skeleton, chains, args)
    targets = [
        with_priority(_target(skeleton, posture, chain, point, rotation), priority)
        for chain, point, rotation, priority in zip(
            chains,
            args.target,
            args.rotation + [None] * (len(chains) - len(args.rotation)),
            target_priorities(len(chains), args),
            strict=True,
        )
    ]
    pins = pin_pairs(skeleton, posture, args)
    result = solve_ik(
        skeleton,
        posture,
        list(zip(chains, targets, strict=True)) + pins,
        **options.arguments(),
        balance=posing_balance(args),
    )
    if args.blend is None:
        written = _one_frame(motion, result.posture)
    else:
        frame = posture_index(args, motion)
        key = key_from_posture(motion, frame, result.posture, args.blend)
        written = apply_keys(motion, DisplacementKeys((key,)))
    write_motion(args.output, skeleton, written, holds_skeleton(args.skeleton))
    posing = (
        posing_summary(skeleton, posture, result, pins, args.pin)
        if pins or args.balance or args.translate_root
        else {}
    )
    print(summary_json(result, chains, args.target, posing))
    return 0 if result.converged else 1


def _target(skeleton: Skeleton, posture: Posture, chain: Chain, point, rotation) -> Target:
    """The target of one ``--chain``: its ``--target`` and its ``--rotation`` (degrees), if any."""
    if rotation is None:
        return Target(point)
    if rotation == KEEP_ROTATION:
        return Target(point, hold_orientation(skeleton, posture, chain).rotation)
    return Target(point, euler_rotation(rotation))


def summary_json(result: IKResult, chains: list[Chain], targets, posing=None) -> str:
    """The JSON line ``ik`` prints: strict JSON, a non-finite number written as ``null``.

    Each effector of ``chains`` (the first rows of the result; pins follow)
    gives its ``distance`` to the target point and its ``orientation_error``
    in degrees (``null`` when its orientation is free); ``posing``
    (:func:`kinematics.cli.posing.posing_summary`) adds ``pins`` and
    ``center_of_mass``.
    """
    count = len(chains)
    summary = {
        "converged": result.converged,
        "iterations": result.iterations,
        "restarts": result.restarts,
        "error": _number(result.error),
        "seconds": _number(result.seconds),
        "effectors": [
            {
                "chain": str(chain),
                "target": [_number(v) for v in target],
                "position": [_number(v) for v in position],
                "distance": _number(np.linalg.norm(np.subtract(target, position))),
                "orientation_error": _number(angle) if np.isfinite(angle) else None,
            }
            for chain, target, position, angle in zip(
                chains,
                targets,
                result.effectors[:count],
                result.orientation_errors[:count],
                strict=True,
            )
        ],
        **(posing or {}),
    }
    return json.dumps(summary, allow_nan=False)


def _number(value) -> float | None:
    """``value`` as a float, or ``None`` (JSON ``null``) when it is not finite."""
    value = float(value)
    return value if np.isfinite(value) else None


def run_study_command(args: argparse.Namespace) -> int:
    """The ``study`` subcommand; prints one table per chain, returns 0."""
    _check_study(args)
    skeleton, _, posture, chains = _load(args)
    options = solver_options(args, STUDY_OPTIONS)
    for chain in chains:
        targets, reachable = study_targets(
            skeleton,
            posture,
            chain,
            args.reachable,
            args.unreachable,
            args.random_seed,
            args.spread,
        )
        rows = run_study(
            skeleton,
            posture,
            chain,
            targets,
            reachable,
            solvers=args.solvers,
            steps=args.steps,
            epsilons=args.epsilons,
            max_iterations=args.max_iterations,
            options=options,
        )
        print(
            f"chain {chain}: {reachable.sum()} reachable, {(~reachable).sum()} unreachable "
            f"{'target' if len(targets) == 1 else 'targets'}"
        )
        print(format_table(rows))
        if args.plot:
            path = (
                args.plot
                if len(chains) == 1
                else _numbered(args.plot, str(chain).replace(":", "-"))
            )
            curves = error_curves(
                skeleton,
                posture,
                chain,
                targets[0],
                args.steps,
                replace(
                    options,
                    solver=args.solvers[0],
                    epsilon=min(args.epsilons),
                    max_iterations=max(args.max_iterations),
                ),
            )
            step = min(args.steps, key=lambda s: abs(s - 0.1))
            series = iterations_by_epsilon(rows, step, max(args.max_iterations))
            title = (
                f"{chain}: error per iteration ({args.solvers[0]}), "
                f"iterations per epsilon (step {step:g})"
            )
            draw_study(path, curves, series, title, epsilon=min(args.epsilons))
            print(f"wrote {path}")
    return 0


def _check_study(args: argparse.Namespace) -> None:
    """Check the study's options and its plot file before the long run.

    Raises
    ------
    ValueError, OSError
        Naming the option (or the plot file) and what it must be.
    """
    for solver in args.solvers:
        if solver not in SOLVER_NAMES:
            raise ValueError(f"unknown solver {solver!r}; solvers are {', '.join(SOLVER_NAMES)}")
    for option, field, *_ in GRID:
        for value in getattr(args, option[2:].replace("-", "_")):
            try:
                IKOptions(**{field: value})
            except ValueError as error:
                reason = str(error).split(" ", 1)[1]
                raise ValueError(f"{option}: each value {reason}") from None
    for option in ("reachable", "unreachable"):
        count = getattr(args, option)
        if count < 0:
            raise ValueError(f"--{option} must be a number of targets, 0 or more; got {count}")
    if args.reachable + args.unreachable == 0:
        raise ValueError("--reachable and --unreachable are both 0: the study needs a target")
    if not (0 < args.spread <= 180):  # also false for nan
        raise ValueError(
            f"--spread must be between 0 and 180 degrees (0 excluded); got {args.spread:g}"
        )
    if args.plot:
        if Path(args.plot).suffix.lower() not in PLOT_FORMATS:
            raise ValueError(
                f"--plot {args.plot}: the plot is written as {', '.join(PLOT_FORMATS)}; "
                "give a file name ending in one of them"
            )
        check_writable(args.plot)


def _load(args: argparse.Namespace) -> tuple[Skeleton, Motion, Posture, list[Chain]]:
    """The skeleton (with ``--joint-limits``), motion, start posture and chains of ik and study."""
    skeleton, motion = read_motion(args.skeleton, args.motion, args.command)
    if args.joint_limits is not None:
        skeleton = read_joint_limits(args.joint_limits, skeleton)
    chains = [Chain.parse(skeleton, text) for text in args.chain]
    posture = replace(motion.posture(posture_index(args, motion)), skeleton=skeleton)
    return skeleton, motion, posture, chains


def posture_index(args: argparse.Namespace, motion: Motion) -> int:
    """The 0-based index of ``--frame`` (a frame number of the file) in ``motion``."""
    frame = motion.first_frame if args.frame is None else args.frame
    index = frame - motion.first_frame
    if not 0 <= index < motion.num_frames:
        last = motion.first_frame + motion.num_frames - 1
        raise ValueError(
            f"frame {frame} is not in {args.motion or args.skeleton} "
            f"(frames {motion.first_frame}..{last})"
        )
    return index


def _one_frame(motion: Motion, posture: Posture) -> Motion:
    """``posture`` as a one-frame motion at the frame rate (and BVH frame time) of ``motion``."""
    return replace(Motion.from_postures([posture], motion.frame_rate), frame_time=motion.frame_time)


def _numbered(path: str, suffix: str) -> str:
    stem, dot, extension = path.rpartition(".")
    return f"{stem}-{suffix}.{extension}" if dot else f"{path}-{suffix}"
