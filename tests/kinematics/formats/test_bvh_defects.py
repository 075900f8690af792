"""BVH reader defects: each input once gave a traceback, a hang or a wrong line number.

Every case must be a :class:`FormatError` ``FILE:LINE: message`` (and, where it
is about what a user sees, exit status 2 from the CLI without a traceback).
"""

import re
import time
import tracemalloc

import numpy as np
import pytest

import kinematics as k
from kinematics.cli.main import main
from kinematics.formats import bvh

HEAD = """HIERARCHY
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
Frames: {frames}
Frame Time: {time}
"""
ROW = "1 2 3 4 5 6\n"
FRAMES_LINE = HEAD.split("\n").index("Frames: {frames}") + 1
TIME_LINE = FRAMES_LINE + 1
MAX_MESSAGE = 200


def bvh_text(frames="2", seconds="0.0333333", rows=ROW * 2):
    return HEAD.replace("{frames}", frames).replace("{time}", seconds) + rows


def write(path, text):
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return path


def line_of(text, fragment):
    """1-based line (counted at LF) of the first line holding ``fragment``."""
    return next(i for i, line in enumerate(text.split("\n"), 1) if fragment in line)


def raises_at(path, line, message=""):
    where = f"{path}:{line}: " if line else f"{path}: "
    return pytest.raises(k.FormatError, match=re.escape(where) + ".*" + re.escape(message))


def cli_fails_at(capsys, path, line, message=""):
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:{line}: ") and message in err, err
    assert "Traceback" not in err and len(err) < 300


# 1. Declared counts are checked against what the file can hold before allocating.


@pytest.mark.parametrize("frames", ["1000000000000", "9" * 30, "3", "9" * 5000])
def test_frames_beyond_what_the_file_holds_is_refused_before_allocating(tmp_path, capsys, frames):
    path = write(tmp_path / "big.bvh", bvh_text(frames=frames))
    with raises_at(path, FRAMES_LINE, "Frames:"):
        k.read_bvh(path)
    cli_fails_at(capsys, path, FRAMES_LINE, "Frames:")


@pytest.mark.parametrize("frames", ["1e30", "1.0", "-1", "+2", "0x2", "2 2"])
def test_frames_that_is_not_a_whole_number_is_refused(tmp_path, frames):
    path = write(tmp_path / "bad.bvh", bvh_text(frames=frames))
    with raises_at(path, FRAMES_LINE, "Frames:"):
        k.read_bvh(path)


def test_frames_as_many_as_the_rows_hold_at_their_shortest(tmp_path):
    """The bound is exact: six one-digit values a row, no LF after the last row."""
    path = write(
        tmp_path / "short.bvh", bvh_text(frames="3", rows="0 0 0 0 0 0\n" * 2 + "0 0 0 0 0 0")
    )
    assert k.read_bvh(path)[1].num_frames == 3


# 2. The hierarchy is read iteratively, in linear time.


def nested(depth: int) -> str:
    parts = ["HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n"]
    parts += [f"JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n" for i in range(depth)]
    parts.append("End Site\n{\nOFFSET 0 1 0\n}\n" + "}\n" * (depth + 1))
    rows = " ".join(["0"] * (depth + 1))
    return "".join(parts) + f"MOTION\nFrames: 1\nFrame Time: 0.1\n{rows}\n"


