"""The compiled AMC scanner converts numbers exactly as Python's float does."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kinematics.formats.amc_scan import IRREGULAR, POWERS_OF_TEN, scan_frames

FORMATS = ["{!r}", "{:.6g}", "{:.3e}", "{:+.4f}", "{:.15g}", "{:.17g}", "{:.0f}", "{:E}"]


def scan(text, names, counts):
    data = np.frombuffer(text.encode(), dtype=np.uint8)
    encoded = [n.encode() for n in names]
    width = sum(counts)
    values = np.empty((8, width))
    numbers = np.empty(8, dtype=np.int64)
    fallback = np.empty((8 * width, 3), dtype=np.int64)
    frames, pending = scan_frames(
        data,
        np.frombuffer(b"".join(encoded), dtype=np.uint8),
        np.cumsum([0] + [len(n) for n in encoded]),
        np.array(counts),
        np.cumsum([0] + counts[:-1]),
        values,
        numbers,
        fallback,
        POWERS_OF_TEN,
    )
    flat = values.reshape(-1)
    for begin, stop, index in fallback[:pending].tolist():
        flat[index] = float(data[begin:stop].tobytes())
    return frames, values[: max(frames, 0)], numbers[: max(frames, 0)]


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=300)
@given(
    numbers=st.lists(finite, min_size=4, max_size=4),
    formats=st.lists(st.sampled_from(FORMATS), min_size=4, max_size=4),
)
def test_numbers_convert_like_python_float(numbers, formats):
    tokens = [f.format(x) for f, x in zip(formats, numbers, strict=True)]
    text = f"7\nroot {tokens[0]} {tokens[1]}\r\narm\t{tokens[2]}  {tokens[3]} \n"
    frames, values, frame_numbers = scan(text, ["root", "arm"], [2, 2])
    assert frames == 1 and frame_numbers.tolist() == [7]
    expected = np.array([float(t) for t in tokens])
    np.testing.assert_array_equal(values[0], expected)
    assert (np.signbit(values[0]) == np.signbit(expected)).all()


def test_short_forms_and_exponents():
    text = "1\nb .5 5. -0 +2e3 1E-05 -6.12195e-015\n"
    frames, values, _ = scan(text, ["b"], [6])
    assert frames == 1
    assert values[0].tolist() == [0.5, 5.0, -0.0, 2000.0, 1e-05, -6.12195e-15]


def test_irregular_input_is_refused():
    names, counts = ["root", "arm"], [1, 1]
    for text in [
        "1\narm 1\nroot 2\n",  # bones in another order
        "1\nroot 1 2\narm 3\n",  # too many values
        "1\nroot\narm 3\n",  # too few values
        "1\nroot nan\narm 3\n",  # not a number
        "1\nroot 1.5x\narm 3\n",  # trailing garbage
        "1\nroot 1\n",  # truncated frame
        "1\nroot 1\narm 2\n# comment\n2\nroot 1\narm 2\n",  # comment between frames
        "1\nroots 1\narm 2\n",  # a longer name
        "1 2\nroot 1\narm 2\n",  # not a frame number line
    ]:
        assert scan(text, names, counts)[0] == IRREGULAR, text


def test_several_frames_and_blank_lines():
    text = "3\nroot 1\narm 2\n\n4\nroot 3\narm 4\n\n"
    frames, values, numbers = scan(text, ["root", "arm"], [1, 1])
    assert frames == 2 and numbers.tolist() == [3, 4]
    assert values.tolist() == [[1, 2], [3, 4]]
