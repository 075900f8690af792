"""Full-body posing on the command line: the targets, pins and balance of ``--pin``, ``--priority``,
``--translate-root`` and ``--balance`` (:func:`kinematics.cli.options.add_posing_options`).

Shared by ``kinematics ik`` and the viewer's command line, so that both read
the options alike.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..core.fk import forward_kinematics
from ..core.mass import center_of_mass
from ..core.motion import Posture
from ..core.skeleton import Skeleton
from ..ik.balance import Balance
from ..ik.chain import Chain
from ..ik.solve import IKResult
from ..ik.target import Target, pin

BALANCE_PRIORITY = 1
"""The balance's priority from the command line: after the pins, before the other targets."""


def posing_chains(skeleton: Skeleton, chains: list[Chain], args: argparse.Namespace) -> list[Chain]:
    """``chains`` with ``--translate-root``: those from the root move its translation too."""
    if not args.translate_root:
        return chains
    return [
        Chain(skeleton, chain.base, chain.effector, translate=True)
        if skeleton.parent[chain.bones[0]] < 0
        else chain
        for chain in chains
    ]


def target_priorities(count: int, args: argparse.Namespace) -> list[int]:
    """The priority of each of ``count`` targets: the k-th ``--priority``, else the default.

    The default is 0; 1 when there are pins; one after the balance with ``--balance``.

    Raises
    ------
    ValueError
        When there are more ``--priority`` than ``--chain``.
    """
    given = list(args.priority)
    if len(given) > count:
        raise ValueError(
            f"got {count} --chain but {len(given)} --priority; give at most one each, "
            "in --chain order"
        )
    default = BALANCE_PRIORITY + 1 if args.balance else (1 if args.pin else 0)
    return given + [default] * (count - len(given))


def with_priority(target: Target, priority: int) -> Target:
    """``target`` at ``priority``."""
    return Target(
        target.position,
        target.rotation,
        target.weight,
        target.rotation_weight,
        target.keep,
        priority,
    )


def pin_pairs(skeleton: Skeleton, posture: Posture, args: argparse.Namespace) -> list[tuple]:
    """The (chain, target) pairs of the ``--pin`` bones, at priority 0.

    Raises
    ------
    ValueError
        For an unknown bone (listing the bones) or a bone pinned twice.
    """
    if len(set(args.pin)) != len(args.pin):
        twice = sorted({name for name in args.pin if args.pin.count(name) > 1})
        raise ValueError(f"--pin {', '.join(twice)} given more than once")
    root = skeleton.bone_names[int(np.flatnonzero(skeleton.parent < 0)[0])]
    pairs = []
    for bone in args.pin:
        target = pin(skeleton, posture, bone)
        pairs.append((Chain(skeleton, root, bone, translate=args.translate_root), target))
    return pairs


def posing_balance(args: argparse.Namespace, up: str = "y") -> Balance | None:
    """The :class:`kinematics.Balance` of ``--balance``, or ``None``."""
    return Balance(priority=BALANCE_PRIORITY, up=up) if args.balance else None


def posing_summary(
    skeleton: Skeleton, start: Posture, result: IKResult, pins: list[tuple], bones: list[str]
) -> dict:
    """The ``pins`` and ``center_of_mass`` of the ``ik`` command's JSON summary.

    ``pins`` maps each pinned bone to its ``distance`` (file length units)
    and ``orientation_error`` (degrees) from where it was pinned;
    ``center_of_mass`` gives the ``start`` and ``end`` points (file length units).
    """
    pose = forward_kinematics(skeleton, result.posture)
    held = {}
    for bone, (_, target) in zip(bones, pins, strict=True):
        index = skeleton.bone_index(bone)
        turn = target.rotation.T @ pose.rotation[index]
        cosine = np.clip((np.trace(turn) - 1.0) / 2.0, -1.0, 1.0)
        held[bone] = {
            "distance": float(np.linalg.norm(pose.end[index] - target.position)),
            "orientation_error": float(np.degrees(np.arccos(cosine))),
        }
    return {
        "pins": held,
        "center_of_mass": {
            "start": center_of_mass(skeleton, start).tolist(),
            "end": center_of_mass(skeleton, pose).tolist(),
        },
    }