def flat(count: int) -> str:
    parts = ["HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n"]
    parts += [
        f"JOINT j{i}\n{{\nOFFSET 0 {i % 7} 0\nCHANNELS 1 Xrotation\n"
        "End Site\n{\nOFFSET 0 1 0\n}\n}\n"
        for i in range(count)
    ]
    parts.append("}\nMOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(["0"] * (count + 1)) + "\n")
    return "".join(parts)


def test_many_sibling_joints_read(tmp_path):
    skeleton, motion = k.read_bvh(write(tmp_path / "flat.bvh", flat(20_000)))
    assert len(skeleton.joint_names) == 40_001 and motion.angles.shape[1] == skeleton.num_bones


@pytest.mark.parametrize("depth", [999, 5000])
def test_deep_nesting_reads(tmp_path, depth):
    path = write(tmp_path / "deep.bvh", nested(depth))
    skeleton, motion = k.read_bvh(path)
    assert skeleton.joint_names[-2:] == (f"j{depth - 1}", f"j{depth - 1}_end")
    assert motion.angles.shape == (1, skeleton.num_bones, 3)


def test_deep_nesting_that_is_never_closed_is_located(tmp_path):
    text = nested(999).replace("}\n" * 1000, "}\n" * 999)
    path = write(tmp_path / "open.bvh", text)
    with raises_at(path, line_of(text, "MOTION") - 1, "'}' closing joint r (opened at line 3)"):
        k.read_bvh(path)


@pytest.mark.parametrize("shape", [nested])
def test_many_joints_read_in_linear_time(tmp_path, shape):
    """100,000 joints read; ten times the joints take far less than a hundred times as long."""
    spent = {}
    for count in (10_000, 100_000):
        path = write(tmp_path / f"{shape.__name__}{count}.bvh", shape(count))
        start = time.process_time()
        skeleton, _ = k.read_bvh(path)
        spent[count] = time.process_time() - start
        assert len(skeleton.joint_names) == count + (1 if shape is nested else count) + 1
    assert spent[100_000] < 30 * max(spent[10_000], 0.01), spent


# 3. Counts are ASCII digits only.


@pytest.mark.parametrize("digit", ["³", "٢", "２", "①"])
def test_frames_in_other_digits_is_refused(tmp_path, capsys, digit):
    path = write(tmp_path / "digits.bvh", bvh_text(frames=digit))
    with raises_at(path, FRAMES_LINE, "whole number"):
        k.read_bvh(path)
    cli_fails_at(capsys, path, FRAMES_LINE)


@pytest.mark.parametrize("count", ["³", "٣", "３", "9" * 5000, "7", "0003"])
def test_a_channel_count_in_other_digits_or_too_large_is_refused(tmp_path, capsys, count):
    text = bvh_text().replace("CHANNELS 3 Zrotation", f"CHANNELS {count} Zrotation")
    path = write(tmp_path / "channels.bvh", text)
    if count == "0003":
        skeleton = k.read_bvh(path)[0]
        assert skeleton.dofs[skeleton.bone_index("Arm")] == ("ry", "rx", "rz")
        return
    with raises_at(path, line_of(text, "Zrotation"), "CHANNELS"):
        k.read_bvh(path)
    cli_fails_at(capsys, path, line_of(text, "Zrotation"))


# 4. A control character inside a value is a located error, on either path.


@pytest.mark.parametrize("character", ["\x1f", "\x01", "\x7f", "\x1c", "\x00", "\x1b"])
@pytest.mark.parametrize("inexact", [False, True], ids=["exact", "inexact"])
def test_a_control_character_inside_a_value(tmp_path, capsys, character, inexact):
    """0x1c-0x1f separate values (as in ``str.split``) on both paths; others are errors."""
    last = "0.30000000000000004" if inexact else "6"
    text = bvh_text(rows=ROW + f"1{character}2 3 4 5 {last}\n")
    path = write(tmp_path / "control.bvh", text)
    line = TIME_LINE + 2
    if character.isspace():
        motion = k.read_bvh(path)[1]
        assert motion.translation[1, 0].tolist() == [1, 2, 3]
        assert motion.angles[1, 2].tolist() == [5, float(last), 4]
        return
    with raises_at(path, line if character else None):
        k.read_bvh(path)
    assert main(["info", str(path)]) == 2
    assert "Traceback" not in capsys.readouterr().err


# 5. The frame rate must be finite.


@pytest.mark.parametrize("seconds", ["1e-320", "4.9e-324", "0", "-0.1", "-0", "1e-309"])
def test_a_frame_time_whose_rate_is_not_finite_is_refused(tmp_path, seconds):
    path = write(tmp_path / "time.bvh", bvh_text(seconds=seconds))
    with raises_at(path, TIME_LINE, "Frame Time"):
        k.read_bvh(path)


def test_the_smallest_frame_time_with_a_finite_rate_is_kept(tmp_path):
    motion = k.read_bvh(write(tmp_path / "time.bvh", bvh_text(seconds="1e-300")))[1]
    assert motion.frame_time == 1e-300 and np.isfinite(motion.frame_rate)


# 6. Line numbers are those of an editor or grep -n.

ODD = ["\x0c", "\x0b", "\x85", "\u2028", "\u2029", "\x1c", "\x1d", "\x1e", "\r", "\xa0"]


@pytest.mark.parametrize("space", ODD, ids=repr)
@pytest.mark.parametrize("where", ["hierarchy", "rows"])
def test_line_numbers_ignore_other_line_breaks(tmp_path, space, where):
    text = bvh_text().replace("OFFSET 0 1 0\n    CHANNELS", f"OFFSET 0 1 0{space}\n    CHANNELS")
    text = text.replace("JOINT Arm", f"JOINT{space}Arm{space}")
    if where == "hierarchy":
        text = text.replace("Xrotation", "Qrotation")
        line = line_of(text, "Qrotation")
    else:
        text = text[: -len(ROW)] + f"1 2{space}3 4 5 x\n"
        line = TIME_LINE + 2
    path = write(tmp_path / "odd.bvh", text)
    with raises_at(path, line):
        k.read_bvh(path)


def test_odd_whitespace_reads_the_same(tmp_path):
    good = k.read_bvh(write(tmp_path / "good.bvh", bvh_text()))[1]
    text = bvh_text().replace("JOINT Arm", "JOINT\x0cArm\x85").replace("3 4 5", "3\x0b4\x1c5")
    np.testing.assert_array_equal(
        k.read_bvh(write(tmp_path / "odd.bvh", text))[1].angles, good.angles
    )


CR_CASES = [("Xrotation", "Qrotation"), ("Frames: 2", "Frames: x"), ("4 5 6\n", "4 5 x\n")]


@pytest.mark.parametrize("old, new", CR_CASES)
def test_cr_only_files_count_lines_at_cr(tmp_path, capsys, old, new):
    text = bvh_text()
    good = k.read_bvh(write(tmp_path / "good.bvh", text))[1]
    cr = write(tmp_path / "cr.bvh", text.replace("\n", "\r"))
    np.testing.assert_array_equal(k.read_bvh(cr)[1].angles, good.angles)
    broken = text[::-1].replace(old[::-1], new[::-1], 1)[::-1]  # the last one
    path = write(tmp_path / "bad.bvh", broken.replace("\n", "\r"))
    line = len(broken[: broken.rindex(new.strip())].split("\n"))
    with raises_at(path, line):
        k.read_bvh(path)
    cli_fails_at(capsys, path, line)


def test_truncated_cr_only_file_is_located_within_it(tmp_path):
    text = bvh_text().replace("\n", "\r")
    path = write(tmp_path / "cut.bvh", text[: text.index("MOTION")])
    with pytest.raises(k.FormatError) as error:
        k.read_bvh(path)
    assert error.value.line == text[: text.index("MOTION")].count("\r")


# 7. Messages stay short, however long the token or line.


@pytest.mark.parametrize(
    "old, new",
    [
        ("Frames: 2", "Frames: " + "y" * 750),
        ("Frames: 2", "F" * 750),
        ("Frame Time: 0.0333333", "Frame Time: " + "t" * 750),
        ("Frame Time: 0.0333333", "T" * 750),
        ("Xrotation", "X" * 750),
        ("OFFSET 0 1 0", "OFFSET 0 " + "1" * 750 + " 0"),
        ("OFFSET 0 1 0", "OFFSET 0 1 0 OFFSET"),
        ("CHANNELS 3 Zrot", "CHANNELS " + "3" * 750 + " Zrot"),
        ("CHANNELS 3 Zrot", "CHANNELS " + "q" * 750 + " Zrot"),
        ("JOINT Arm", "JOINT " + "A" * 750 + " " + "B" * 750),
        ("JOINT Arm", "JOINT " + "A" * 750 + "\n {\n }\n JOINT " + "A" * 750),
        ("HIERARCHY", "H" * 750),
        ("ROOT", "R" * 750),
        ("End Site", "End " + "S" * 750),
        ("}\nMOTION", "}\n" + "M" * 750 + "\nMOTION"),
        ("1 2 3 4 5 6\n1", "1 2 3 4 5 6\n" + "9" * 750 + "x 2 3 4 5 6\n1"),
    ],
)
def test_messages_stay_short(tmp_path, capsys, old, new):
    text = bvh_text().replace(old, new, 1)
    path = write(tmp_path / "long.bvh", text)
    with pytest.raises(k.FormatError) as error:
        k.read_bvh(path)
    assert len(error.value.message) <= MAX_MESSAGE, error.value.message
    assert error.value.line is not None
    assert main(["info", str(path)]) == 2
    assert len(capsys.readouterr().err) <= MAX_MESSAGE + len(str(path)) + 10


def test_tokens_of_escaped_characters_are_cut_by_their_quoted_length(tmp_path):
    """Found by the fuzz test: 40 characters such as U+101FE quote to 400."""
    word = "0" * 21 + "\x1b" * 7 + "\U000101fe" * 12
    path = write(tmp_path / "escaped.bvh", bvh_text(seconds=word))
    with raises_at(path, TIME_LINE, "expected a number for Frame Time") as error:
        k.read_bvh(path)
    assert len(error.value.message) <= 100, error.value.message


def test_long_joint_names_are_cut_in_messages(tmp_path):
    name = "A" * 750
    text = bvh_text().replace("JOINT Arm", f"JOINT {name}")
    twice = "OFFSET 0 1 0\n OFFSET 0 0 0\n    CHANNELS"
    text = text.replace("OFFSET 0 1 0\n    CHANNELS", twice, 1)
    path = write(tmp_path / "name.bvh", text)
    with raises_at(path, text.split("\n").index(" OFFSET 0 0 0") + 1, "two OFFSET") as error:
        k.read_bvh(path)
    assert len(error.value.message) <= MAX_MESSAGE


# 8. A motion's memory is about its arrays.


@pytest.mark.parametrize("path_taken", ["fast", "fast, no LF at the end", "careful"])
def test_memory_is_about_the_arrays(tmp_path, path_taken):
    frames = 200_000
    head = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 4 Xposition Yposition Zposition"
    head += f" Zrotation\n}}\nMOTION\nFrames: {frames}\nFrame Time: 0.01\n"
    rows = "0 1 2 3\n" * frames
    if path_taken == "careful":  # a no-break space sends the reader down its careful path
        rows = rows[:-2] + "\xa03\n"
    elif path_taken.endswith("no LF at the end"):
        rows = rows[:-1]
    path = write(tmp_path / "long.bvh", head + rows)
    k.read_bvh(path)  # compiled and cached before measuring
    tracemalloc.start()
    try:
        _, motion = k.read_bvh(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    arrays = motion.angles.nbytes + motion.translation.nbytes + motion.stretch.nbytes
    size = path.stat().st_size
    assert motion.num_frames == frames and motion.translation[-1, 0, 2] == 2
    # the arrays, the scanner's 9 bytes a row, the file's bytes and (careful path) its text
    allowed = arrays + 9 * frames + size * (2 if path_taken == "careful" else 1) + 2**20
    assert peak <= allowed, (peak / arrays, size / arrays)


def test_fast_and_careful_paths_agree_on_the_last_row_without_lf(tmp_path, monkeypatch):
    path = write(tmp_path / "nolf.bvh", bvh_text(rows=ROW + "0.30000000000000004 2 3 4 5 6"))
    fast = k.read_bvh(path)[1]
    monkeypatch.setattr(bvh, "_fast_rows", lambda *arguments: None)
    careful = k.read_bvh(path)[1]
    np.testing.assert_array_equal(fast.translation, careful.translation)
    assert fast.translation[1, 0, 0] == 0.30000000000000004


# 10. Joint names in joint_positions and `kinematics fk` are unique.

CLASHING = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT Arm
  {
    OFFSET 1 0 0
    CHANNELS 1 Zrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
  JOINT Arm_end
  {
    OFFSET -1 0 0
    CHANNELS 1 Zrotation
    End Site
    {
      OFFSET -1 0 0
    }
  }
  JOINT Arm_end_2
  {
    OFFSET 0 1 0
    CHANNELS 1 Zrotation
  }
}
MOTION
Frames: 1
Frame Time: 0.1
0 0 0 0 0 0
"""


def test_end_site_names_never_repeat_a_joint_name(tmp_path, capsys):
    path = write(tmp_path / "clash.bvh", CLASHING)
    skeleton, motion = k.read_bvh(path)
    names = skeleton.joint_names
    assert names == ("Hips", "Arm", "Arm_end_3", "Arm_end", "Arm_end_end", "Arm_end_2")
    positions = k.joint_positions(skeleton, motion)
    assert positions[0, names.index("Arm_end_3")].tolist() == [2, 0, 0]
    assert positions[0, names.index("Arm_end_end")].tolist() == [-2, 0, 0]
    output = tmp_path / "fk.npz"
    assert main(["fk", str(path), "-o", str(output)]) == 0
    joints = np.load(output)["joints"].tolist()
    assert len(set(joints)) == len(joints) == len(names)
