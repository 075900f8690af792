"""Every class of bad input gets ``FILE:LINE: message`` (and exit status 2 from the CLI)."""

import re
import subprocess
import sys

import pytest
from conftest import TINY_ASF

from kinematics import FormatError, read_amc, read_asf
from kinematics.cli.main import main

GOOD_AMC = """:FULLY-SPECIFIED
:DEGREES
1
root 0 0 0 0 0 0
upper 10
lower 20
2
root 0 0 0 0 0 0
upper 11
lower 21
"""


def lines_of(text):
    return text.split("\n")


def replace_line(text, number, new):
    lines = lines_of(text)
    lines[number - 1] = new
    return "\n".join(lines)


def asf_line(fragment):
    """1-based line of the tiny ASF holding ``fragment``."""
    return next(i for i, line in enumerate(lines_of(TINY_ASF), 1) if fragment in line)


ASF_CASES = {
    "non-number": (
        replace_line(TINY_ASF, asf_line("length 2"), "    length two"),
        asf_line("length 2"),
        "expected a number",
    ),
    "nan": (
        replace_line(TINY_ASF, asf_line("direction 1 0 0"), "    direction 1 nan 0"),
        asf_line("direction 1 0 0"),
        "must be finite",
    ),
    "infinite length": (
        replace_line(TINY_ASF, asf_line("length 2"), "    length inf"),
        asf_line("length 2"),
        "must be finite",
    ),
    "truncated": (
        "\n".join(lines_of(TINY_ASF)[: asf_line("direction 1 0 0")]),
        asf_line("begin") + 0,
        "not closed",
    ),
    "unknown bone in hierarchy": (
        TINY_ASF.replace("upper lower", "upper hand"),
        asf_line("upper lower"),
        "unknown bone 'hand'",
    ),
    "two parents": (
        TINY_ASF.replace("upper lower\n", "upper lower\n    root lower\n"),
        asf_line("upper lower") + 1,
        "two parents",
    ),
    "self cycle": (
        TINY_ASF.replace("upper lower", "lower lower"),
        asf_line("upper lower"),
        "cycle: lower -> lower",
    ),
    "cycle": (
        TINY_ASF.replace("    root upper\n    upper lower", "    upper lower\n    lower upper"),
        asf_line("upper lower") - 1,
        "cycle",
    ),
    "limits count": (
        TINY_ASF.replace("limits (-180 180)", "limits (-180 180) (0 1)"),
        asf_line("limits (-180 180)"),
        "1 dofs but 2 limits",
    ),
    "bad limits": (
        TINY_ASF.replace("limits (-180 180)", "limits -180 180"),
        asf_line("limits (-180 180)"),
        "'(lo hi)' pairs",
    ),
    "unknown dof": (TINY_ASF.replace("dof rx", "dof rq"), asf_line("dof rx"), "unknown dof"),
    "unknown section": (
        TINY_ASF.replace(":units", ":unitz"),
        asf_line(":units"),
        "section keyword",
    ),
    "missing length": (
        TINY_ASF.replace("    length 1\n", ""),
        asf_line("name lower") - 2,
        "no 'length' line",
    ),
    "binary": ("\x00\x01garbage" + TINY_ASF, 1, "binary data"),
}

