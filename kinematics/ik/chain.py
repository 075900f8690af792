"""Kinematic chains: the bones inverse kinematics may move to bring an effector to a target."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..core.rotations import AXIS_LETTERS
from ..core.skeleton import Skeleton
from .codes import SLIDE


@dataclass(frozen=True, eq=False)
class Chain:
    """The bones on the path from ``base`` down to ``effector`` of a skeleton.

    The end point of the effector bone is the point that IK brings to the
    target. Every rotational dof of every bone on the path (``base`` and
    ``effector`` included) may move; bones without rotational dofs take part
    in the geometry but add no Jacobian columns. With ``translate`` the
    root's three translation dofs (the posture's ``translation[root]``, file
    length units along the world axes) are columns too, first: the chain
    can move the hips as well as turn them.

    Parameters
    ----------
    skeleton : Skeleton
    base : str
        The last bone (nearest the root) IK may move, e.g. ``"lowerback"``.
    effector : str
        The bone whose end point touches the target, e.g. ``"rfingers"``.
    translate : bool
        Whether the root's translation joins the chain's dofs; ``base`` must
        be the root then. ``Chain(skeleton, "root", "root", translate=True)``
        is the chain that moves the hips.

    Attributes
    ----------
    base, effector : str
    translate : bool
        As given.
    bones : ndarray of int, shape (N,)
        Skeleton indices of the chain's bones, ``base`` first, ``effector`` last.
    effector_index : int
        Skeleton index of the effector bone.
    dof_bone, dof_axis : ndarray of int, shape (D,)
        The chain's dofs (Jacobian columns): bone index and axis (0, 1, 2
        for rotations about x, y, z; :data:`SLIDE` + 0, 1, 2 for the root's
        translation along x, y, z, first when ``translate``), bones from
        ``base`` down, each bone's dofs in the order they are applied.
    dof_limits : ndarray, shape (D, 2)
        Lower and upper limit of each dof in radians (-inf/inf for none, and
        for the translation dofs).
    support : ndarray of int, shape (K,)
        The effector and all its ancestors, ascending: the bones forward
        kinematics must pose to place the effector.
    sweep_order : ndarray of int, shape (D,)
        Dof positions from the effector towards the base, each bone's dofs
        first-applied first (the order cyclic coordinate descent visits them).
    bone_names : tuple of str
        The skeleton's bone names, to check a chain is used with its skeleton.

    Raises
    ------
    ValueError
        When a name is not a bone of ``skeleton``, ``base`` is not
        ``effector`` or one of its ancestors, or ``translate`` is asked of a
        chain whose base is not the root.
    """

    skeleton: Skeleton = field(repr=False)
    base: str
    effector: str
    translate: bool = False
    bones: np.ndarray = field(init=False, repr=False)
    effector_index: int = field(init=False, repr=False)
    dof_bone: np.ndarray = field(init=False, repr=False)
    dof_axis: np.ndarray = field(init=False, repr=False)
    dof_limits: np.ndarray = field(init=False, repr=False)
    support: np.ndarray = field(init=False, repr=False)
    sweep_order: np.ndarray = field(init=False, repr=False)
    bone_names: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        base = _check_bone(self.skeleton, self.base, "base")
        effector = _check_bone(self.skeleton, self.effector, "effector")
        path = self.skeleton.ancestors(effector)
        if base not in path:
            raise ValueError(
                f"chain base {self.base!r} is not an ancestor of effector {self.effector!r} "
                f"(its ancestors are {', '.join(self.skeleton.bone_names[i] for i in path[1:])})"
            )
        bones = np.array(path[: path.index(base) + 1][::-1], dtype=np.intp)
        if not isinstance(self.translate, (bool, np.bool_)):
            raise ValueError(f"translate must be True or False; got {self.translate!r}")
        if self.translate and self.skeleton.parent[base] >= 0:
            root = self.skeleton.bone_names[path[-1]]
            raise ValueError(
                f"chain {self.base}:{self.effector} cannot translate: only a chain from the "
                f"root ({root}) moves the root's translation"
            )
        object.__setattr__(self, "translate", bool(self.translate))
        dof_bone, dof_axis = chain_dofs(self.skeleton, bones, self.translate)
        set_field = object.__setattr__
        set_field(self, "bones", bones)
        set_field(self, "effector_index", effector)
        set_field(self, "dof_bone", dof_bone)
        set_field(self, "dof_axis", dof_axis)
        set_field(self, "dof_limits", dof_limits(self.skeleton, dof_bone, dof_axis))
        set_field(self, "support", np.array(sorted(path), dtype=np.intp))
        set_field(self, "sweep_order", sweep_order(dof_bone))
        set_field(self, "bone_names", self.skeleton.bone_names)

    @property
    def num_dofs(self) -> int:
        """Number of dofs D (Jacobian columns), the root's translation included."""
        return len(self.dof_bone)

    @property
    def slides(self) -> int:
        """How many of the first dofs are the root's translations: 3 with ``translate``, else 0."""
        return 3 if self.translate else 0

    @property
    def rotation_dofs(self) -> tuple[np.ndarray, np.ndarray]:
        """Bone and axis (0, 1, 2) of the rotational dofs alone, shape (D - slides,) each."""
        return self.dof_bone[self.slides :], self.dof_axis[self.slides :]

    @property
    def dof_names(self) -> list[str]:
        """The dofs as ``"bone.rx"`` (or ``"root.tx"``) strings, in column order."""
        names = self.skeleton.bone_names
        return [
            f"{names[b]}.t{AXIS_LETTERS[a - SLIDE]}"
            if a >= SLIDE
            else f"{names[b]}.r{AXIS_LETTERS[a]}"
            for b, a in zip(self.dof_bone, self.dof_axis, strict=True)
        ]

    def __str__(self) -> str:
        return f"{self.base}:{self.effector}"

    @classmethod
    def parse(cls, skeleton: Skeleton, text: str) -> Chain:
        """A chain from ``"BASE:EFFECTOR"`` text (the command line's form).

        Bone names may hold ``:`` themselves (Mixamo's ``mixamorig:LeftArm``):
        the text is split at each ``:`` in turn, and the one split whose two
        sides are both bones of ``skeleton`` is taken, so
        ``"mixamorig:LeftArm:mixamorig:LeftHand"`` is the chain from
        ``mixamorig:LeftArm`` to ``mixamorig:LeftHand``.

        Raises
        ------
        ValueError
            When there is no ``:``, when no split (or more than one) names two
            bones (the message lists the splits tried), or as :class:`Chain` does.
        """
        splits = [
            (text[:at].strip(), text[at + 1 :].strip())
            for at, character in enumerate(text)
            if character == ":"
        ]
        if not splits or not any(base and effector for base, effector in splits):
            raise ValueError(f"a chain is written BASE:EFFECTOR, got {text!r}")
        if len(splits) == 1:
            return cls(skeleton, *splits[0])
        names = set(skeleton.bone_names)
        found = [(base, effector) for base, effector in splits if {base, effector} <= names]
        if len(found) == 1:
            return cls(skeleton, *found[0])
        tried = ", ".join(f"{base!r} to {effector!r}" for base, effector in splits)
        if found:
            raise ValueError(
                f"chain {text!r} is ambiguous: more than one split at a ':' names two bones "
                f"({', '.join(f'{base!r} to {effector!r}' for base, effector in found)})"
            )
        raise ValueError(
            f"no split of chain {text!r} at a ':' names two bones (tried {tried}); "
            f"bones are {', '.join(skeleton.bone_names)}"
        )


