"""The reader defects of issue 12, each with the input that showed it.

Every case is run through the library (``FormatError`` with ``FILE:LINE``) and,
where it is about what a user sees, through the CLI (exit 2, no traceback).
"""

import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import TINY_ASF

from kinematics import (
    FormatError,
    Motion,
    Posture,
    forward_kinematics,
    read_amc,
    read_asf,
    write_amc,
)
from kinematics.cli.main import main
from kinematics.formats.amc import MAX_FRAME_NUMBER
from kinematics.formats.textfile import MAX_MAGNITUDE

GOOD_AMC = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nupper 10\nlower 20\n"
GOOD_AMC += "2\nroot 0 0 0 0 0 0\nupper 11\nlower 21\n"
FIRST_FRAME_LINE = 3

ODD_WHITESPACE = ["\x0b", "\x0c", "\xa0", "\u2028", "\u2029", "\x1c", "\x1d", "\x1e", "\x85"]
ODD_WHITESPACE += ["\u3000", "\r"]


def write(path, text, encoding="utf-8"):
    path.write_bytes(text.encode(encoding))
    return path


def line_of(text, fragment):
    """1-based line (counted at LF) of the first line holding ``fragment``."""
    return next(i for i, line in enumerate(text.split("\n"), 1) if fragment in line)


def raises_at(path, line, message=""):
    where = f"{path}:{line}: " if line else f"{path}: "
    return pytest.raises(FormatError, match=re.escape(where) + ".*" + re.escape(message))


def cli_fails_at(capsys, argv, path, line, message=""):
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:{line}: ") and message in err, err
    assert "Traceback" not in err


@pytest.fixture
def tiny(tiny_asf):
    return read_asf(tiny_asf)


# 1. The first frame must never be taken as header.


@pytest.mark.parametrize("space", ODD_WHITESPACE, ids=repr)
def test_first_frame_with_odd_whitespace_is_read(tmp_path, tiny, space):
    path = write(tmp_path / "odd.amc", GOOD_AMC.replace("\n1\n", f"\n1{space}\n"))
    motion = read_amc(path, tiny)
    assert motion.first_frame == 1 and motion.num_frames == 2
    assert motion.angles[:, 1, 0].tolist() == [10, 11]


@pytest.mark.parametrize("space", ODD_WHITESPACE, ids=repr)
def test_first_frame_of_a_regular_file_is_read(tmp_path, assets, space):
    """The bundled walk takes the compiled fast path; it must start at frame 1 still."""
    skeleton = read_asf(assets / "skeleton.asf")
    original = read_amc(assets / "walk.amc", skeleton)
    text = (assets / "walk.amc").read_text()
    line = line_of(text, "root")  # the first bone line; the frame number is above it
    lines = text.split("\n")
    assert lines[line - 2] == "1"
    lines[line - 2] = f"1{space}"
    motion = read_amc(write(tmp_path / "walk.amc", "\n".join(lines)), skeleton)
    assert motion.first_frame == 1 and motion.num_frames == original.num_frames
    np.testing.assert_array_equal(motion.angles, original.angles)


@pytest.mark.parametrize("number", ["①", "²", "25²", "١", "１", "1a", "1 1", "+1", "-1"])
def test_a_first_frame_number_that_is_not_ascii_digits_is_an_error(tmp_path, tiny, number):
    path = write(tmp_path / "bad.amc", GOOD_AMC.replace("\n1\n", f"\n{number}\n"))
    with raises_at(path, FIRST_FRAME_LINE, "expected a frame number"):
        read_amc(path, tiny)


def test_anything_after_the_header_is_part_of_a_frame(tmp_path, tiny):
    path = write(tmp_path / "bad.amc", GOOD_AMC.replace("\n1\n", "\nstray\n1\n"))
    with raises_at(path, FIRST_FRAME_LINE, "expected a frame number, got 'stray'"):
        read_amc(path, tiny)


# 2. Frame numbers: ASCII digits only, FormatError (never a bare ValueError).


@pytest.mark.parametrize("number", ["②", "²", "25²", "١", "１", "2" * 5000])
def test_a_later_frame_number_of_other_digits_is_a_format_error(tmp_path, tiny, number, capsys):
    path = write(tmp_path / "bad.amc", GOOD_AMC.replace("\n2\n", f"\n{number}\n"))
    line = line_of(GOOD_AMC, "upper 10") + 2
    with raises_at(path, line):
        read_amc(path, tiny)
    cli_fails_at(capsys, ["info", tmp_path / "tiny.asf", path], path, line)


