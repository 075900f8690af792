"""A glTF 2.0 file opened and checked: its JSON (pygltflib), buffers and accessors as arrays.

A ``.glb`` file is a 12-byte header (``glTF``, version 2, total length),
a JSON chunk and an optional BIN chunk; a ``.gltf`` file is the JSON alone,
its buffers in ``data:`` URIs or in files beside it. pygltflib reads the
JSON into its data classes; everything read from them here is checked
first (indices in range, lengths that fit, finite numbers), so that a bad
file gives one :class:`~kinematics.formats.errors.FormatError` naming it
and what is wrong.
"""

from __future__ import annotations

import base64
import binascii
import json
import struct
import warnings
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pygltflib

from ..errors import FormatError, cut, shown

GLB_MAGIC = b"glTF"
JSON_CHUNK = 0x4E4F534A
BIN_CHUNK = 0x004E4942
COMPONENTS = {
    5120: np.dtype("<i1"),
    5121: np.dtype("<u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
"""Accessor component types and their numpy types."""
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
"""Accessor types and their number of components."""
NORMALISED = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
"""Divisors of normalised integer components (glTF 2.0, 3.11 "Animations")."""


class GltfFile:
    """The JSON of a glTF file with its buffers, for reading arrays out of it.

    Parameters
    ----------
    path : str or Path
        A ``.glb`` or ``.gltf`` file.

    Attributes
    ----------
    path : Path
    document : pygltflib.GLTF2
        The JSON, as pygltflib reads it.

    Raises
    ------
    FormatError
        The file is not glTF 2.0 or its container is broken (truncated,
        a chunk or buffer of the wrong length).
    OSError
        The file cannot be read.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        data = self.path.read_bytes()
        blob = None
        if data[:4] == GLB_MAGIC:
            text, blob = self._glb_chunks(data)
        else:
            try:
                text = data.decode("utf-8-sig")
            except UnicodeDecodeError as error:
                raise self.error(f"neither GLB nor UTF-8 glTF JSON ({error.reason})") from None
        self.document = self._parse(text)
        self._buffers = [self._buffer(i, blob) for i in range(len(self.document.buffers))]
        self._arrays: dict[int, np.ndarray] = {}

    def error(self, message: str) -> FormatError:
        """A :class:`FormatError` about this file."""
        return FormatError(self.path, None, message)

    def _glb_chunks(self, data: bytes) -> tuple[str, bytes | None]:
        """The JSON text and the BIN chunk (or None) of a GLB file, its lengths checked."""
        if len(data) < 20:
            raise self.error(f"truncated: a GLB file has at least 20 bytes, this one {len(data)}")
        version, length = struct.unpack_from("<II", data, 4)
        if version != 2:
            raise self.error(f"GLB version {version}: only glTF 2.0 is read")
        if length != len(data):
            what = "truncated" if length > len(data) else "wrong length"
            raise self.error(
                f"{what}: the GLB header says {length} bytes, the file has {len(data)}"
            )
        chunks, offset = [], 12
        while offset < length:
            if offset + 8 > length:
                raise self.error(f"truncated: a chunk header at byte {offset} is cut short")
            size, kind = struct.unpack_from("<II", data, offset)
            if offset + 8 + size > length:
                raise self.error(
                    f"truncated: chunk {len(chunks)} says {size} bytes, "
                    f"{length - offset - 8} remain in the file"
                )
            chunks.append((kind, data[offset + 8 : offset + 8 + size]))
            offset += 8 + size
        if not chunks or chunks[0][0] != JSON_CHUNK:
            raise self.error("the first GLB chunk is not JSON")
        try:
            text = chunks[0][1].decode("utf-8")
        except UnicodeDecodeError as error:
            raise self.error(f"the JSON chunk is not UTF-8 ({error.reason})") from None
        blob = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == BIN_CHUNK else None
        return text, blob

    def _parse(self, text: str) -> pygltflib.GLTF2:
        try:
            raw = json.loads(text)
        except json.JSONDecodeError as error:
            raise FormatError(self.path, error.lineno, f"not glTF JSON: {error.msg}") from None
        if not isinstance(raw, dict) or not isinstance(raw.get("asset"), dict):
            raise self.error("not a glTF file: its JSON has no 'asset'")
        version = str(raw["asset"].get("version", ""))
        if not version.startswith("2."):
            raise self.error(f"glTF version {shown(version)}: only glTF 2.0 is read")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return pygltflib.GLTF2.from_json(text, infer_missing=True)
        except Exception as error:  # the data classes' decoder raises many kinds
            raise self.error(f"not a glTF file: {type(error).__name__}: {error}") from None

    def _buffer(self, index: int, blob: bytes | None) -> bytes:
        """The bytes of buffer ``index``, exactly its ``byteLength`` long."""
        buffer = self.document.buffers[index]
        length = self.count(buffer.byteLength, f"buffer {index} byteLength")
        uri = buffer.uri
        if uri is None:
            if index != 0 or blob is None:
                raise self.error(f"buffer {index} has no uri and the file no BIN chunk")
            data, where = blob, "the BIN chunk"
        elif not isinstance(uri, str):
            raise self.error(f"buffer {index} has a uri that is not text")
        elif uri.startswith("data:"):
            head, _, encoded = uri.partition(",")
            if not head.endswith(";base64"):
                raise self.error(f"buffer {index}: only base64 data URIs are read")
            try:
                data = base64.b64decode(encoded, validate=True)
            except (binascii.Error, ValueError) as error:
                raise self.error(f"buffer {index}: bad base64 data ({error})") from None
            where = "its data URI"
        else:
            source = self.path.parent / unquote(uri)
            try:
                data = source.read_bytes()
            except OSError as error:
                raise self.error(
                    f"buffer {index}: cannot read {source.name} ({error.strerror})"
                ) from None
            where = source.name
        if len(data) < length:
            raise self.error(
                f"buffer {index} says {length} bytes but {where} holds {len(data)} (truncated?)"
            )
        return data[:length]

    def count(self, value, what: str, least: int = 0) -> int:
        """``value`` checked to be an integer of at least ``least``."""
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise self.error(f"{what} must be an integer >= {least}; got {cut(repr(value))}")
        return value

    def index(self, value, items: list, what: str) -> int:
        """``value`` checked to index one of ``items`` (``what`` names the reference)."""
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < len(items):
            raise self.error(f"{what} is {cut(repr(value))}: there are {len(items)}")
        return value

    def vector(self, value, width: int, what: str, default) -> np.ndarray:
        """A node's ``translation``, ``rotation``, ``scale`` or ``matrix``: finite numbers."""
        if value is None:
            return np.array(default, dtype=np.float64)
        if not isinstance(value, (list, tuple)) or len(value) != width:
            raise self.error(f"{what} must be {width} numbers")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise self.error(f"{what} must be {width} numbers")
        array = np.array(value, dtype=np.float64)
        if not np.isfinite(array).all():
            raise self.error(f"{what} holds a value that is not finite")
        return array

    def accessor(self, index, what: str) -> np.ndarray:
        """The elements of accessor ``index``, shape (count, width), float64, checked finite.

        Normalised integers are turned into [-1, 1] or [0, 1] as glTF says;
        sparse accessors have their substitutions applied.
        """
        index = self.index(index, self.document.accessors, f"{what}: accessor")
        if index not in self._arrays:
            self._arrays[index] = self._read_accessor(index)
        return self._arrays[index]

    def _read_accessor(self, index: int) -> np.ndarray:
        accessor = self.document.accessors[index]
        name = f"accessor {index}"
        if accessor.componentType not in COMPONENTS:
            raise self.error(f"{name} has component type {shown(repr(accessor.componentType))}")
        if accessor.type not in WIDTHS:
            raise self.error(f"{name} has type {shown(repr(accessor.type))}")
        dtype, width = COMPONENTS[accessor.componentType], WIDTHS[accessor.type]
        count = self.count(accessor.count, f"{name} count", 1)
        if accessor.bufferView is None:
            values = np.zeros((count, width), dtype=dtype)
        else:
            offset = self.count(accessor.byteOffset or 0, f"{name} byteOffset")
            values = self._view_elements(accessor.bufferView, offset, count, dtype, width, name)
        if accessor.sparse is not None:
            values = self._sparse(accessor.sparse, values.copy(), dtype, width, name)
        array = values.astype(np.float64)
        if accessor.normalized and accessor.componentType in NORMALISED:
            array = np.maximum(array / NORMALISED[accessor.componentType], -1.0)
        if not np.isfinite(array).all():
            bad = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
            raise self.error(f"{name} holds a value that is not finite (element {bad})")
        return array

    def _view_elements(self, view_index, offset: int, count: int, dtype, width: int, name: str):
        """``count`` elements of ``width`` components from a buffer view, checked to fit."""
        views = self.document.bufferViews
        view_index = self.index(view_index, views, f"{name}: bufferView")
        view = views[view_index]
        buffer = self._buffers[self.index(view.buffer, self._buffers, f"bufferView {view_index}")]
        start = self.count(view.byteOffset or 0, f"bufferView {view_index} byteOffset")
        length = self.count(view.byteLength, f"bufferView {view_index} byteLength", 1)
        if start + length > len(buffer):
            raise self.error(
                f"bufferView {view_index} runs past the end of buffer {view.buffer} "
                f"(bytes {start}-{start + length} of {len(buffer)})"
            )
        size = dtype.itemsize * width
        stride = size if view.byteStride is None else self.count(view.byteStride, "byteStride", 4)
        if offset % dtype.itemsize or stride % dtype.itemsize:
            raise self.error(f"{name} is not aligned to its component size")
        needed = offset + stride * (count - 1) + size
        if needed > length:
            raise self.error(
                f"{name} runs past the end of bufferView {view_index} "
                f"({count} elements need {needed} bytes, it has {length})"
            )
        raw = np.frombuffer(buffer, dtype=np.uint8, count=length, offset=start)
        rows = np.lib.stride_tricks.as_strided(
            raw[offset:], shape=(count, size), strides=(stride, 1), writeable=False
        )
        return np.ascontiguousarray(rows).view(dtype).reshape(count, width)

    def _sparse(self, sparse, values: np.ndarray, dtype, width: int, name: str) -> np.ndarray:
        count = self.count(sparse.count, f"{name} sparse count", 1)
        indices_info, values_info = sparse.indices, sparse.values
        if indices_info is None or values_info is None:
            raise self.error(f"{name}: a sparse accessor needs indices and values")
        kind = COMPONENTS.get(indices_info.componentType)
        if kind is None or kind.kind != "u":
            raise self.error(f"{name}: sparse indices must be unsigned integers")
        where = self._view_elements(
            indices_info.bufferView,
            self.count(indices_info.byteOffset or 0, f"{name} sparse byteOffset"),
            count,
            kind,
            1,
            f"{name} sparse indices",
        )[:, 0].astype(np.int64)
        if where.size and (where.max() >= len(values) or np.any(np.diff(where) <= 0)):
            raise self.error(f"{name}: sparse indices must increase and stay below {len(values)}")
        values[where] = self._view_elements(
            values_info.bufferView,
            self.count(values_info.byteOffset or 0, f"{name} sparse byteOffset"),
            count,
            dtype,
            width,
            f"{name} sparse values",
        )
        return values