def chain_dofs(
    skeleton: Skeleton, bones: np.ndarray, translate: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """The dofs of some bones, bone by bone, each in application order.

    Parameters
    ----------
    skeleton : Skeleton
    bones : ndarray of int, shape (N,)
        Bone indices in the order their dofs should be listed.
    translate : bool
        Whether the first bone (the root) lists its three translation dofs
        (axes ``SLIDE + 0, 1, 2``) before its rotations.

    Returns
    -------
    dof_bone, dof_axis : ndarray of int, shape (D,)
    """
    order = skeleton.rotation_order[bones]
    listed = skeleton.dof_mask[bones[:, None], order]
    dof_bone = np.broadcast_to(bones[:, None], order.shape)[listed].astype(np.intp)
    dof_axis = order[listed].astype(np.intp)
    if translate:
        dof_bone = np.concatenate([np.full(3, bones[0], dtype=np.intp), dof_bone])
        dof_axis = np.concatenate([SLIDE + np.arange(3, dtype=np.intp), dof_axis])
    return dof_bone, dof_axis


def dof_limits(skeleton: Skeleton, dof_bone: np.ndarray, dof_axis: np.ndarray) -> np.ndarray:
    """Lower and upper limits (D, 2) of dofs, radians; -inf/inf for the translation dofs."""
    rotations = np.minimum(dof_axis, SLIDE - 1)
    limits = skeleton.limits[dof_bone, rotations].copy()
    limits[dof_axis >= SLIDE] = [-np.inf, np.inf]
    return np.ascontiguousarray(limits)


def sweep_order(dof_bone: np.ndarray) -> np.ndarray:
    """Positions of dofs listed by :func:`chain_dofs`, bones last-listed first, each in order.

    Parameters
    ----------
    dof_bone : ndarray of int, shape (D,)
        Bone of each dof, ascending.

    Returns
    -------
    order : ndarray of int, shape (D,)
    """
    return np.lexsort((np.arange(len(dof_bone)), -dof_bone)).astype(np.intp)


def _check_bone(skeleton: Skeleton, name: str, role: str) -> int:
    """Index of bone ``name``; ``ValueError`` naming the role when unknown."""
    try:
        return skeleton.bone_index(name)
    except KeyError:
        raise ValueError(
            f"unknown {role} bone {name!r}; bones are {', '.join(skeleton.bone_names)}"
        ) from None


class StackedChains(NamedTuple):
    """The dofs and index arrays of several chains solved together (:func:`stack_chains`).

    Attributes
    ----------
    dof_bone, dof_axis : ndarray of int, shape (D,)
        The union of the chains' dofs in :func:`kinematics.ik.chain.chain_dofs` order.
    limits : ndarray, shape (D, 2)
        Radians.
    effectors : ndarray of int, shape (T,)
    reach : ndarray of bool, shape (T, D)
        Whether each dof's bone is effector t or above it.
    active : ndarray of int, shape (K,)
        Bones to pose: the effectors and their ancestors, ascending.
    sweep_order : ndarray of int, shape (D,)
        CCD's visiting order.
    slides : int
        How many of the first dofs are the root's translations (0 or 3).
    """

    dof_bone: np.ndarray
    dof_axis: np.ndarray
    limits: np.ndarray
    effectors: np.ndarray
    reach: np.ndarray
    active: np.ndarray
    sweep_order: np.ndarray
    slides: int


def stack_chains(skeleton: Skeleton, chains: list[Chain]) -> StackedChains:
    """The union of the chains' dofs, their effectors and what each dof moves."""
    if len(chains) == 1:
        chain = chains[0]
        reach = np.ones((1, chain.num_dofs), dtype=np.bool_)
        effectors = np.array([chain.effector_index], dtype=np.intp)
        return StackedChains(
            chain.dof_bone,
            chain.dof_axis,
            chain.dof_limits,
            effectors,
            reach,
            chain.support,
            chain.sweep_order,
            chain.slides,
        )
    effectors = np.array([chain.effector_index for chain in chains], dtype=np.intp)
    movable = np.zeros(skeleton.num_bones, dtype=np.bool_)
    for chain in chains:
        movable[chain.bones] = True
    translate = any(chain.translate for chain in chains)
    dof_bone, dof_axis = chain_dofs(skeleton, np.flatnonzero(movable), translate)
    above = skeleton.ancestry[effectors] > 0.0
    reach = np.ascontiguousarray(above[:, dof_bone])
    limits = dof_limits(skeleton, dof_bone, dof_axis)
    return StackedChains(
        dof_bone,
        dof_axis,
        limits,
        effectors,
        reach,
        np.flatnonzero(above.any(axis=0)),
        sweep_order(dof_bone),
        3 if translate else 0,
    )