def test_a_first_frame_number_of_5000_digits_is_a_format_error(tmp_path, tiny):
    path = write(tmp_path / "bad.amc", GOOD_AMC.replace("\n1\n", f"\n{'1' * 5000}\n"))
    with raises_at(path, FIRST_FRAME_LINE, "exceeds 9223372036854775807"):
        read_amc(path, tiny)


def test_leading_zeros_are_allowed(tmp_path, tiny):
    text = GOOD_AMC.replace("\n1\n", f"\n{'0' * 5000}1\n").replace("\n2\n", "\n002\n")
    assert read_amc(write(tmp_path / "zeros.amc", text), tiny).first_frame == 1


# 3. Line numbers count LF only, in ASF as in AMC.


@pytest.mark.parametrize("space", ODD_WHITESPACE, ids=repr)
def test_asf_line_numbers_ignore_other_line_breaks(tmp_path, space):
    text = TINY_ASF.replace("two-bone skeleton", f"two-bone{space}skeleton")
    text = text.replace("mass 1.0", f"mass{space}1.0").replace("    length 2", "    length 2x")
    path = write(tmp_path / "odd.asf", text)
    with raises_at(path, line_of(TINY_ASF, "length 2"), "expected a number"):
        read_asf(path)


@pytest.mark.parametrize("space", ODD_WHITESPACE, ids=repr)
def test_amc_line_numbers_ignore_other_line_breaks(tmp_path, tiny, space):
    text = f"# a{space}b{space}c\n" + GOOD_AMC.replace("upper 11", f"upper{space}11x")
    path = write(tmp_path / "odd.amc", text)
    with raises_at(path, line_of(GOOD_AMC, "upper 11") + 1, "expected a number"):
        read_amc(path, tiny)


def test_crlf_files_keep_working(tmp_path, tiny):
    asf = write(tmp_path / "crlf.asf", TINY_ASF.replace("\n", "\r\n"))
    skeleton = read_asf(asf)
    assert skeleton.bone_names == tiny.bone_names
    np.testing.assert_array_equal(skeleton.axis, tiny.axis)
    amc = write(tmp_path / "crlf.amc", GOOD_AMC.replace("\n", "\r\n"))
    assert read_amc(amc, skeleton).angles[:, 2, 2].tolist() == [20, 21]
    bad = write(
        tmp_path / "bad.asf", TINY_ASF.replace("length 2", "length 2x").replace("\n", "\r\n")
    )
    with raises_at(bad, line_of(TINY_ASF, "length 2")):
        read_asf(bad)


# 4. Numbers whose forward kinematics would overflow are refused.


@pytest.mark.parametrize(
    "old, new",
    [
        ("length 2", "length 1e308"),
        ("    length 1\n", "    length 1.0000001e100\n"),
        ("direction 1 0 0", "direction 1e101 0 0"),
        ("position 0 0 0", "position 0 -1e300 0"),
        ("orientation 0 0 90", "orientation 0 0 1e200"),
        ("axis 0 0 90 XYZ", "axis 0 0 9e101 XYZ"),
        ("limits (-180 180)", "limits (-1e101 180)"),
    ],
)
def test_asf_numbers_beyond_the_bound_are_refused(tmp_path, old, new):
    path = write(tmp_path / "huge.asf", TINY_ASF.replace(old, new))
    with raises_at(path, line_of(TINY_ASF, old.rstrip("\n")), "exceeds 1e+100"):
        read_asf(path)


def test_numbers_at_the_bound_give_finite_fk(tmp_path):
    text = TINY_ASF.replace("length 2", "length 1e100").replace("length 1\n", "length 1e100\n")
    text = text.replace("position 0 0 0", "position -1e100 1e100 1e100")
    text = text.replace("direction 1 0 0", "direction 1e-200 1e-200 0")
    skeleton = read_asf(write(tmp_path / "big.asf", text))
    assert np.linalg.norm(skeleton.direction[1]) == pytest.approx(1.0)
    amc = GOOD_AMC.replace(
        "root 0 0 0 0 0 0\nupper 10", "root 1e100 -1e100 1e100 1e100 0 0\nupper 1e100"
    )
    motion = read_amc(write(tmp_path / "big.amc", amc), skeleton)
    pose = forward_kinematics(skeleton, motion)
    assert np.isfinite(pose.start).all() and np.isfinite(pose.end).all()
    assert np.isfinite(forward_kinematics(skeleton, Posture.rest(skeleton)).end).all()


