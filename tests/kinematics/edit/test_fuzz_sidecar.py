"""Mutation and property-based fuzzing of the sidecar reader (``*.edits.json``).

Each mutated sidecar either reads or raises :class:`FormatError` naming the file
(and a line within it, when there is one) with a short message; never another
exception, never a hang. What reads writes back and reads again equal. Seeded;
longer run: ``make fuzz``, or set ``KINEMATICS_FUZZ_EXAMPLES`` (default 60).
"""

from __future__ import annotations

import json
import os
import random

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinematics import FormatError, read_amc, read_asf
from kinematics.edit.edits import Edits
from kinematics.edit.feet import Lock
from kinematics.edit.sidecar import read_sidecar, write_sidecar
from kinematics.edit.warp import DisplacementKeys, Key

EXAMPLES = int(os.environ.get("KINEMATICS_FUZZ_EXAMPLES", "60"))
MAX_MESSAGE = 200
PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
TOKENS = ['"lfoot"', '"nose"', "[", "]", "{", "}", ",", ":", "null", "true", "1e999", "NaN"]
TOKENS += ["-0", "7" * 5000, "1" + "0" * 400, '"' + "x" * 5000 + '"', "[" * 2000, "{}", "[]"]
TOKENS += ["1.5", "-3", '"frame"', '"falloff"', '"pin"', "Infinity", "\ufeff", "\x00", "\\u0000"]


@pytest.fixture(scope="module")
def walk(assets):
    skeleton = read_asf(assets / "skeleton.asf")
    return skeleton, read_amc(assets / "walk.amc", skeleton)


@pytest.fixture(scope="module")
def good(walk, tmp_path_factory):
    skeleton, motion = walk
    rng = np.random.default_rng(5)
    angles = rng.normal(size=(skeleton.num_bones, 3)) * skeleton.dof_mask
    keys = DisplacementKeys(
        (Key(4, angles, rng.normal(size=3), 12), Key(60, angles * 0, [0.0, 1.0, -2.5], 0))
    )
    locks = (Lock("lfoot", 80, 87, rng.normal(size=3)), Lock("rtoes", 21, 28, [1.0, 0.0, -0.0]))
    path = tmp_path_factory.mktemp("sidecar") / "walk.amc.edits.json"
    write_sidecar(path, Edits(keys, locks), skeleton, motion)
    return path.read_text()


def mutate(rng, text: str) -> bytes:
    for _ in range(rng.choice([1, 1, 2, 3])):
        kind = rng.randrange(5)
        k = rng.randrange(len(text) + 1)
        if kind == 0:
            text = text[:k] + rng.choice(TOKENS) + text[k:]
        elif kind == 1 and text:
            text = text[:k] + text[k + rng.randint(1, 20) :]
        elif kind == 2:
            text = text[:k]
        elif kind == 3:
            text = text[:k] + rng.choice(TOKENS) + text[k + rng.randint(1, 8) :]
        else:
            rows = text.split("\n")
            i = rng.randrange(len(rows))
            rows.insert(i, rows[i]) if rng.random() < 0.5 else rows.pop(i)
            text = "\n".join(rows)
    data = text.encode()
    if rng.random() < 0.05:
        k = rng.randrange(len(data) + 1)
        data = data[:k] + rng.choice([b"\xe9", b"\xff", b"\xc3"]) + data[k:]
    return data


def outcome(path, content: bytes, skeleton, motion):
    path.write_bytes(content)
    try:
        return read_sidecar(path, skeleton, motion)
    except FormatError as error:
        assert error.path == str(path)
        assert error.line is None or 1 <= error.line <= content.count(b"\n") + 1, error
        assert len(error.message) <= MAX_MESSAGE, error.message[:300]
        assert str(error).startswith(f"{path}:" if error.line else f"{path}: ")
        return None


def test_mutated_sidecars(walk, good, tmp_path):
    skeleton, motion = walk
    rng = random.Random("sidecar")
    path = tmp_path / "walk.amc.edits.json"
    for case in range(EXAMPLES):
        content = mutate(rng, good)
        try:
            edits = outcome(path, content, skeleton, motion)
            if edits is not None:
                write_sidecar(tmp_path / "again.edits.json", edits, skeleton, motion)
                assert read_sidecar(tmp_path / "again.edits.json", skeleton, motion) == edits
        except AssertionError as failure:
            raise AssertionError(f"sidecar case {case}: {failure}") from failure


json_value = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats()
    | st.text(max_size=60)
    | st.just("x" * 1000)
    | st.just(10**400),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=10), children, max_size=4)
    ),
    max_leaves=12,
)
FIELDS = ['"frame": 5', '"falloff": 12', '"bone": "lfoot"', '"first": 81', '"pin": [']


@PROPERTY
@given(value=json_value, field=st.sampled_from(FIELDS))
def test_any_json_value_in_a_field(walk, good, tmp_path, value, field):
    skeleton, motion = walk
    name = field.split(":")[0]
    old = field if not field.endswith("[") else good[good.index(field) :].split("]")[0] + "]"
    text = good.replace(old, f"{name}: {json.dumps(value)}", 1)
    outcome(tmp_path / "field.edits.json", text.encode(), skeleton, motion)
