"""Writing a skeleton and its motions as glTF 2.0: ``.glb`` (binary) or ``.gltf`` (JSON).

One node per joint (:attr:`Skeleton.joint_names`: every joint, named as the
source names it, and each End Site as ``<joint>_end``), the root's node at
the top; a skin of them whose inverse bind matrices are the rest pose; one
animation per motion, sampled at the motion's frame times (frame k at
k / rate seconds, ``LINEAR``), with a rotation channel for every joint that
turns and a translation channel for the root (and any joint that moves
against its parent), the exact rate in the animation's ``extras``
(``frame_rate``). A node's rest orientation is its bone's frame ``C`` (the
ASF ``axis``; none for BVH joints), so its rotation is ``C_p^-1 C_b M_b``.

glTF wants metres with y up. Points are scaled by the metres per file
unit (:func:`metres_per_file_unit`) and turned from the file's up axis
(:func:`kinematics.up_axis`) to y (:func:`kinematics.core.joints.up_turn`).
With ``mesh=True`` a capsule per bone (:mod:`kinematics.formats.gltf.mesh`)
is skinned to the joints, for tools that show only meshes.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pygltflib

from ...core.fk import forward_kinematics
from ...core.joints import joint_positions, up_axis, up_turn
from ...core.motion import Motion, Posture
from ...core.rotations import matrices_to_quaternions
from ...core.skeleton import TRANSLATION_DOFS, Skeleton
from ..atomic import atomic_write, check_writable
from . import GLB_SUFFIX, GLTF_SUFFIX
from .animation import RATE_EXTRA
from .mesh import BONE_COLOR, bone_radii, capsules

HUMAN_HEIGHT = 1.7
"""Metres: the height a figure of undeclared unit is brought nearest to."""
GUESSED_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}
"""Metres per unit of the units a file without a declared unit (BVH) may be in."""
CHANGED = 1e-9
"""A node's rotation (radians) or translation (of the figure's size) that changes by more than
this over a motion gets a channel."""
FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5121, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


class Conversion(NamedTuple):
    """How a file's points became glTF's.

    Attributes
    ----------
    metres_per_unit : float
        The scale applied.
    up : {"y", "z"}
        The file's vertical axis, turned to y.
    """

    metres_per_unit: float
    up: str


def standing_posture(skeleton: Skeleton, motion: Motion | None = None) -> Posture:
    """The posture a figure's size and up axis are judged from.

    The rest posture; the first frame of ``motion`` when bones other than the
    root have translation dofs (BVH joints with position channels, whose
    ``OFFSET`` may all be 0 and the rest pose a point), as the viewer does.
    """
    moves = any(d in TRANSLATION_DOFS for dofs in skeleton.dofs[1:] for d in dofs)
    if moves and motion is not None and motion.num_frames:
        return motion.posture(0)
    return Posture.rest(skeleton)


def metres_per_file_unit(skeleton: Skeleton, posture: Posture, up: str) -> float:
    """Metres per file length unit: the file's declared unit, else a guess from the height.

    Parameters
    ----------
    skeleton : Skeleton
    posture : Posture
        A standing posture (:func:`standing_posture`).
    up : {"y", "z"}

    Returns
    -------
    scale : float
        ``skeleton.metres_per_unit`` when the file declares its unit (an ASF's
        ``:units length L``: 0.0254 / L, so a CMU subject, ``L = 0.45``,
        stands 1.5-1.9 m tall; a glTF file's 1). Otherwise (BVH files say
        nothing) the unit of :data:`GUESSED_UNITS` (metres, centimetres,
        millimetres, inches) that brings the height of the joints along
        ``up`` nearest to :data:`HUMAN_HEIGHT` (by ratio); 1 for a figure
        without height.
    """
    declared = skeleton.metres_per_unit
    if declared is not None:
        return declared
    points = joint_positions(skeleton, posture)
    height = float(np.ptp(points[:, "xyz".index(up)])) if len(points) else 0.0
    if not (height > 0.0 and math.isfinite(height)):
        return 1.0
    return min(GUESSED_UNITS.values(), key=lambda unit: abs(math.log(height * unit / HUMAN_HEIGHT)))


def write_gltf(
    path: str | Path,
    skeleton: Skeleton,
    motions: Motion | Mapping[str, Motion] | list[Motion] = (),
    *,
    metres_per_unit: float | None = None,
    up: str | None = None,
    mesh: bool = False,
) -> Conversion:
    """Write a skeleton and its motions as a glTF 2.0 file, atomically.

    Parameters
    ----------
    path : str or Path
        Ending in ``.glb`` (binary) or ``.gltf`` (JSON with the data in a
        ``data:`` URI); replaced only once the whole new content is on disk.
    skeleton : Skeleton
        From any reader.
    motions : Motion, dict of str to Motion, or list of Motion
        One animation each: a dict names them; a single motion is named after
        the file, a list's ``motion 1``, ``motion 2``... None: the skeleton alone.
    metres_per_unit : float, optional
        Metres per file length unit; by default :func:`metres_per_file_unit`.
    up : {"y", "z"}, optional
        The file's vertical axis; by default found (:func:`kinematics.up_axis`).
    mesh : bool
        Also write a capsule round every bone, skinned to the joints.

    Returns
    -------
    conversion : Conversion
        The scale and up axis used.

    Raises
    ------
    ValueError
        Another extension, a motion not of this skeleton or with values that
        are not finite, a scale that is not a positive number.
    OSError
        The file cannot be written.
    """
    path = Path(path)
    if path.suffix.lower() not in (GLB_SUFFIX, GLTF_SUFFIX):
        raise ValueError(f"{path}: a glTF file ends in {GLB_SUFFIX} or {GLTF_SUFFIX}")
    check_writable(path)
    named = _named(motions, path.stem)
    posture = standing_posture(skeleton, next(iter(named.values()), None))
    up = up_axis(skeleton, posture) if up is None else up
    turn = up_turn(up)
    if metres_per_unit is None:
        scale = metres_per_file_unit(skeleton, posture, up)
    else:
        scale = float(metres_per_unit)
    if not (0.0 < scale < math.inf):
        raise ValueError(f"metres_per_unit must be a positive number; got {metres_per_unit!r}")
    nodes = _Nodes(skeleton, turn, scale)
    rest_position, rest_rotation = nodes.world(forward_kinematics(skeleton, Posture.rest(skeleton)))
    rest = nodes.local(rest_position, rest_rotation)
    size = max(float(np.ptp(rest_position[0], axis=0).max()), 1.0)
    data = _Data()
    document = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0", generator="kinematics"),
        scene=0,
        scenes=[pygltflib.Scene(name=skeleton.name or path.stem, nodes=[0])],
        nodes=nodes.gltf_nodes(rest),
    )
    document.skins = [
        pygltflib.Skin(
            name=skeleton.name or path.stem,
            joints=list(range(nodes.count)),
            skeleton=0,
            inverseBindMatrices=data.add(
                _inverse_binds(rest_position[0], rest_rotation[0]), "MAT4"
            ),
        )
    ]
    for name, motion in named.items():
        document.animations.append(_animation(name, skeleton, motion, nodes, rest, size, data))
    if mesh:
        _add_mesh(document, data, skeleton, nodes, rest_position[0], scale)
    data.finish(document)
    if path.suffix.lower() == GLB_SUFFIX:
        document.set_binary_blob(data.blob())
        content = b"".join(document.save_to_bytes())
    else:
        encoded = base64.b64encode(data.blob()).decode("ascii")
        document.buffers[0].uri = "data:application/octet-stream;base64," + encoded
        content = document.gltf_to_json(separators=(",", ":"), indent=None).encode("utf-8")
    with atomic_write(path, binary=True) as stream:
        stream.write(content)
    return Conversion(scale, up)


def _named(motions, stem: str) -> dict[str, Motion]:
    if isinstance(motions, Motion):
        return {stem: motions}
    if isinstance(motions, Mapping):
        return {str(name): motion for name, motion in motions.items()}
    return {f"motion {i + 1}": motion for i, motion in enumerate(motions or ())}


class _Local(NamedTuple):
    """Local transforms of the nodes: ``translation`` (F, N, 3), ``rotation`` (F, N, 3, 3)."""

    translation: np.ndarray
    rotation: np.ndarray


class _Nodes:
    """The joints of a skeleton as glTF nodes: parents, and their transforms from a pose."""

    def __init__(self, skeleton: Skeleton, turn: np.ndarray, scale: float):
        self.skeleton, self.turn, self.scale = skeleton, turn, scale
        points = skeleton.joint_points
        self.names = skeleton.joint_names
        self.count = len(points)
        self.bone, self.at_end = points[:, 0], points[:, 1] == 1
        start_node = {int(b): n for n, (b, at) in enumerate(points) if at == 0}
        self.owner = np.array(
            [self._owner(int(b), bool(e)) for b, e in zip(self.bone, self.at_end, strict=True)]
        )
        parent = []
        for n in range(self.count):
            if self.at_end[n]:
                parent.append(start_node[int(self.owner[n])])
            else:
                above = skeleton.visible_parent(int(self.bone[n]))
                parent.append(start_node[above] if above >= 0 else -1)
        self.parent = np.array(parent, dtype=np.intp)
        if np.count_nonzero(self.parent < 0) != 1 or self.parent[0] >= 0:
            raise ValueError("the skeleton's joints must hang from one root")

    def _owner(self, bone: int, at_end: bool) -> int:
        """The joint whose node turns with ``bone``: itself, or the joint above its helpers."""
        while at_end and self.skeleton.helper[bone] and self.skeleton.parent[bone] >= 0:
            bone = int(self.skeleton.parent[bone])
        return bone

    def world(self, pose) -> tuple[np.ndarray, np.ndarray]:
        """Node positions (F, N, 3), metres, and orientations (F, N, 3, 3), glTF's axes."""
        start, end, rotation = (np.asarray(a) for a in (pose.start, pose.end, pose.rotation))
        if start.ndim == 2:
            start, end, rotation = start[None], end[None], rotation[None]
        points = np.where(self.at_end[None, :, None], end[:, self.bone], start[:, self.bone])
        position = self.scale * points @ self.turn.T
        frames = self.turn @ rotation[:, self.owner] @ self.skeleton.axis[self.owner]
        return position, frames

    def local(self, position: np.ndarray, rotation: np.ndarray) -> _Local:
        """Each node's transform in its parent's frame."""
        frames = position.shape[0]
        above = np.where(self.parent < 0, self.count, self.parent)
        parent_position = np.concatenate([position, np.zeros((frames, 1, 3))], axis=1)[:, above]
        identity = np.broadcast_to(np.eye(3), (frames, 1, 3, 3))
        parent_rotation = np.concatenate([rotation, identity], axis=1)[:, above]
        inverse = np.swapaxes(parent_rotation, -1, -2)
        translation = np.einsum("fnij,fnj->fni", inverse, position - parent_position)
        return _Local(translation, inverse @ rotation)

    def gltf_nodes(self, rest: _Local) -> list:
        nodes = []
        quaternion = _quaternions(rest.rotation)[0]
        for n in range(self.count):
            node = pygltflib.Node(name=self.names[n])
            node.children = [int(c) for c in np.flatnonzero(self.parent == n)]
            if np.any(rest.translation[0, n] != 0.0):
                node.translation = [float(v) for v in rest.translation[0, n]]
            if not np.allclose(rest.rotation[0, n], np.eye(3), rtol=0, atol=1e-15):
                node.rotation = [float(v) for v in quaternion[n]]
            nodes.append(node)
        return nodes