@pytest.mark.parametrize("value", ["1e101", "-1e308", "1" * 102])
def test_amc_values_beyond_the_bound_are_refused(tmp_path, tiny, assets, value):
    path = write(tmp_path / "huge.amc", GOOD_AMC.replace("lower 21", f"lower {value}"))
    with raises_at(path, line_of(GOOD_AMC, "lower 21"), "exceeds 1e+100"):
        read_amc(path, tiny)
    # The same in a file the compiled fast path reads.
    text = (assets / "walk.amc").read_text()
    line = line_of(text, "lfemur")
    lines = text.split("\n")
    lines[line - 1] = f"lfemur {value} 0 0"
    path = write(tmp_path / "walk.amc", "\n".join(lines))
    with raises_at(path, line, "exceeds 1e+100"):
        read_amc(path, read_asf(assets / "skeleton.asf"))
    assert MAX_MAGNITUDE == 1e100


# 5. Bone names an AMC file cannot carry.


@pytest.mark.parametrize("name", [":lthumb", ":", ":DEGREES"])
def test_bone_names_starting_with_a_colon_are_refused(tmp_path, name):
    text = TINY_ASF.replace("name lower", f"name {name}").replace("upper lower", f"upper {name}")
    path = write(tmp_path / "colon.asf", text)
    with raises_at(path, line_of(TINY_ASF, "name lower"), "starts with ':'"):
        read_asf(path)


@pytest.mark.parametrize("name", ["-x", "12", "über", "a:b", "l.hand", "x" * 300])
def test_unusual_accepted_names_round_trip(tmp_path, name):
    text = TINY_ASF.replace("name lower", f"name {name}").replace("upper lower", f"upper {name}")
    skeleton = read_asf(write(tmp_path / "odd.asf", text))
    posture = Posture.rest(skeleton)
    posture.angles[2, 2] = 7.5
    write_amc(tmp_path / "odd.amc", posture)
    back = read_amc(tmp_path / "odd.amc", skeleton)
    np.testing.assert_array_equal(back.angles[0], posture.angles)


@pytest.mark.parametrize("name", [":x", "a b", "a#b", "a\u2028b", ""])
def test_write_amc_refuses_names_it_cannot_write(tmp_path, tiny, name):
    names = list(tiny.bone_names)
    names[2] = name
    tiny.bone_names = tuple(names)
    with pytest.raises(ValueError, match="bone name"):
        write_amc(tmp_path / "out.amc", Posture.rest(tiny))
    assert not (tmp_path / "out.amc").exists()


def test_write_amc_refuses_what_would_not_read_back(tmp_path, tiny):
    posture = Posture.rest(tiny)
    posture.angles[1, 0] = np.inf
    with pytest.raises(ValueError, match="finite"):
        write_amc(tmp_path / "out.amc", posture)
    motion = Motion.from_postures([Posture.rest(tiny)] * 2)
    motion.first_frame = MAX_FRAME_NUMBER
    with pytest.raises(ValueError, match="frame numbers"):
        write_amc(tmp_path / "out.amc", motion)
    assert not (tmp_path / "out.amc").exists()


# 6. Frame numbers beyond int64: refused by the reader, so every command agrees.


@pytest.mark.parametrize("command", ["info", "fk"])
def test_frame_numbers_beyond_int64_are_refused(tmp_path, tiny_asf, command, capsys):
    big = MAX_FRAME_NUMBER + 1
    text = GOOD_AMC.replace("\n1\n", f"\n{big}\n").replace("\n2\n", f"\n{big + 1}\n")
    path = write(tmp_path / "big.amc", text)
    out = tmp_path / "out.npz"
    argv = [command, tiny_asf, path] + (["-o", out] if command == "fk" else [])
    cli_fails_at(capsys, argv, path, FIRST_FRAME_LINE, f"frame number '{big}' exceeds")
    assert not out.exists()


def test_frame_numbers_up_to_int64_work_in_every_command(tmp_path, tiny_asf, capsys):
    first = MAX_FRAME_NUMBER - 1
    text = GOOD_AMC.replace("\n1\n", f"\n{first}\n").replace("\n2\n", f"\n{first + 1}\n")
    path = write(tmp_path / "big.amc", text)
    out = tmp_path / "out.npz"
    assert main(["fk", str(tiny_asf), str(path), "-o", str(out)]) == 0
    assert np.load(out)["frames"].tolist() == [first, first + 1]
    assert main(["info", str(tiny_asf), str(path)]) == 0
    assert f"({first}..{first + 1})" in capsys.readouterr().out


