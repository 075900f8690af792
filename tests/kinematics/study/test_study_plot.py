"""The study figure: written in the format asked for, the expected size, every series visible."""

import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from kinematics.study.plot import PLOT_FORMATS, draw_study

CURVES = {step: 3.0 * (1.0 - step) ** np.arange(60) for step in (0.05, 0.1, 0.2, 0.5)}
SAME = [(1e-4, 104.0), (1e-3, 81.0), (1e-2, 59.0)]
SERIES = {"pinv": SAME, "dls": SAME, "sdls": SAME, "ccd": [(1e-4, 900.0), (1e-3, 600.0)]}
COLOURS = [to_rgb(f"C{i}") for i in range(4)]
"""matplotlib's first colours, those of the first four series of a panel."""


def pixels_of(image: np.ndarray, colour, tolerance: float = 40.0) -> np.ndarray:
    """Mask of the pixels within ``tolerance`` (0-255 per channel) of ``colour``."""
    return np.abs(image - 255.0 * np.asarray(colour)).max(axis=-1) < tolerance


def test_png_has_the_size_and_every_series_is_visible(tmp_path):
    path = tmp_path / "study.png"
    draw_study(path, CURVES, SERIES, "chain a:b", epsilon=1e-3)
    image = Image.open(path)
    assert image.format == "PNG" and image.size == (1100, 460)
    rgb = np.asarray(image.convert("RGB")).astype(float)
    assert (rgb.min(axis=-1) < 128).mean() > 0.01, "not blank"
    left, right = rgb[:, :550], rgb[:, 550:]
    for colour in COLOURS:
        assert pixels_of(left, colour).sum() > 50, colour
        # pinv, dls and sdls have equal values: each must still show
        assert pixels_of(right, colour).sum() > 50, colour
    assert [p.name for p in tmp_path.iterdir()] == ["study.png"]


def test_one_epsilon_gives_visible_markers(tmp_path):
    path = tmp_path / "one.png"
    series = {"pinv": [(1e-3, 81.0)], "dls": [(1e-3, 81.0)], "ccd": [(1e-3, 599.0)]}
    draw_study(path, CURVES, series, "one epsilon")
    right = np.asarray(Image.open(path).convert("RGB")).astype(float)[:, 600:]
    for colour in COLOURS[:3]:
        assert pixels_of(right, colour).sum() > 40, colour


@pytest.mark.parametrize("extension", PLOT_FORMATS)
def test_each_format_is_written_as_itself(tmp_path, extension):
    path = tmp_path / f"study{extension}"
    draw_study(path, CURVES, SERIES, "formats")
    data = path.read_bytes()
    if extension == ".png":
        assert data.startswith(b"\x89PNG\r\n\x1a\n")
    elif extension == ".pdf":
        assert data.startswith(b"%PDF") and b"/MediaBox [ 0 0 792 331.2 ]" in data
    else:
        root = ElementTree.fromstring(data)
        assert root.tag.endswith("svg") and root.get("width") == "792pt"
        assert len(root.findall(".//{http://www.w3.org/2000/svg}path")) > 20


def test_empty_panels_say_so_and_unknown_formats_are_refused(tmp_path):
    draw_study(tmp_path / "empty.png", {}, {}, "")
    assert Image.open(tmp_path / "empty.png").size == (1100, 460)
    with pytest.raises(ValueError, match=r"\.png, \.pdf, \.svg"):
        draw_study(tmp_path / "plot.txt", CURVES, SERIES)
    assert not (tmp_path / "plot.txt").exists()
