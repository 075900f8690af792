"""The skeleton: bones in topological order, as arrays."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

ROTATION_DOFS = ("rx", "ry", "rz")
TRANSLATION_DOFS = ("tx", "ty", "tz")
ALL_DOFS = ROTATION_DOFS + TRANSLATION_DOFS + ("l",)
METRES_PER_INCH = 0.0254


@dataclass(eq=False)
class Skeleton:
    """An Acclaim skeleton with bones in topological order, root first.

    Attributes
    ----------
    name : str
        The ASF ``:name``.
    bone_names : tuple of str, length B
        Bone names, ``"root"`` first, every parent before its children.
    parent : ndarray of int, shape (B,)
        Index of each bone's parent; -1 for the root.
    direction : ndarray, shape (B, 3)
        Unit direction of each bone in the global frame at rest (zeros for the root).
    length : ndarray, shape (B,)
        Bone lengths in file length units (0 for the root).
    axis : ndarray, shape (B, 3, 3)
        Each bone's local frame C (from the ASF ``axis`` line; for the root
        from ``orientation`` composed in the ``axis`` order).
    dofs : tuple of tuple of str, length B
        Each bone's dofs as listed in the ASF (lower case: rx ry rz tx ty tz l);
        for the root the ``order`` line.
    rotation_order : ndarray of int, shape (B, 3)
        Axis indices of the rotational dofs in the order they are applied
        (listed ones first; absent axes, whose angle is always 0, after them).
    dof_mask : ndarray of bool, shape (B, 3)
        Which rotation axes (x, y, z) each bone has as a dof.
    limits : ndarray, shape (B, 3, 2)
        Lower and upper limit of each rotational dof in radians, by axis;
        -inf/inf where the ASF gives none or the axis is not a dof.
    dof_limits : tuple of tuple of (float, float), length B
        Limits as written in the ASF, one pair per listed dof, in file units.
    root_position : ndarray, shape (3,)
        The ASF ``:root position``, file length units: an offset of the root
        that :func:`kinematics.read_amc` adds to the root's AMC translation
        (the root starts at ``root_position`` plus those values) and
        :func:`kinematics.write_amc` subtracts. For a BVH skeleton the root's
        ``OFFSET`` without the components its position channels replace
        (which give the root's position as it is).
    length_unit : float
        The ASF ``length`` unit (file units per inch-like unit; kept for writing).
    mass_unit : float
    degrees : bool
        Whether the ASF gave angles (axis, limits) in degrees.
    version : str
    documentation : str
    helper : ndarray of bool, shape (B,)
        Bones that are not joints of the source file but fixed segments added
        to map a BVH joint with several children onto bones (no dofs; see
        :mod:`kinematics.formats.bvh`). Bone lists for people leave them out.
        Default: none.
    end_site : ndarray of bool, shape (B,)
        Bones whose end point is a named end point (a BVH ``End Site``,
        called ``<joint>_end``). Default: the bones without children.
    rest_translation : ndarray, shape (B, 3)
        Translational dof values of the rest pose, file length units: row 0
        is ``root_position``; other rows the BVH ``OFFSET`` of joints with
        position channels (kept for writing); for a BVH root its whole
        ``OFFSET``. Default: zeros but row 0.
    unit_declared : bool
        Whether the file declares its length unit, as ``length_unit`` holds
        it: an ASF file's ``:units length`` (one file unit is ``1 /
        length_unit`` inches), a glTF file's metres (``length_unit`` 0.0254).
        BVH files declare none. Default: no.
    """

    name: str
    bone_names: tuple[str, ...]
    parent: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    axis: np.ndarray
    dofs: tuple[tuple[str, ...], ...]
    rotation_order: np.ndarray
    dof_mask: np.ndarray
    limits: np.ndarray
    dof_limits: tuple[tuple[tuple[float, float], ...], ...]
    root_position: np.ndarray
    length_unit: float = 1.0
    mass_unit: float = 1.0
    degrees: bool = True
    version: str = "1.10"
    documentation: str = ""
    helper: np.ndarray | None = None
    end_site: np.ndarray | None = None
    rest_translation: np.ndarray | None = None
    unit_declared: bool = False
    _index: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._index = {name: i for i, name in enumerate(self.bone_names)}
        count = len(self.bone_names)
        if self.helper is None:
            self.helper = np.zeros(count, dtype=bool)
        if self.end_site is None:
            has_child = np.zeros(count, dtype=bool)
            has_child[self.parent[self.parent >= 0]] = True
            self.end_site = ~has_child & (np.asarray(self.parent) >= 0)
        if self.rest_translation is None:
            self.rest_translation = np.zeros((count, 3))
            self.rest_translation[0] = self.root_position

    @property
    def metres_per_unit(self) -> float | None:
        """Metres per file length unit as the file declares it, ``None`` when it does not.

        ``0.0254 / length_unit`` (``length_unit`` <= 0 counts as 1): a CMU
        skeleton (``length 0.45``) has 0.0564 m per unit and stands about
        1.5-1.9 m tall.
        """
        if not self.unit_declared:
            return None
        return METRES_PER_INCH / (self.length_unit if self.length_unit > 0 else 1.0)

    @property
    def num_bones(self) -> int:
        """Number of bones B, the root included."""
        return len(self.bone_names)

    @property
    def num_rotation_dofs(self) -> int:
        """Number of rotational dofs over all bones."""
        return int(self.dof_mask.sum())

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the points :func:`kinematics.joint_positions` gives, length J.

        Every bone but the helpers (where it starts), and after each bone
        whose end is an end site that end, named ``<bone>_end`` after the
        nearest non-helper bone (``<bone>_end_2``, ``_end_3``, ... when a
        joint already has that name, so the names are unique): for a BVH
        skeleton the joints and End Sites in file order; for an ASF skeleton
        every bone and each leaf's end.
        """
        return tuple(name for name, _, _ in self._joints)

    @cached_property
    def joint_points(self) -> np.ndarray:
        """Where each joint is, shape (J, 2): bone index, and 0 for its start or 1 its end."""
        return np.array([(b, at) for _, b, at in self._joints], dtype=np.intp).reshape(-1, 2)

    @property
    def visible_bones(self) -> list[int]:
        """Indices of the bones that are not helpers (the joints of the source file)."""
        return [int(b) for b in np.flatnonzero(~self.helper)]

    @cached_property
    def _joints(self) -> list[tuple[str, int, int]]:
        joints = []
        taken = {name for bone, name in enumerate(self.bone_names) if not self.helper[bone]}
        for bone, name in enumerate(self.bone_names):
            if not self.helper[bone]:
                joints.append((name, bone, 0))
            if self.end_site[bone]:
                owner = bone
                while self.helper[owner] and self.parent[owner] >= 0:
                    owner = int(self.parent[owner])
                end, suffix = f"{self.bone_names[owner]}_end", 1
                while end in taken:  # a joint is called that already: _end_2, _end_3, ...
                    suffix += 1
                    end = f"{self.bone_names[owner]}_end_{suffix}"
                taken.add(end)
                joints.append((end, bone, 1))
        return joints

    def visible_parent(self, bone: int) -> int:
        """The nearest ancestor of ``bone`` that is not a helper (-1 for the root)."""
        parent = int(self.parent[bone])
        while parent >= 0 and self.helper[parent]:
            parent = int(self.parent[parent])
        return parent

    def bone_index(self, name: str) -> int:
        """Index of the bone called ``name``; ``KeyError`` naming it if unknown."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"unknown bone {name!r}") from None

    def children(self, bone: int) -> list[int]:
        """Indices of the direct children of bone index ``bone``."""
        return list(self._children[bone])

    @cached_property
    def _children(self) -> tuple[tuple[int, ...], ...]:
        """The children of every bone, computed once (the viewer asks every frame)."""
        return tuple(
            tuple(int(i) for i in np.flatnonzero(self.parent == bone))
            for bone in range(self.num_bones)
        )

    def descendants(self, bone: int) -> tuple[int, ...]:
        """The bones below ``bone``, depth first, helpers left out.

        Parameters
        ----------
        bone : int
            Bone index.

        Returns
        -------
        below : tuple of int
            Bone indices, each before the bones below it, children in
            index order; empty for a bone without children.
        """
        return self._descendants[bone]

    @cached_property
    def _descendants(self) -> tuple[tuple[int, ...], ...]:
        """:meth:`descendants` of every bone, computed once (the viewer asks every frame)."""
        lists = []
        for bone in range(self.num_bones):
            found, stack = [], list(reversed(self.children(bone)))
            while stack:
                below = stack.pop()
                if not self.helper[below]:
                    found.append(below)
                stack.extend(reversed(self.children(below)))
            lists.append(tuple(found))
        return tuple(lists)

    @cached_property
    def chain_bases(self) -> tuple[int, ...]:
        """Bones that can start a chain: those, helpers left out, with bones below them.

        Returns
        -------
        bases : tuple of int
            Bone indices in index order (the root first when it has children).
        """
        return tuple(b for b in self.visible_bones if self.descendants(b))

    def limb_end(self, bone: int) -> int:
        """The end of the limb from ``bone``: first children followed down, helpers skipped.

        Parameters
        ----------
        bone : int
            Bone index.

        Returns
        -------
        end : int
            The last bone that is not a helper on the path of first children
            down from ``bone``; ``bone`` itself without children.
        """
        end = bone
        while self.children(bone):
            bone = self.children(bone)[0]
            end = end if self.helper[bone] else bone
        return end

    def ancestors(self, bone: int) -> list[int]:
        """Indices from ``bone`` up to the root, ``bone`` first."""
        path = [bone]
        while self.parent[path[-1]] >= 0:
            path.append(int(self.parent[path[-1]]))
        return path

    @cached_property
    def written_limits(self) -> np.ndarray:
        """The limits of the rotational dofs as the file wrote them, shape (B, 3, 2).

        In the skeleton's own angle unit, by axis: ``dof_limits`` (the
        numbers of the file, not ``limits`` converted back, which can be a
        rounding step off: 90.00000000000001 for 90); -inf and inf where none
        were written.
        """
        table = np.tile([-np.inf, np.inf], (self.num_bones, 3, 1))
        for bone, written in enumerate(self.dof_limits):
            for listed, dof in enumerate(self.dofs[bone][: len(written)]):
                if dof in ROTATION_DOFS:
                    table[bone, ROTATION_DOFS.index(dof)] = written[listed]
        return table

    @cached_property
    def total_length(self) -> float:
        """The total length of the bones, file length units."""
        return float(self.length.sum())

    @cached_property
    def bone_arrays(self) -> tuple[np.ndarray, ...]:
        """The bone arrays the compiled kernels take, in their argument order.

        Returns
        -------
        arrays : tuple of ndarray
            ``(axis, rotation_order, dof_mask, parent, direction, length)``;
            the first four are what the Jacobian kernel needs.
        """
        return (
            self.axis,
            self.rotation_order,
            self.dof_mask,
            self.parent,
            self.direction,
            self.length,
        )

    @cached_property
    def ancestry(self) -> np.ndarray:
        """Ancestry matrix A, shape (B, B): ``A[b, a] = 1`` if a is b or above it."""
        matrix = np.zeros((self.num_bones, self.num_bones))
        for bone in range(self.num_bones):
            matrix[bone, self.ancestors(bone)] = 1.0
        return matrix
