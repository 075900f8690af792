"""Broken glTF files: one line naming the file and what is wrong, exit status 2, no traceback."""

from __future__ import annotations

import json
import struct
import subprocess
import sys

import numpy as np
import pytest

import kinematics as k
from kinematics.cli.main import main


@pytest.fixture(scope="module")
def good(tmp_path_factory, assets):
    """A GLB file of the walk: its JSON (a dict) and its BIN chunk."""
    skeleton = k.read_asf(assets / "skeleton.asf")
    motion = k.read_amc(assets / "walk.amc", skeleton)
    path = tmp_path_factory.mktemp("good") / "walk.glb"
    k.write_gltf(path, skeleton, {"walk": motion}, mesh=True)
    data = path.read_bytes()
    size = struct.unpack_from("<I", data, 12)[0]
    document = json.loads(data[20 : 20 + size])
    binary = data[20 + size + 8 :]
    return data, document, binary


def glb(document: dict, binary: bytes) -> bytes:
    """A GLB file of ``document`` and ``binary`` (both chunks padded to 4 bytes)."""
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    length = 12 + 8 + len(text) + 8 + len(binary)
    return (
        struct.pack("<4sII", b"glTF", 2, length)
        + struct.pack("<II", len(text), 0x4E4F534A)
        + text
        + struct.pack("<II", len(binary), 0x004E4942)
        + binary
    )


def edited(good, change) -> bytes:
    _, document, binary = good
    document = json.loads(json.dumps(document))
    binary = change(document, bytearray(binary))
    return glb(document, bytes(binary if binary is not None else good[2]))


def first_rotation_output(document) -> dict:
    sampler = document["animations"][0]["samplers"][1]
    return document["accessors"][sampler["output"]]


def set_nan(document, binary):
    accessor = first_rotation_output(document)
    offset = document["bufferViews"][accessor["bufferView"]]["byteOffset"] + 16 * 3
    binary[offset : offset + 4] = np.float32(np.nan).tobytes()
    return binary


def cycle(document, binary):
    """The root (node 0) becomes a child of a joint below it: every node has one parent."""
    document["nodes"][5]["children"] = [*document["nodes"][5].get("children", []), 0]


def two_parents(document, binary):
    document["nodes"][1]["children"] = [*document["nodes"][1].get("children", []), 3]


CASES = {
    "truncated": (lambda g: g[0][: len(g[0]) - 100], "truncated: the GLB header says"),
    "cut header": (lambda g: g[0][:14], "truncated: a GLB file has at least 20 bytes"),
    "chunk too long": (
        lambda g: g[0][:12] + struct.pack("<I", 10**6) + g[0][16:],
        "truncated: chunk 0 says 1000000 bytes",
    ),
    "buffer too short": (
        lambda g: edited(g, lambda d, b: b[: len(b) // 2]),
        "buffer 0 says",
    ),
    "view past the buffer": (
        lambda g: edited(g, lambda d, b: d["bufferViews"][3].update(byteOffset=10**7)),
        "bufferView 3 runs past the end of buffer 0",
    ),
    "accessor past its view": (
        lambda g: edited(g, lambda d, b: first_rotation_output(d).update(count=10**6)),
        "runs past the end of bufferView",
    ),
    "accessor that is not there": (
        lambda g: edited(g, lambda d, b: d["animations"][0]["samplers"][0].update(output=999)),
        "animation 0 channel 0 output: accessor is 999",
    ),
    "no skin": (lambda g: edited(g, lambda d, b: d.pop("skins") and None), "has no skin"),
    "nan in an accessor": (lambda g: edited(g, set_nan), "holds a value that is not finite"),
    "nan in a node": (
        lambda g: edited(g, lambda d, b: d["nodes"][2].update(translation=[0, float("nan"), 0])),
        "the translation of node 2",
    ),
    "a cycle": (lambda g: edited(g, cycle), "the node tree has a cycle through node 0 ('root')"),
    "two parents": (lambda g: edited(g, two_parents), "is a child of both node"),
    "not json": (lambda g: b'{"asset": {"version": "2.0"}, "nodes": [}', "not glTF JSON"),
    "glTF 1": (lambda g: b'{"asset": {"version": "1.0"}}', "only glTF 2.0 is read"),
    "empty": (lambda g: b"", "not glTF JSON"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_broken_file_gets_one_line_naming_it(tmp_path, good, case, capsys):
    make, message = CASES[case]
    path = tmp_path / ("bad.gltf" if case in ("not json", "glTF 1", "empty") else "bad.glb")
    path.write_bytes(make(good))
    with pytest.raises(k.FormatError) as error:
        k.read_gltf(path)
    text = str(error.value)
    assert text.startswith(f"{path}") and message in text, text
    assert "\n" not in text
    assert main(["info", str(path)]) == 2
    printed = capsys.readouterr()
    assert printed.err.strip() == text and printed.out == ""


def test_the_command_line_prints_no_traceback(tmp_path, good):
    path = tmp_path / "cut.glb"
    path.write_bytes(good[0][:-7])
    done = subprocess.run(
        [sys.executable, "-m", "kinematics", "fk", str(path), "-o", str(tmp_path / "x.npz")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert str(path) in done.stderr and not (tmp_path / "x.npz").exists()
