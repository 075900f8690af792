"""Mutation and property-based fuzzing of the BVH reader.

Each mutated file either reads or raises :class:`FormatError` ``FILE:LINE:
message`` located within the file (for a mutation on a known line, at exactly
that line) with a short message; never another exception, never a hang. What
reads has finite forward kinematics, round-trips through ``write_bvh`` exactly,
and the compiled fast path agrees with the careful reader. Sources: the bundled
assets and CMU's 01_01 (from ``../shared/mocap``), converted with ``write_bvh``.
The mutations are seeded, so a failure names a case that replays.

Longer run: ``make fuzz``, or set ``KINEMATICS_FUZZ_EXAMPLES`` (mutations per
source file and examples per property; default 60).
"""

from __future__ import annotations

import os
import random
import signal

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzz_readers import GENERIC, mutate_bad_byte, mutate_bad_number, odd_spaces

import kinematics as k
from kinematics.formats import bvh

EXAMPLES = int(os.environ.get("KINEMATICS_FUZZ_EXAMPLES", "60"))
FRAMES_KEPT = 3
MAX_MESSAGE = 200
SECONDS_PER_READ = 20  # a hang fails the case instead of stopping the run

PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

SOURCES = {
    "assets-walk": ("assets/skeleton.asf", "assets/walk.amc"),
    "assets-wave": ("assets/skeleton.asf", "assets/wave.amc"),
    "cmu-01": ("mocap/01.asf", "mocap/01_01.amc"),
}
BVH_TOKENS = ["{", "}", "ROOT", "JOINT", "End", "Site", "OFFSET", "CHANNELS", "MOTION", "7"]
BVH_TOKENS += ["Xrotation", "Zposition", "Frames:", "Frame", "Time:", "1" * 5000, "³", "٢"]
BVH_TOKENS += ["1e-320", "0", "-1", "1e30", "nan", "x" * 750, "\x1f", "1\x1f2", "HIERARCHY"]


def with_alarm(function, *arguments):
    def timeout(*_):
        raise AssertionError(f"no answer within {SECONDS_PER_READ} s (a hang?)")

    previous = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(SECONDS_PER_READ)
    try:
        return function(*arguments)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def sources(request, tmp_path_factory):
    """Name -> BVH text of each source, its first frames only."""
    folder = tmp_path_factory.mktemp("bvh-sources")
    texts = {}
    for name, (asf, amc) in SOURCES.items():
        base, file = asf.split("/")
        try:
            root = request.getfixturevalue(base)
        except pytest.skip.Exception:
            continue
        skeleton = k.read_asf(root / file)
        motion = k.read_amc(root / amc.split("/")[1], skeleton)
        kept = k.Motion(
            motion.angles[:FRAMES_KEPT].copy(),
            motion.translation[:FRAMES_KEPT].copy(),
            motion.stretch[:FRAMES_KEPT].copy(),
            degrees=motion.degrees,
            frame_rate=motion.frame_rate,
            first_frame=motion.first_frame,
            skeleton=skeleton,
        )
        path = folder / f"{name}.bvh"
        k.write_bvh(path, skeleton, kept)
        texts[name] = path.read_text()
    return texts


def mutate_replace_bvh_token(rng, text):
    rows = text.split("\n")
    line = rng.randrange(len(rows))
    words = rows[line].split(" ")
    words[rng.randrange(len(words))] = rng.choice(BVH_TOKENS)
    rows[line] = " ".join(words)
    return "\n".join(rows).encode(), None


def mutate_cr_only(rng, text):
    content, _ = rng.choice(GENERIC)(rng, text)
    return content.replace(b"\n", b"\r"), None


def mutate_odd_spaces(rng, text):
    return odd_spaces(rng, text, 20).encode(), None


def mutate_frames(rng, text):
    value = rng.choice(["0", "2", "4", "1000000000000", "1e30", "³", "9" * 30, "-0"])
    rows = text.split("\n")
    line = next((i for i, row in enumerate(rows) if row.startswith("Frames:")), None)
    if line is None:  # an earlier mutation took it away
        return text.encode(), None
    rows[line] = f"Frames: {value}"
    return "\n".join(rows).encode(), None


def mutate_frame_time(rng, text):
    value = rng.choice(["1e-320", "0", "-1", "inf", "nan", "1e-300", "4.9e-324", "x"])
    rows = text.split("\n")
    line = next((i for i, row in enumerate(rows) if row.startswith("Frame Time:")), None)
    if line is None:
        return text.encode(), None
    rows[line] = f"Frame Time: {value}"
    return "\n".join(rows).encode(), None if value == "1e-300" else line + 1


KNOWN = [mutate_bad_byte, mutate_bad_number, mutate_frame_time]
OTHERS = GENERIC + [mutate_replace_bvh_token, mutate_cr_only, mutate_odd_spaces, mutate_frames]