AMC_CASES = {
    "truncated frame": (
        "\n".join(lines_of(GOOD_AMC)[:9]),
        7,
        "frame 2 has no values for bone 'lower'",
    ),
    "truncated line": (
        GOOD_AMC.replace("root 0 0 0 0 0 0\nupper 11", "root 0 0 0\nupper 11"),
        8,
        "needs 6 values, got 3",
    ),
    "non-number": (GOOD_AMC.replace("upper 11", "upper eleven"), 9, "expected a number"),
    "unknown bone": (GOOD_AMC.replace("lower 21", "hand 21"), 10, "unknown bone 'hand'"),
    "too many values": (GOOD_AMC.replace("upper 10", "upper 10 12"), 5, "needs 1 values, got 2"),
    "compensating counts": (
        GOOD_AMC.replace("upper 10\nlower 20", "upper 10 12\nlower"),
        5,
        "needs 1 values, got 2",
    ),
    "nan": (GOOD_AMC.replace("upper 11", "upper nan"), 9, "must be finite"),
    "infinite": (GOOD_AMC.replace("lower 20", "lower -inf"), 6, "must be finite"),
    "frame order": (GOOD_AMC.replace("\n2\n", "\n3\n"), 7, "out of sequence"),
    "duplicate bone": (GOOD_AMC.replace("lower 20", "upper 20"), 6, "appears twice"),
    "bad header": (GOOD_AMC.replace(":DEGREES", ":DEGREEZ"), 2, "unknown AMC header"),
    "no frames": (":FULLY-SPECIFIED\n:DEGREES\n", None, "no frames"),
    "binary": (GOOD_AMC[:20] + "\x00\xff\xfe" + GOOD_AMC[20:], 2, "binary data"),
    "latin garbage": ("\xff\xfe\xfd" * 50, 1, "byte 0xff is not UTF-8 text"),
    "latin-1 comment": (GOOD_AMC.replace("1\nroot", "# caf\xe9\n1\nroot"), 3, "byte 0xe9"),
}


def expect(path, line, message):
    where = re.escape(f"{path}:{line}:") if line else re.escape(f"{path}:")
    return where + ".*" + re.escape(message)


def write(path, text):
    path.write_bytes(text.encode("latin-1"))
    return path


@pytest.mark.parametrize("case", sorted(ASF_CASES))
def test_bad_asf(tmp_path, case, capsys):
    text, line, message = ASF_CASES[case]
    path = write(tmp_path / "bad.asf", text)
    with pytest.raises(FormatError, match=expect(path, line, message)):
        read_asf(path)
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert re.match(expect(path, line, message), err) and "Traceback" not in err


@pytest.mark.parametrize("case", sorted(AMC_CASES))
def test_bad_amc(tiny_asf, tmp_path, case, capsys):
    text, line, message = AMC_CASES[case]
    path = write(tmp_path / "bad.amc", text)
    skeleton = read_asf(tiny_asf)
    with pytest.raises(FormatError, match=expect(path, line, message)):
        read_amc(path, skeleton)
    assert main(["fk", str(tiny_asf), str(path), "-o", str(tmp_path / "out.npz")]) == 2
    err = capsys.readouterr().err
    assert re.match(expect(path, line, message), err) and "Traceback" not in err
    assert not (tmp_path / "out.npz").exists()


def test_good_amc_parses(tiny_asf, tmp_path):
    motion = read_amc(write(tmp_path / "good.amc", GOOD_AMC), read_asf(tiny_asf))
    assert motion.angles[:, 1, 0].tolist() == [10, 11]


@pytest.mark.parametrize("content", ["", "   \n\n", "# only a comment\n"])
def test_empty_files(tmp_path, tiny_asf, content):
    path = write(tmp_path / "empty.asf", content)
    with pytest.raises(FormatError, match=re.escape(f"{path}:") + ".*(empty|no content)"):
        read_asf(path)
    path = write(tmp_path / "empty.amc", content)
    with pytest.raises(FormatError, match=re.escape(f"{path}:") + ".*(empty|no frames)"):
        read_amc(path, read_asf(tiny_asf))


def test_missing_file(tmp_path):
    with pytest.raises(FormatError, match="cannot read file"):
        read_asf(tmp_path / "absent.asf")


def test_console_script_reports_without_traceback(tmp_path):
    path = write(tmp_path / "bad.asf", ASF_CASES["non-number"][0])
    run = subprocess.run(
        [sys.executable, "-m", "kinematics.cli.main", "info", str(path)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert run.stderr.startswith(f"{path}:{asf_line('length 2')}: expected a number")
    assert "Traceback" not in run.stderr
