"""BVH reading: the compiled row scanner and the careful reader accept the same files alike."""

import numpy as np
import pytest

import kinematics as k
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
Frame Time: 0.0333333
"""


def write(tmp_path, rows, name="rows.bvh", end="\n"):
    """A BVH with 6 channels and the given row texts; returns its path."""
    path = tmp_path / name
    path.write_bytes((HEAD.replace("{frames}", str(len(rows))) + "\n".join(rows) + end).encode())
    return path


def read_both(path, monkeypatch):
    """``read_bvh`` as is, and with the compiled scanner turned off (the careful reader)."""
    fast = k.read_bvh(path)
    with monkeypatch.context() as patch:
        patch.setattr(bvh, "_fast_rows", lambda *arguments: None)
        careful = k.read_bvh(path)
    return fast, careful


GOOD_ROWS = {
    "long mantissas": ["0.1234567890123456789 1 2 3 4 5", "123456789012345678901 0 0 0 0 0.5"],
    "exponents": ["1e-5 -2.5E+3 1e22 1e23 4.9e-324 1E0", "-0 +7 .5 5. -.25e1 0e999999"],
    "limits of magnitude": ["1e100 -1e100 1E+100 0.1e101 -10e99 0", "0 0 0 0 0 0"],
    "blanks": ["1\t2\r 3 4 5 6  \r", "\x0c3\x0b4\x0c5\x0c6\x0c1\x0c2", "0\x1c1\x1d2\x1e3\x1f4 5"],
    "inexact row": ["0.30000000000000004 1 2 3 4 5.000000000000000000001", "1 2 3 4 5 6"],
}


@pytest.mark.parametrize("case", sorted(GOOD_ROWS))
@pytest.mark.parametrize("end", ["\n", "", "\n\n  \n"])
def test_fast_and_careful_readers_agree(tmp_path, monkeypatch, case, end):
    rows = GOOD_ROWS[case]
    path = write(tmp_path, rows, end=end)
    (skeleton, fast), (_, careful) = read_both(path, monkeypatch)
    expected = np.array([[float(t) for t in row.split()] for row in rows])
    arm = skeleton.bone_index("Arm")
    assert fast.num_frames == len(rows)
    for motion in (fast, careful):
        np.testing.assert_array_equal(motion.translation[:, 0], expected[:, :3])
        np.testing.assert_array_equal(motion.angles[:, arm, [2, 0, 1]], expected[:, 3:])


def test_blank_lines_between_rows_are_skipped_alike(tmp_path, monkeypatch):
    path = write(tmp_path, ["1 2 3 4 5 6", "", "  \t", "6 5 4 3 2 1"])
    path.write_bytes(path.read_bytes().replace(b"Frames: 4", b"Frames: 2"))
    (_, fast), (_, careful) = read_both(path, monkeypatch)
    assert fast.num_frames == careful.num_frames == 2
    np.testing.assert_array_equal(fast.angles, careful.angles)


BAD_TOKENS = {
    "1e101": "exceeds 1e+100 in magnitude",
    "-1.5e300": "exceeds 1e+100 in magnitude",
    "1e400": "must be finite",
    "nan": "must be finite",
    "inf": "must be finite",
    "1\x012": "expected a number",
    "0x10": "expected a number",
    "1_0": "expected a number",
    "\uff11": "expected a number",
    "1e": "expected a number",
    "--1": "expected a number",
    ".": "expected a number",
}


@pytest.mark.parametrize("token", sorted(BAD_TOKENS))
def test_both_readers_reject_the_same_numbers(tmp_path, monkeypatch, token):
    path = write(tmp_path, ["1 2 3 4 5 6", f"1 2 3 4 {token} 6", "1 2 3 4 5 6"])
    messages = []
    for scanner in (True, False):
        with monkeypatch.context() as patch:
            if not scanner:
                patch.setattr(bvh, "_fast_rows", lambda *arguments: None)
            with pytest.raises(k.FormatError) as caught:
                k.read_bvh(path)
        messages.append(str(caught.value))
    assert messages[0] == messages[1]
    assert BAD_TOKENS[token] in messages[0]
    assert messages[0].startswith(f"{path}:20: ")


def test_a_byte_that_is_not_utf8_in_the_rows_is_located(tmp_path):
    path = write(tmp_path, ["1 2 3 4 5 6", "1 2 3 4 5 6"])
    path.write_bytes(path.read_bytes()[:-3] + b"\xe9\n")
    with pytest.raises(k.FormatError, match=r":20: byte 0xe9 is not UTF-8"):
        k.read_bvh(path)
