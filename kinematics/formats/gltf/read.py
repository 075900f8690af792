"""Reading glTF 2.0 files (``.glb``, ``.gltf``): the first skin's skeleton, a motion per animation.

The skeleton's joints are the joints of the file's first skin, named as
their nodes are, at their nodes' world positions in the rest pose (the
nodes' own transforms), in metres with y up as glTF has them
(``Skeleton.length_unit`` 0.0254, ``unit_declared``). Mapped onto bones as
a BVH file is (:mod:`kinematics.formats.bvh`): each joint J is a bone
starting at J with three rotation dofs ``rx ry rz``; its frame ``C`` is the
joint's rest orientation in the world, so its angles are its turn from
rest in its own frame, as an animator's pose of the bone. A joint with one
child runs to it; one with several children (or none) has length 0 and its
children hang from *helper* bones ``J>CHILD``. The root, and any joint that
an animation moves away from where its parent holds it, also has the
translation dofs ``tx ty tz``. A joint without children that no animation
touches is the End Site of its parent, named ``<parent>_end`` (as the writer
writes End Sites). Several top joints hang from their nearest common
ancestor node (the armature), or from a ``root`` at the origin.

Each animation is a motion, sampled as :mod:`kinematics.formats.gltf.animation`
says; its joint angles are Euler angles (``rx ry rz``, degrees) of each
joint's turn, unwrapped from frame to frame. Meshes, cameras and other
nodes are ignored.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from ...core.motion import Motion
from ...core.skeleton import METRES_PER_INCH, Skeleton
from ..bvh_hierarchy import span_geometry
from ..bvh_write import matrix_to_euler_exact
from ..errors import FormatError
from .animation import sample_animation
from .container import GltfFile
from .tree import World, local_transform, node_parents, static_local, world_transforms

FIXED = 1e-5
"""A joint whose offset from its parent changes by more than this much of the figure's size has
translation dofs (float32 exports that key every bone's location jitter by some 1e-7 m)."""
ROOT_NAME = "root"
"""The name of the root added at the origin under several top joints without a common node."""
ROTATIONS = ("rx", "ry", "rz")
MOVES = ("tx", "ty", "tz")


def read_gltf(path: str | Path, frame_rate: float | None = None) -> tuple[Skeleton, dict]:
    """Read a glTF 2.0 file's skeleton and its animations.

    Parameters
    ----------
    path : str or Path
        A ``.glb`` or ``.gltf`` file (its buffers in it, in data URIs or in
        files beside it).
    frame_rate : float, optional
        Sample every animation at this rate, Hz, from its first key to its
        last; by default at its keyframe times (see
        :mod:`kinematics.formats.gltf.animation`).

    Returns
    -------
    skeleton : Skeleton
        Metres, y up (see the module docstring).
    motions : dict of str to Motion
        One per animation, in file order, by the animation's name
        (``animation 1``, ``animation 2``... for unnamed ones); angles in degrees.

    Raises
    ------
    FormatError
        ``FILE: message`` for a file that is not glTF 2.0 or is broken:
        truncated, buffers or accessors of the wrong length, indices out of
        range, no skin, values that are not finite, a cycle in the node tree.
    OSError
        The file cannot be read.
    """
    if frame_rate is not None and not (0.0 < frame_rate < np.inf):
        raise ValueError(f"frame_rate must be a positive number of Hz; got {frame_rate!r}")
    try:
        return _read(GltfFile(path), frame_rate)
    except (FormatError, OSError):
        raise
    except (TypeError, AttributeError, IndexError, KeyError, ValueError, struct.error) as error:
        message = f"not a glTF file this program can read ({type(error).__name__}: {error})"
        raise FormatError(path, None, message) from None


class _Points:
    """The skeleton's joints in the file: node, parent joint, name, world rest transform."""

    def __init__(self, file: GltfFile):
        document = file.document
        if not document.skins:
            raise file.error("has no skin: the skeleton is read from the joints of the first skin")
        self.file, self.parent = file, node_parents(file)
        joints = document.skins[0].joints or []
        if not isinstance(joints, list) or not joints:
            raise file.error("skin 0 has no joints")
        joints = [file.index(j, document.nodes, "a joint of skin 0") for j in joints]
        if len(set(joints)) != len(joints):
            raise file.error("skin 0 lists a joint twice")
        joint_set = set(joints)
        above = {j: self._joint_above(j, joint_set) for j in joints}
        tops = [j for j in joints if above[j] < 0]
        self.nodes: list[int] = []
        self.point_parent: list[int] = []
        order = self._depth_first()
        top_parent = -1
        if len(tops) > 1:  # a root above them: their common node, or the origin
            self.nodes.append(self._common_ancestor(tops))
            self.point_parent.append(-1)
            top_parent = 0
        point_of = {}
        for node in order:
            if node in joint_set:
                point_of[node] = len(self.nodes)
                self.nodes.append(node)
                up = above[node]
                self.point_parent.append(point_of[up] if up >= 0 else top_parent)
        self.names = _unique([self._name(n) for n in self.nodes])
        relevant = set()
        for node in self.nodes:
            while node >= 0 and node not in relevant:
                relevant.add(node)
                node = int(self.parent[node])
        self.order = [n for n in order if n in relevant]
        self.static = {n: static_local(file, n) for n in self.order}

    def _joint_above(self, node: int, joints: set) -> int:
        up = int(self.parent[node])
        while up >= 0 and up not in joints:
            up = int(self.parent[up])
        return up

    def _depth_first(self) -> list[int]:
        order, stack = [], [n for n in range(len(self.parent)) if self.parent[n] < 0][::-1]
        nodes = self.file.document.nodes
        while stack:
            node = stack.pop()
            order.append(node)
            stack.extend(reversed([int(c) for c in nodes[node].children or []]))
        return order

    def _common_ancestor(self, tops: list[int]) -> int:
        """The nearest node above every top joint, -1 (the origin) when there is none."""
        chains = []
        for top in tops:
            chain, node = [], int(self.parent[top])
            while node >= 0:
                chain.append(node)
                node = int(self.parent[node])
            chains.append(chain)
        shared = set(chains[0]).intersection(*chains[1:])
        return next((n for n in chains[0] if n in shared), -1)

    def _name(self, node: int) -> str:
        if node < 0:
            return ROOT_NAME
        name = self.file.document.nodes[node].name
        return name if isinstance(name, str) and name.strip() else f"node{node}"

    def world(self, sampled=None) -> World:
        """World transforms of the points at rest (one frame) or at an animation's frames."""
        frames = 1 if sampled is None else len(sampled.times)
        values = {} if sampled is None else sampled.values
        local = {}
        for node in self.order:
            t, q, s = self.static[node]
            local[node] = local_transform(
                self.file,
                node,
                values.get((node, "translation"), np.broadcast_to(t, (frames, 3))),
                values.get((node, "rotation"), np.broadcast_to(q, (frames, 4))),
                values.get((node, "scale"), np.broadcast_to(s, (frames, 3))),
            )
        world = world_transforms(self.order, self.parent, local)
        origin = World(np.zeros((frames, 3)), np.tile(np.eye(3), (frames, 1, 1)), np.ones(frames))
        parts = [world.get(n, origin) if n >= 0 else origin for n in self.nodes]
        return World(
            np.stack([p.position for p in parts], axis=1),
            np.stack([p.rotation for p in parts], axis=1),
            np.stack([p.scale for p in parts], axis=1),
        )


def _unique(names: list[str]) -> list[str]:
    """``names`` with repeats made unique by ``_2``, ``_3``... after them."""
    taken, result = set(), []
    for name in names:
        candidate, suffix = name, 1
        while candidate in taken:
            suffix += 1
            candidate = f"{name}_{suffix}"
        taken.add(candidate)
        result.append(candidate)
    return result


def _read(file: GltfFile, frame_rate: float | None) -> tuple[Skeleton, dict]:
    points = _Points(file)
    animations = [
        sample_animation(file, index, frame_rate) for index in range(len(file.document.animations))
    ]
    rest = points.world()
    worlds = [points.world(sampled) for sampled in animations]
    animated = {node for sampled in animations for node, _ in sampled.values}
    layout = _layout(points, rest, worlds, animated)
    skeleton = _skeleton(file, points, rest, layout)
    names = _unique(
        [
            sampled.name if isinstance(sampled.name, str) and sampled.name else f"animation {i + 1}"
            for i, sampled in enumerate(animations)
        ]
    )
    motions = {
        name: _motion(skeleton, points, layout, rest, world, sampled.frame_rate)
        for name, world, sampled in zip(names, worlds, animations, strict=True)
    }
    return skeleton, motions


class _Layout:
    """Which points move against their parents, which are End Sites, and their bones."""

    def __init__(self, count: int):
        self.moving = np.zeros(count, dtype=bool)
        self.end = np.zeros(count, dtype=bool)
        self.bone = np.full(count, -1, dtype=np.intp)


def _layout(points: _Points, rest: World, worlds: list[World], animated: set) -> _Layout:
    count = len(points.nodes)
    parent = np.array(points.point_parent)
    layout = _Layout(count)
    size = float(np.ptp(rest.position[0], axis=0).max()) or 1.0
    has_child = np.zeros(count, dtype=bool)
    has_child[parent[parent >= 0]] = True
    for k in range(count):
        j = parent[k]
        if j < 0:
            continue
        offset = rest.position[0, k] - rest.position[0, j]
        tolerance = FIXED * size
        for world in worlds:
            turn = world.rotation[:, j] @ rest.rotation[0, j].T
            moved = np.einsum("fji,fj->fi", turn, world.position[:, k] - world.position[:, j])
            if np.abs(moved - offset).max() > tolerance:
                layout.moving[k] = True
                break
        node = points.nodes[k]
        layout.end[k] = not has_child[k] and not layout.moving[k] and node not in animated
    return layout


def _skeleton(file: GltfFile, points: _Points, rest: World, layout: _Layout) -> Skeleton:
    parent = np.array(points.point_parent)
    position, rotation = rest.position[0], rest.rotation[0]
    names, hangs, spans, dofs, axes, helper, end_site, rests = [], [], [], [], [], [], [], []
    taken = set(points.names)

    def add(name, hang, span, dof, axis, is_helper=False, rest_move=None):
        names.append(name)
        hangs.append(hang)
        spans.append(span)
        dofs.append(dof)
        axes.append(axis)
        helper.append(is_helper)
        end_site.append(False)
        rests.append(np.zeros(3) if rest_move is None else rest_move)
        return len(names) - 1

    def helper_name(base: str) -> str:
        name, suffix = base, 1
        while name in taken:
            suffix += 1
            name = f"{base}_{suffix}"
        taken.add(name)
        return name

    stack = [(0, -1)]
    while stack:
        k, hang = stack.pop()
        root, moving = parent[k] < 0, layout.moving[k]
        offset = position[k] - (position[parent[k]] if not root else 0.0)
        dof = (*MOVES, *ROTATIONS) if root or moving else ROTATIONS
        rest_move = position[k] if root else rotation[k].T @ offset if moving else None
        bone = add(points.names[k], hang, np.zeros(3), dof, rotation[k], rest_move=rest_move)
        layout.bone[k] = bone
        kids = [c for c in range(len(parent)) if parent[c] == k]
        joints = [c for c in kids if not layout.end[c]]
        if not root and len(kids) == 1 and not layout.moving[kids[0]]:
            spans[bone] = position[kids[0]] - position[k]
            end_site[bone] = bool(layout.end[kids[0]])
            stack.extend((c, bone) for c in joints)
            continue
        work = []
        for c in kids:
            span = position[c] - position[k]
            if layout.end[c]:
                end = add(helper_name(f"{points.names[k]}>end"), bone, span, (), np.eye(3), True)
                end_site[end] = True
            elif not layout.moving[c] and np.any(span != 0.0):
                name = helper_name(f"{points.names[k]}>{points.names[c]}")
                via = add(name, bone, span, (), np.eye(3), True)
                work.append((c, via))
            else:
                work.append((c, bone))
        stack.extend(reversed(work))
    count = len(names)
    direction, length = span_geometry(np.array(spans).reshape(count, 3))
    dof_mask = np.array([[a in d for a in ROTATIONS] for d in dofs], dtype=bool).reshape(count, 3)
    skin_name = file.document.skins[0].name
    return Skeleton(
        name=skin_name if isinstance(skin_name, str) and skin_name else file.path.stem,
        bone_names=tuple(names),
        parent=np.array(hangs, dtype=np.intp),
        direction=direction,
        length=length,
        axis=np.array(axes).reshape(count, 3, 3),
        dofs=tuple(dofs),
        rotation_order=np.tile(np.arange(3), (count, 1)),
        dof_mask=dof_mask,
        limits=np.tile(np.array([-np.inf, np.inf]), (count, 3, 1)),
        dof_limits=((),) * count,
        root_position=np.zeros(3),
        length_unit=METRES_PER_INCH,
        unit_declared=True,
        helper=np.array(helper, dtype=bool),
        end_site=np.array(end_site, dtype=bool),
        rest_translation=np.array(rests).reshape(count, 3),
    )


def _motion(
    skeleton: Skeleton, points: _Points, layout: _Layout, rest: World, world: World, rate: float
) -> Motion:
    """The dof values that put the skeleton's joints where ``world`` has the points."""
    frames, count = world.position.shape[0], skeleton.num_bones
    local = np.tile(np.eye(3), (frames, count, 1, 1))
    translation = np.zeros((frames, count, 3))
    turn = world.rotation @ np.swapaxes(rest.rotation, -1, -2)  # G of each point, (F, K, 3, 3)
    for k, bone in enumerate(layout.bone):
        if bone < 0:
            continue
        j = points.point_parent[k]
        frame = rest.rotation[0, k]
        above = turn[:, j] if j >= 0 else np.eye(3)
        local[:, bone] = frame.T @ np.swapaxes(above, -1, -2) @ world.rotation[:, k]
        if j < 0:
            translation[:, bone] = world.position[:, k]
        elif layout.moving[k]:
            shift = world.position[:, k] - world.position[:, j]
            translation[:, bone] = np.einsum("fji,fj->fi", above @ frame, shift)
    angles = np.unwrap(euler_xyz(local), axis=0)
    return Motion(
        np.degrees(angles),
        translation,
        np.zeros((frames, count)),
        degrees=True,
        frame_rate=rate,
        skeleton=skeleton,
    )


def euler_xyz(rotation: np.ndarray) -> np.ndarray:
    """Angles ``rx, ry, rz``, radians, shape (..., 3), of rotations ``Rz · Ry · Rx`` (..., 3, 3).

    The closed form (``ry`` from ``atan2``, accurate everywhere); within 1e-6 of gimbal lock
    (``ry`` near +-90 degrees) :func:`~kinematics.formats.bvh_write.matrix_to_euler_exact`.
    """
    cosine = np.hypot(rotation[..., 0, 0], rotation[..., 1, 0])
    angles = np.stack(
        [
            np.arctan2(rotation[..., 2, 1], rotation[..., 2, 2]),
            np.arctan2(-rotation[..., 2, 0], cosine),
            np.arctan2(rotation[..., 1, 0], rotation[..., 0, 0]),
        ],
        axis=-1,
    )
    locked = cosine < 1e-6
    if locked.any():
        angles[locked] = matrix_to_euler_exact(rotation[locked], (0, 1, 2))
    return angles
