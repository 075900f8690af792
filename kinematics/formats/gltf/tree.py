"""The node tree of a glTF file: parents checked (no cycle, one parent each), transforms of nodes.

A node's local transform is its ``translation``, ``rotation`` (a unit
quaternion ``x, y, z, w``) and ``scale``, or a ``matrix`` (column-major)
taken apart into them; its world transform is its parent's times its own.
The skeleton's joints may be scaled (an armature node scaled by 0.01 is
common) but alike in x, y and z, so that world transforms stay a turn, a
uniform scale and a shift.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...core.rotations import matrices_to_quaternions, quaternions_to_matrices
from .container import GltfFile

UNIFORM = 1e-4
"""How far apart (relative) a node's x, y and z scale may be and count as alike (float32
exports differ by some 1e-6)."""


class Local(NamedTuple):
    """Nodes' local transforms, for F frames.

    Attributes
    ----------
    translation : ndarray, shape (F, 3)
    rotation : ndarray, shape (F, 3, 3)
    scale : ndarray, shape (F,)
        Uniform scale factor.
    """

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray


class World(NamedTuple):
    """World transforms of nodes, for F frames: ``x_world = position + scale · rotation · x``.

    Attributes
    ----------
    position : ndarray, shape (F, 3)
    rotation : ndarray, shape (F, 3, 3)
    scale : ndarray, shape (F,)
    """

    position: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray


def node_name(file: GltfFile, node: int) -> str:
    """A node's name for a message: ``node 3 ('Hips')``."""
    name = file.document.nodes[node].name
    return f"node {node} ({name!r})" if isinstance(name, str) and name else f"node {node}"


def node_parents(file: GltfFile) -> np.ndarray:
    """Each node's parent, shape (N,), -1 for roots.

    Raises
    ------
    FormatError
        A child index out of range, a node that is the child of two nodes,
        or a cycle (a node below itself).
    """
    nodes = file.document.nodes
    parent = np.full(len(nodes), -1, dtype=np.intp)
    for index, node in enumerate(nodes):
        children = node.children or []
        if not isinstance(children, list):
            raise file.error(f"the children of {node_name(file, index)} are not a list")
        for child in children:
            child = file.index(child, nodes, f"a child of {node_name(file, index)}")
            if parent[child] >= 0 or child == index:
                if child == index:
                    raise file.error(f"the node tree has a cycle: {node_name(file, index)}")
                raise file.error(
                    f"{node_name(file, child)} is a child of both node {parent[child]} "
                    f"and node {index}"
                )
            parent[child] = index
    depth = np.zeros(len(nodes), dtype=np.intp)
    for start in range(len(nodes)):
        seen, on_path, node = [], set(), start
        while node >= 0 and depth[node] == 0:
            if node in on_path:
                cycle = seen[seen.index(node) :]
                names = ", ".join(node_name(file, n) for n in cycle[:4])
                raise file.error(f"the node tree has a cycle through {names}")
            seen.append(node)
            on_path.add(node)
            node = parent[node]
        base = 0 if node < 0 else depth[node]
        for step, visited in enumerate(reversed(seen), start=1):
            depth[visited] = base + step
    return parent


def static_local(file: GltfFile, node: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A node's own ``translation`` (3,), ``rotation`` (4, ``x y z w``) and ``scale`` (3,).

    Raises
    ------
    FormatError
        Values that are not finite numbers, a zero quaternion, a matrix that
        mirrors or shears.
    """
    item = file.document.nodes[node]
    what = node_name(file, node)
    if item.matrix is not None:
        matrix = file.vector(item.matrix, 16, f"the matrix of {what}", None).reshape(4, 4).T
        scale = np.linalg.norm(matrix[:3, :3], axis=0)
        if np.any(scale <= 0.0):
            raise file.error(f"the matrix of {what} flattens it (a zero scale)")
        rotation = matrix[:3, :3] / scale
        if np.linalg.det(rotation) < 0.0 or not np.allclose(
            rotation.T @ rotation, np.eye(3), 0, 1e-5
        ):
            raise file.error(f"the matrix of {what} mirrors or shears")
        quaternion = matrices_to_quaternions(rotation)
        return matrix[:3, 3].copy(), np.roll(quaternion, -1), scale
    translation = file.vector(item.translation, 3, f"the translation of {what}", (0, 0, 0))
    rotation = file.vector(item.rotation, 4, f"the rotation of {what}", (0, 0, 0, 1))
    scale = file.vector(item.scale, 3, f"the scale of {what}", (1, 1, 1))
    if np.linalg.norm(rotation) < 1e-6:
        raise file.error(f"the rotation of {what} is a zero quaternion")
    return translation, rotation, scale


def local_transform(
    file: GltfFile, node: int, translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray
) -> Local:
    """A node's local transform from its values at F frames, the scale checked to be uniform.

    Parameters
    ----------
    file : GltfFile
    node : int
    translation : ndarray, shape (F, 3)
    rotation : ndarray, shape (F, 4)
        Quaternions ``x, y, z, w``.
    scale : ndarray, shape (F, 3)
    """
    largest = np.abs(scale).max(axis=1)
    if np.any(np.ptp(scale, axis=1) > UNIFORM * largest) or np.any(scale[:, 0] <= 0.0):
        which = scale[int(np.argmax(np.ptp(scale, axis=1) / np.maximum(largest, 1e-300)))]
        raise file.error(
            f"{node_name(file, node)} is scaled by {tuple(float(v) for v in which)}: the nodes of "
            "a skeleton must scale alike in x, y and z, by a positive factor"
        )
    matrices = quaternions_to_matrices(np.roll(rotation, 1, axis=-1))
    return Local(translation, matrices, scale[:, 0].copy())


def world_transforms(order: list[int], parent: np.ndarray, local: dict[int, Local]) -> dict:
    """World transforms of the nodes in ``order`` (every node after its parent).

    Parameters
    ----------
    order : list of int
        Node indices, parents first; each node's parent is in it or the node is a root.
    parent : ndarray of int, shape (N,)
    local : dict of int to Local
        The local transforms of the nodes in ``order``, all for F frames.

    Returns
    -------
    world : dict of int to World
    """
    world: dict[int, World] = {}
    for node in order:
        own = local[node]
        above = world.get(int(parent[node]))
        if above is None:
            world[node] = World(own.translation, own.rotation, own.scale)
            continue
        moved = np.einsum("fij,fj->fi", above.rotation, own.translation)
        world[node] = World(
            above.position + above.scale[:, None] * moved,
            above.rotation @ own.rotation,
            above.scale * own.scale,
        )
    return world