def mutations(rng, text):
    """Endless (description, content, expected line) for ``text``."""
    while True:
        if rng.random() < 0.35:
            mutate = rng.choice(KNOWN)
            content, line = mutate(rng, text)
        else:
            content = text.encode()
            steps = [rng.choice(OTHERS) for _ in range(rng.choice([1, 1, 2, 3]))]
            for mutate in steps:
                if not content:
                    break
                content, _ = mutate(rng, content.decode())
            line, mutate = None, steps[-1]
        yield mutate.__name__, content, line


def lines_in(content: bytes) -> int:
    ends = b"\n" if b"\n" in content else b"\r"
    return content.count(ends) + 1


def outcome(path, content: bytes, line: int | None):
    """Read ``content`` from ``path``: (skeleton, motion), or None after a well-formed error."""
    path.write_bytes(content)
    try:
        result = with_alarm(k.read_bvh, path)
    except k.FormatError as error:
        assert error.path == str(path)
        assert error.line is None or 1 <= error.line <= lines_in(content), error
        assert len(error.message) <= MAX_MESSAGE, error.message[:300]
        where = str(path) if error.line is None else f"{path}:{error.line}"
        assert str(error) == f"{where}: {error.message}"
        assert line is None or error.line == line, error
        return None
    assert line is None, f"expected an error at line {line}"
    return result


def check(result, path, tmp_path, monkeypatch):
    skeleton, motion = result
    pose = k.forward_kinematics(skeleton, motion)
    assert np.isfinite(pose.start).all() and np.isfinite(pose.end).all()
    assert np.isfinite(motion.frame_rate) and motion.frame_rate > 0
    assert len(set(skeleton.joint_names)) == len(skeleton.joint_names)
    again = tmp_path / "again.bvh"
    k.write_bvh(again, skeleton, motion)
    written, back = k.read_bvh(again)
    # The bones may differ (a joint's helper bones), the joints and their positions not.
    assert written.joint_names == skeleton.joint_names
    np.testing.assert_allclose(
        k.joint_positions(written, back), k.joint_positions(skeleton, motion), rtol=1e-9, atol=1e-9
    )
    with monkeypatch.context() as patch:
        patch.setattr(bvh, "_fast_rows", lambda *arguments: None)
        _, careful = k.read_bvh(path)
    np.testing.assert_array_equal(careful.angles, motion.angles)
    np.testing.assert_array_equal(careful.translation, motion.translation)


@pytest.mark.parametrize("source", sorted(SOURCES))
def test_mutated_bvh(sources, tmp_path, monkeypatch, source):
    if source not in sources:
        pytest.skip(f"sample data for {source} not found")
    rng = random.Random(f"bvh-{source}")
    path = tmp_path / "mutated.bvh"
    for case, (description, content, line) in zip(
        range(EXAMPLES), mutations(rng, sources[source]), strict=False
    ):
        try:
            result = outcome(path, content, line)
            if result is not None:
                check(result, path, tmp_path, monkeypatch)
        except AssertionError as failure:
            raise AssertionError(f"{source} case {case} ({description}): {failure}") from failure


# Property-based tests on single tokens of a small file.

SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT Arm
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 4 5 6
1 2 3 4 5 6
"""
token = st.text(
    st.characters(blacklist_categories=["Cs"], blacklist_characters="\n"), min_size=1
).filter(lambda t: t.split() == [t] and "{" not in t and "}" not in t)


ROW_LINES = {19, 20}


def small_case(tmp_path, old, new, lines):
    """Read SMALL with ``old`` replaced by ``new``; None if refused at one of ``lines``."""
    path = tmp_path / "small.bvh"
    path.write_bytes(SMALL.replace(old, new, 1).encode())
    try:
        return with_alarm(k.read_bvh, path)
    except k.FormatError as error:
        assert error.line in lines and len(error.message) <= MAX_MESSAGE, error
        return None


@PROPERTY
@given(word=token)
def test_any_token_as_a_value(tmp_path, word):
    result = small_case(tmp_path, "1 2 3 4 5 6\n1 2 3", f"1 2 3 4 5 6\n1 2 {word}", {20})
    if result is not None:
        assert word.isascii() and result[1].translation[1, 0, 2] == float(word)


@PROPERTY
@given(word=token)
def test_any_token_as_frames(tmp_path, word):
    result = small_case(tmp_path, "Frames: 2", f"Frames: {word}", {17} | ROW_LINES)
    if result is not None:
        assert word.isascii() and int(word) == 2


@PROPERTY
@given(word=token)
def test_any_token_as_a_channel_count(tmp_path, word):
    result = small_case(tmp_path, "CHANNELS 3 Z", f"CHANNELS {word} Z", {9})
    if result is not None:
        assert word.isascii() and int(word) == 3


@PROPERTY
@given(word=token)
def test_any_token_as_frame_time(tmp_path, word):
    result = small_case(tmp_path, "Frame Time: 0.0333333", f"Frame Time: {word}", {18})
    if result is not None:
        assert result[1].frame_time == float(word) and np.isfinite(result[1].frame_rate)
