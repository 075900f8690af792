"""Mutation and property-based fuzzing of the ASF and AMC readers.

Each mutated file either parses or raises :class:`FormatError` located within
the file (and, for a mutation on a known line, at exactly that line), with a
short message. What parses round-trips through ``write_amc`` exactly, its
forward kinematics is finite, and the compiled AMC fast path agrees with the
careful reader. The mutations are seeded, so a failure names a case that
replays; the default run takes a few seconds.

Longer run: ``make fuzz``, or set ``KINEMATICS_FUZZ_EXAMPLES`` (mutations per
source file and examples per property; default 60).
"""

from __future__ import annotations

import os
import random

import numpy as np
import pytest
from conftest import TINY_ASF
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinematics import FormatError, Posture, forward_kinematics, read_amc, read_asf, write_amc

EXAMPLES = int(os.environ.get("KINEMATICS_FUZZ_EXAMPLES", "60"))
FRAMES_KEPT = 3  # frames of each sample motion kept, so one parse takes a millisecond
MAX_MESSAGE = 200

PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

ODD_SPACES = ["\t", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x1f", "\x85", "\xa0", "\u2028"]
ODD_SPACES += ["\u2029", "\u3000", "\r", "  "]
CHARACTERS = ODD_SPACES + list(" \n#:-+.e019()xX") + ["①", "²", "١", "１", "é", "\ufeff", "\x7f"]
TOKENS = ["", "0", "-0", "1e100", "1e101", "-1e308", "1e309", "nan", "inf", "-inf", "9" * 25]
TOKENS += ["0" * 30 + "1", ":DEGREES", ":x", "#", "root", "begin", "end", "(", ")", "(0 1)"]
TOKENS += ["x" * 5000, "²", "①", "١", "1_0", "0x1f", "1e", ".", "XYZ", "rx", "l", "9" * 20]
BAD_NUMBERS = ["x", "1.2.3", "nan", "-inf", "1e101", "-1e400", "--1", "1e", "²", "١", "1_0"]
BAD_NUMBERS += ["0x10", "1,5", "１", "1" * 5000, "e5", "+-1"]
BAD_FRAMES = ["①", "²", "1x", "-1", str(2**63), "١", "１", "9" * 5000, "1.0", "+1", "0x1"]
BAD_BYTES = [b"\xe9", b"\xff", b"\x80", b"\xc3", b"\xed\xa0\x80", b"\xf8"]
ASF_NUMBER_KEYS = {"direction", "length", "axis", "position", "orientation", "mass"}

SOURCES = {
    # name: (skeleton file, motion file or None), "assets/" or "mocap/" relative
    "assets-skeleton": ("assets/skeleton.asf", "assets/walk.amc"),
    "assets-wave": ("assets/skeleton.asf", "assets/wave.amc"),
    "assets-rest": ("assets/skeleton.asf", "assets/rest.amc"),
    "cmu-01": ("mocap/01.asf", "mocap/01_01.amc"),
    "cmu-walk": ("mocap/skeleton.asf", "mocap/walk.amc"),
    "cmu-running": ("mocap/skeleton.asf", "mocap/running.amc"),
    "cmu-ik-pose": ("mocap/skeleton.asf", "mocap/ik_pose.amc"),
}


def resolve(request, relative: str):
    folder, name = relative.split("/")
    return request.getfixturevalue(folder) / name


def first_frames(text: str, count: int) -> str:
    """The header and the first ``count`` frames of an AMC text."""
    kept = []
    frames = 0
    for line in text.split("\n"):
        if line.strip().isdigit():
            frames += 1
            if frames > count:
                break
        kept.append(line)
    return "\n".join(kept) + "\n"


# Mutations: each takes the random source and the text, and returns the new
# content (bytes) and the line where reading must fail, or None if unknown.


def mutate_delete_line(rng, text):
    rows = text.split("\n")
    del rows[rng.randrange(len(rows))]
    return "\n".join(rows).encode(), None


def mutate_duplicate_line(rng, text):
    rows = text.split("\n")
    k = rng.randrange(len(rows))
    rows.insert(k, rows[k])
    return "\n".join(rows).encode(), None


def mutate_swap_lines(rng, text):
    rows = text.split("\n")
    i, j = rng.randrange(len(rows)), rng.randrange(len(rows))
    rows[i], rows[j] = rows[j], rows[i]
    return "\n".join(rows).encode(), None


def mutate_insert_character(rng, text):
    k = rng.randrange(len(text) + 1)
    return (text[:k] + rng.choice(CHARACTERS) + text[k:]).encode(), None


def mutate_delete_character(rng, text):
    k = rng.randrange(len(text))
    return (text[:k] + text[k + 1 :]).encode(), None


def mutate_replace_token(rng, text):
    rows = text.split("\n")
    k = rng.randrange(len(rows))
    words = rows[k].split(" ")
    words[rng.randrange(len(words))] = rng.choice(TOKENS)
    rows[k] = " ".join(words)
    return "\n".join(rows).encode(), None


def mutate_truncate(rng, text):
    return text[: rng.randrange(len(text))].encode(), None


def mutate_bad_byte(rng, text):
    """A byte that is not UTF-8, at a character boundary: fails on its line."""
    k = rng.randrange(len(text) + 1)
    return text[:k].encode() + rng.choice(BAD_BYTES) + text[k:].encode(), text.count("\n", 0, k) + 1


def odd_spaces(rng, text, count):
    """``text`` with ``count`` random spaces replaced by other whitespace."""
    spaces = [i for i, c in enumerate(text) if c == " "]
    chars = list(text)
    for i in rng.sample(spaces, min(count, len(spaces))):
        chars[i] = rng.choice(ODD_SPACES)
    return "".join(chars)


def numeric_tokens(text, keys=None):
    """(line index, token index) of tokens that are numbers, on lines led by ``keys``."""
    found = []
    for k, row in enumerate(text.split("\n")):
        words = row.split("#", 1)[0].split(" ")
        head = next((w for w in words if w.strip()), "").strip().lower()
        if keys is not None and head not in keys:
            continue
        for t, word in enumerate(words):
            try:
                float(word)
            except ValueError:
                continue
            if word.strip():
                found.append((k, t))
    return found


def mutate_bad_number(rng, text, keys=None):
    """One number replaced by a token that is not a valid one: fails on its line.

    Odd whitespace elsewhere must not move the line number.
    """
    choices = numeric_tokens(text, keys)
    if not choices:
        return text.encode(), None
    k, t = rng.choice(choices)
    rows = odd_spaces(rng, text, 5).split("\n")
    words = rows[k].split(" ")
    if len(words) <= t or not words[t].strip():  # a space next to it became odd whitespace
        words = text.split("\n")[k].split(" ")
    words[t] = rng.choice(BAD_NUMBERS)
    rows[k] = " ".join(words)
    return "\n".join(rows).encode(), k + 1


def mutate_bad_frame_number(rng, text):
    rows = text.split("\n")
    frames = [k for k, row in enumerate(rows) if row.strip().isdigit()]
    k = rng.choice(frames)
    rows[k] = rng.choice(BAD_FRAMES)
    return "\n".join(rows).encode(), k + 1


def mutate_valid_number(rng, text):
    """One number replaced by another valid one, written in one of several forms."""
    choices = numeric_tokens(text)
    if not choices:
        return text.encode(), None
    k, t = rng.choice(choices)
    value = rng.choice([0.0, -0.0, 1e100, -1e100, 5e-324]) if rng.random() < 0.2 else 0.0
    value = value or rng.uniform(-1, 1) * 10 ** rng.randint(-30, 100)
    form = rng.choice(["{!r}", "{:.3e}", "{:g}", "+{!r}", "{:.20f}", "{:E}"])
    rows = text.split("\n")
    words = rows[k].split(" ")
    words[t] = form.format(value)
    rows[k] = " ".join(words)
    return "\n".join(rows).encode(), None


GENERIC = [
    mutate_valid_number,
    mutate_valid_number,
    mutate_delete_line,
    mutate_duplicate_line,
    mutate_swap_lines,
    mutate_insert_character,
    mutate_delete_character,
    mutate_replace_token,
    mutate_truncate,
]


def mutations(rng, text, known):
    """Endless (description, content, expected line) for ``text``."""
    while True:
        if rng.random() < 0.4:
            mutate = rng.choice(known)
            content, line = mutate(rng, text)
        else:
            content = text.encode()
            steps = [rng.choice(GENERIC) for _ in range(rng.choice([1, 1, 2, 3]))]
            for mutate in steps:
                content, _ = mutate(rng, content.decode())
                if not content:
                    break
            line, mutate = None, steps[-1]
        yield mutate.__name__, content, line


def outcome(read, path, content: bytes, line: int | None):
    """Read ``content`` from ``path``: the result, or None after a well-formed error."""
    path.write_bytes(content)
    try:
        result = read(path)
    except FormatError as error:
        assert error.path == str(path)
        assert error.line is None or 1 <= error.line <= content.count(b"\n") + 1, error
        assert len(error.message) <= MAX_MESSAGE, error.message[:300]
        assert line is None or error.line == line, error
        return None
    assert line is None, f"expected an error at line {line}"
    return result


def check_skeleton(skeleton, tmp_path):
    """FK of the rest posture is finite and the posture round-trips through AMC."""
    posture = Posture.rest(skeleton)
    assert np.isfinite(forward_kinematics(skeleton, posture).end).all()
    write_amc(tmp_path / "rest.amc", posture)
    back = read_amc(tmp_path / "rest.amc", skeleton)
    np.testing.assert_array_equal(back.translation[0], posture.translation)


def check_motion(motion, skeleton, path, tmp_path):
    """Round trip through write_amc, finite FK, and the fast path agrees with the careful one."""
    pose = forward_kinematics(skeleton, motion)
    assert np.isfinite(pose.start).all() and np.isfinite(pose.end).all()
    write_amc(tmp_path / "again.amc", motion)
    back = read_amc(tmp_path / "again.amc", skeleton)
    for field in ("angles", "translation", "stretch"):
        np.testing.assert_array_equal(getattr(back, field), getattr(motion, field))
    assert (back.first_frame, back.degrees) == (motion.first_frame, motion.degrees)
    # A comment after the last frame sends the reader down its careful path.
    careful_path = tmp_path / "careful.amc"
    careful_path.write_bytes(path.read_bytes() + b"\n# read line by line\n")
    careful = read_amc(careful_path, skeleton)
    assert careful.first_frame == motion.first_frame
    for field in ("angles", "translation", "stretch"):
        np.testing.assert_array_equal(getattr(careful, field), getattr(motion, field))


def run_cases(name, text, known, read, check, tmp_path):
    rng = random.Random(f"readers-{name}")
    path = tmp_path / f"mutated{os.path.splitext(name)[1] or '.txt'}"
    for case, (description, content, line) in zip(
        range(EXAMPLES), mutations(rng, text, known), strict=False
    ):
        try:
            result = outcome(read, path, content, line)
            if result is not None:
                check(result, path)
        except AssertionError as failure:
            raise AssertionError(f"{name} case {case} ({description}): {failure}") from failure


@pytest.mark.parametrize("source", sorted(SOURCES))
def test_mutated_asf(request, tmp_path, source):
    asf_path = resolve(request, SOURCES[source][0])
    known = [
        mutate_bad_byte,
        lambda rng, text: mutate_bad_number(rng, text, ASF_NUMBER_KEYS),
    ]
    known[1].__name__ = "mutate_bad_number"
    run_cases(
        source + ".asf",
        asf_path.read_text(),
        known,
        read_asf,
        lambda skeleton, _: check_skeleton(skeleton, tmp_path),
        tmp_path,
    )


@pytest.mark.parametrize("source", sorted(SOURCES))
def test_mutated_amc(request, tmp_path, source):
    asf_path, amc_path = (resolve(request, p) for p in SOURCES[source])
    skeleton = read_asf(asf_path)
    text = first_frames(amc_path.read_text(), FRAMES_KEPT)
    known = [mutate_bad_byte, mutate_bad_number, mutate_bad_frame_number]
    run_cases(
        source + ".amc",
        text,
        known,
        lambda path: read_amc(path, skeleton),
        lambda motion, path: check_motion(motion, skeleton, path, tmp_path),
        tmp_path,
    )


@pytest.mark.parametrize("source", ["assets-skeleton", "cmu-01"])
def test_odd_whitespace_between_tokens_changes_nothing(request, tmp_path, source):
    asf_path, amc_path = (resolve(request, p) for p in SOURCES[source])
    skeleton = read_asf(asf_path)
    asf_text = asf_path.read_text()
    amc_text = first_frames(amc_path.read_text(), FRAMES_KEPT)
    motion = read_amc(amc_path, skeleton)
    rng = random.Random(f"spaces-{source}")
    for _ in range(max(1, EXAMPLES // 10)):
        path = tmp_path / "spaced.asf"
        path.write_text(odd_spaces(rng, asf_text, 50))
        spaced = read_asf(path)
        assert spaced.bone_names == skeleton.bone_names
        for field in ("parent", "direction", "length", "axis", "limits", "root_position"):
            np.testing.assert_array_equal(getattr(spaced, field), getattr(skeleton, field))
        path = tmp_path / "spaced.amc"
        path.write_text(odd_spaces(rng, amc_text, 50))
        spaced = read_amc(path, skeleton)
        np.testing.assert_array_equal(spaced.angles, motion.angles[:FRAMES_KEPT])
        np.testing.assert_array_equal(spaced.translation, motion.translation[:FRAMES_KEPT])


# Property-based tests on single tokens of a small file.

TINY_AMC = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nupper 10\nlower 20\n"
TINY_AMC += "2\nroot 0 0 0 0 0 0\nupper 11\nlower 21\n"
SECOND_FRAME_LINE = 7
token = st.text(
    st.characters(blacklist_categories=["Cs"], blacklist_characters="\n"), min_size=1
).filter(lambda t: t.split("#", 1)[0].split() == [t])


@pytest.fixture(scope="module")
def tiny_skeleton(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny") / "tiny.asf"
    path.write_text(TINY_ASF)
    return read_asf(path)


@PROPERTY
@given(word=token)
def test_any_token_as_a_frame_number(tmp_path, tiny_skeleton, word):
    path = tmp_path / "frame.amc"
    path.write_text(TINY_AMC.replace("\n2\n", f"\n{word}\n"))
    try:
        motion = read_amc(path, tiny_skeleton)
    except FormatError as error:
        assert error.line == SECOND_FRAME_LINE and len(error.message) <= MAX_MESSAGE
    else:
        assert word.isascii() and int(word) == 2 and motion.num_frames == 2


@PROPERTY
@given(word=token)
def test_any_token_as_a_value(tmp_path, tiny_skeleton, word):
    path = tmp_path / "value.amc"
    path.write_text(TINY_AMC.replace("upper 11", f"upper {word}"))
    try:
        motion = read_amc(path, tiny_skeleton)
    except FormatError as error:
        assert error.line == SECOND_FRAME_LINE + 2 and len(error.message) <= MAX_MESSAGE
    else:
        value = float(word)
        assert word.isascii() and abs(value) <= 1e100
        assert motion.angles[1, 1, 0] == value


@PROPERTY
@given(word=token)
def test_any_token_as_a_bone_name(tmp_path, word):
    text = TINY_ASF.replace("name lower", f"name {word}").replace("upper lower", f"upper {word}")
    path = tmp_path / "name.asf"
    path.write_text(text)
    rows = TINY_ASF.split("\n")
    begins = {i for i, row in enumerate(rows, 1) if row == "  begin"}
    name, link = rows.index("    name lower") + 1, rows.index("    upper lower") + 1
    allowed = begins | {name, link}
    try:
        skeleton = read_asf(path)
    except FormatError as error:
        assert error.line in allowed and len(error.message) <= MAX_MESSAGE, error
    else:
        check_skeleton(skeleton, tmp_path)


@PROPERTY
@given(
    values=st.lists(
        st.floats(min_value=-1e100, max_value=1e100, allow_nan=False), min_size=8, max_size=8
    ),
    first=st.integers(min_value=0, max_value=2**63 - 2),
)
def test_written_values_and_frame_numbers_read_back(tmp_path, tiny_skeleton, values, first):
    motion = read_amc_text(tmp_path, tiny_skeleton, TINY_AMC)
    motion.first_frame = first
    motion.translation[:, 0] = np.reshape(values[:6], (2, 3))
    motion.angles[:, 1, 0] = values[6:]
    write_amc(tmp_path / "written.amc", motion)
    back = read_amc(tmp_path / "written.amc", tiny_skeleton)
    assert back.first_frame == first
    np.testing.assert_array_equal(back.translation, motion.translation)
    np.testing.assert_array_equal(back.angles, motion.angles)
    check_motion(back, tiny_skeleton, tmp_path / "written.amc", tmp_path)


def read_amc_text(tmp_path, skeleton, text):
    path = tmp_path / "tiny.amc"
    path.write_text(text)
    return read_amc(path, skeleton)