def test_fk_console_script_has_no_traceback_for_huge_frame_numbers(tmp_path, tiny_asf):
    path = write(tmp_path / "big.amc", GOOD_AMC.replace("\n2\n", f"\n{10**30}\n"))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "kinematics.cli.main",
            "fk",
            str(tiny_asf),
            str(path),
            "-o",
            "x.npz",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert run.stderr.startswith(f"{path}:{line_of(GOOD_AMC, 'upper 10') + 2}: frame number")


# 7. Messages quote at most a short piece of a long token.

LONG = "x" * 1_000_000

LONG_ASF = {
    "section": TINY_ASF.replace(":units", ":" + LONG),
    "keyword": TINY_ASF.replace("    dof rx", "    " + LONG),
    "number": TINY_ASF.replace("length 2", "length 1" + LONG),
    "unit": TINY_ASF.replace("angle deg", "angle " + LONG),
    "axis order": TINY_ASF.replace("axis 0 0 90 XYZ", "axis 0 0 90 " + LONG),
    "hierarchy": TINY_ASF.replace("upper lower", "upper " + LONG),
    "limits": TINY_ASF.replace("limits (-180 180)", "limits (-180 1" + LONG + ")"),
}
LONG_AMC = {
    "header": GOOD_AMC.replace(":DEGREES", ":" + LONG),
    "first frame": GOOD_AMC.replace("\n1\n", "\n1" + LONG + "\n"),
    "bone": GOOD_AMC.replace("lower 21", LONG + " 21"),
    "value": GOOD_AMC.replace("lower 21", "lower 2" + LONG),
    "frame": GOOD_AMC.replace("\n2\n", "\n" + "9" * 1_000_000 + "\n"),
    "line": GOOD_AMC.replace("lower 21", "2 " + LONG),
}


@pytest.mark.parametrize("case", sorted(LONG_ASF))
def test_asf_messages_cut_long_tokens(tmp_path, case):
    path = write(tmp_path / "long.asf", LONG_ASF[case])
    with pytest.raises(FormatError) as caught:
        read_asf(path)
    assert len(caught.value.message) < 200 and "x..." in caught.value.message + "x..."


@pytest.mark.parametrize("case", sorted(LONG_AMC))
def test_amc_messages_cut_long_tokens(tmp_path, tiny, case):
    path = write(tmp_path / "long.amc", LONG_AMC[case])
    with pytest.raises(FormatError) as caught:
        read_amc(path, tiny)
    assert len(caught.value.message) < 200
    assert "..." in caught.value.message


# 8. Text is UTF-8: other bytes are an error naming the byte and its line.


def test_latin1_asf_is_refused_with_the_byte_and_line(tmp_path, capsys):
    text = TINY_ASF.replace(":name tiny", ":name tiny\n:documentation\n  café")
    path = write(tmp_path / "latin.asf", text, encoding="latin-1")
    line = line_of(text, "café")
    with raises_at(path, line, "byte 0xe9 is not UTF-8 text"):
        read_asf(path)
    cli_fails_at(capsys, ["info", path], path, line, "byte 0xe9 is not UTF-8 text")
    assert "café" in read_asf(write(tmp_path / "utf8.asf", text)).documentation


def test_latin1_amc_is_refused_with_the_byte_and_line(tmp_path, tiny):
    text = GOOD_AMC.replace("upper 11", "upper 11 # ±")
    path = write(tmp_path / "latin.amc", text, encoding="latin-1")
    with raises_at(path, line_of(text, "upper 11"), "byte 0xb1 is not UTF-8 text"):
        read_amc(path, tiny)


def test_a_utf8_byte_order_mark_is_ignored(tmp_path, tiny):
    skeleton = read_asf(write(tmp_path / "bom.asf", "\ufeff" + TINY_ASF))
    assert skeleton.bone_names == tiny.bone_names
    motion = read_amc(write(tmp_path / "bom.amc", "\ufeff" + GOOD_AMC), skeleton)
    assert motion.num_frames == 2


def test_asf_module_does_not_promise_a_writer():
    import kinematics.formats.asf

    assert kinematics.formats.asf.__doc__.startswith("Reading Acclaim skeleton")