def _quaternions(rotation: np.ndarray) -> np.ndarray:
    """glTF quaternions ``x, y, z, w`` of rotations (F, N, 3, 3), signs kept from frame to frame."""
    quaternion = np.roll(matrices_to_quaternions(rotation), -1, axis=-1)
    if len(quaternion) > 1:
        flips = np.sum(quaternion[1:] * quaternion[:-1], axis=-1) < 0.0
        sign = np.cumprod(np.where(flips, -1.0, 1.0), axis=0)
        quaternion[1:] *= sign[..., None]
    return quaternion


def _inverse_binds(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Inverse bind matrices (N, 16), column-major: the inverse of each joint's rest world."""
    count = len(position)
    inverse = np.zeros((count, 4, 4))
    inverse[:, :3, :3] = np.swapaxes(rotation, -1, -2)
    inverse[:, :3, 3] = -np.einsum("nji,nj->ni", rotation, position)
    inverse[:, 3, 3] = 1.0
    return np.swapaxes(inverse, -1, -2).reshape(count, 16)


def _animation(name, skeleton, motion, nodes: _Nodes, rest: _Local, size: float, data):
    """The animation of ``motion``: its sampled channels, the exact rate in its extras."""
    if not motion.num_frames:
        raise ValueError(f"motion {name!r} has no frames")
    position, rotation = nodes.world(forward_kinematics(skeleton, motion))
    bad = ~(np.isfinite(position).all(axis=(1, 2)) & np.isfinite(rotation).all(axis=(1, 2, 3)))
    if bad.any():
        frame = int(np.flatnonzero(bad)[0])
        raise ValueError(f"motion {name!r}: frame {frame} poses the skeleton at infinity or nan")
    local = nodes.local(position, rotation)
    times = np.arange(motion.num_frames, dtype=np.float64) / motion.frame_rate
    animation = pygltflib.Animation(name=name, extras={RATE_EXTRA: float(motion.frame_rate)})
    inputs = data.add(times[:, None], "SCALAR", bounds=True)
    turned = np.abs(local.rotation - rest.rotation).max(axis=(0, 2, 3)) > CHANGED
    moved = np.abs(local.translation - rest.translation).max(axis=(0, 2)) > CHANGED * size
    turned[0] = moved[0] = True
    quaternion = _quaternions(local.rotation)
    for node in range(nodes.count):
        for path, changes, values, kind in (
            ("translation", moved, local.translation, "VEC3"),
            ("rotation", turned, quaternion, "VEC4"),
        ):
            if changes[node]:
                animation.samplers.append(
                    pygltflib.AnimationSampler(
                        input=inputs, output=data.add(values[:, node], kind), interpolation="LINEAR"
                    )
                )
                animation.channels.append(
                    pygltflib.AnimationChannel(
                        sampler=len(animation.samplers) - 1,
                        target=pygltflib.AnimationChannelTarget(node=node, path=path),
                    )
                )
    return animation


def _add_mesh(document, data, skeleton: Skeleton, nodes: _Nodes, rest: np.ndarray, scale: float):
    """The capsules, skinned: a mesh, its material, and a node at the top with the skin."""
    pose = forward_kinematics(skeleton, Posture.rest(skeleton))
    start = scale * pose.start @ nodes.turn.T
    end = scale * pose.end @ nodes.turn.T
    joint_of = {int(b): n for n, (b, at) in enumerate(skeleton.joint_points) if at == 0}
    owner = [nodes._owner(b, True) for b in range(skeleton.num_bones)]
    follows = np.array([joint_of[o] for o in owner])
    shape = capsules(start, end, bone_radii(skeleton.length, scale), follows)
    if not len(shape.position):
        return
    joints = np.zeros((len(shape.position), 4), dtype=np.uint8 if nodes.count < 256 else np.uint16)
    joints[:, 0] = shape.joint
    weights = np.zeros((len(shape.position), 4), dtype=np.float32)
    weights[:, 0] = 1.0
    index_type = np.uint16 if len(shape.position) < 65535 else np.uint32
    attributes = pygltflib.Attributes(
        POSITION=data.add(shape.position, "VEC3", bounds=True, target=ARRAY_BUFFER),
        NORMAL=data.add(shape.normal, "VEC3", target=ARRAY_BUFFER),
        JOINTS_0=data.add(joints, "VEC4", target=ARRAY_BUFFER),
        WEIGHTS_0=data.add(weights, "VEC4", target=ARRAY_BUFFER),
    )
    indices = data.add(
        shape.triangles.reshape(-1, 1).astype(index_type), "SCALAR", target=ELEMENT_ARRAY_BUFFER
    )
    document.materials = [
        pygltflib.Material(
            name="bone",
            pbrMetallicRoughness=pygltflib.PbrMetallicRoughness(
                baseColorFactor=[*map(float, BONE_COLOR), 1.0],
                metallicFactor=0.0,
                roughnessFactor=0.6,
            ),
        )
    ]
    primitive = pygltflib.Primitive(attributes=attributes, indices=indices, material=0, mode=4)
    document.meshes = [
        pygltflib.Mesh(name=f"{skeleton.name or 'skeleton'} capsules", primitives=[primitive])
    ]
    document.nodes.append(pygltflib.Node(name=document.meshes[0].name, mesh=0, skin=0))
    document.scenes[0].nodes.append(len(document.nodes) - 1)


class _Data:
    """The binary buffer being built: one buffer view and accessor per array, 4-byte aligned."""

    COMPONENT = {
        np.dtype(np.float32): FLOAT,
        np.dtype(np.uint8): UNSIGNED_BYTE,
        np.dtype(np.uint16): UNSIGNED_SHORT,
        np.dtype(np.uint32): UNSIGNED_INT,
    }

    def __init__(self):
        self.parts: list[bytes] = []
        self.views: list = []
        self.accessors: list = []
        self.length = 0

    def add(self, values: np.ndarray, kind: str, bounds: bool = False, target=None) -> int:
        """Store ``values`` (rows of one element; floats go as float32); its accessor's index."""
        values = np.asarray(values)
        if values.dtype.kind == "f":
            values = values.astype(np.float32)
        values = np.ascontiguousarray(values.reshape(len(values), -1))
        raw = values.tobytes()
        self.views.append(
            pygltflib.BufferView(
                buffer=0, byteOffset=self.length, byteLength=len(raw), target=target
            )
        )
        padding = -len(raw) % 4
        self.parts += [raw, b"\0" * padding]
        self.length += len(raw) + padding
        accessor = pygltflib.Accessor(
            bufferView=len(self.views) - 1,
            componentType=self.COMPONENT[values.dtype],
            count=len(values),
            type=kind,
        )
        if bounds:
            accessor.min = [float(v) for v in values.min(axis=0)]
            accessor.max = [float(v) for v in values.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def blob(self) -> bytes:
        return b"".join(self.parts)

    def finish(self, document) -> None:
        document.bufferViews, document.accessors = self.views, self.accessors
        document.buffers = [pygltflib.Buffer(byteLength=self.length)]
