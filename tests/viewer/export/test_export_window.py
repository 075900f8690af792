"""Export from the real window under Xvfb: the Files panel's form, progress in the trace, Cancel."""

from __future__ import annotations

import shutil
from pathlib import Path

import imageio_ffmpeg
import pytest
from xwindow import (
    after_frames,
    click,
    latest_when,
    launch_viewer,
    xdotool,
)

ASSETS = Path(__file__).resolve().parents[3] / "assets"
FILES = ("skeleton.asf", "walk.amc")


@pytest.fixture
def viewer(display, tmp_path):
    """The viewer on copies of the bundled skeleton and walk (exports go beside them)."""
    for name in FILES:
        shutil.copy(ASSETS / name, tmp_path / name)
    trace = tmp_path / "trace.jsonl"
    command = ["--size", "1280x800", "--paused", *(str(tmp_path / name) for name in FILES)]
    process, window = launch_viewer(display, trace, command, tmp_path)
    yield process, trace, window
    if process.poll() is None:
        process.kill()
        process.wait()


def files_message(record: dict) -> str:
    return record["messages"].get("files", "")


def left_files(folder: Path) -> list[str]:
    """Everything in ``folder`` but the viewer's inputs and trace (temporary files included)."""
    return sorted(p.name for p in folder.iterdir() if p.name not in (*FILES, "trace.jsonl"))


def test_export_from_the_panel_shows_progress_cancels_and_completes(viewer, display, tmp_path):
    process, trace, window = viewer
    record = latest_when(trace, lambda r: "export_video" in r["widgets"], "the Files panel")
    click(display, window, record["widgets"]["export_video"])
    form = after_frames(trace, lambda r: "export_start" in r["widgets"], "the export form")
    assert {"export_mp4", "export_gif", "export_png", "export_frames"} <= set(form["widgets"])

    click(display, window, form["widgets"]["export_start"])
    running = after_frames(
        trace,
        lambda r: "exporting frame" in files_message(r) and "export_cancel" in r["widgets"],
        "progress in the trace",
    )
    assert "of 360" in files_message(running) and "s left" in files_message(running)
    assert not running["playing"], "the export plays its own copy; the window stays paused"
    click(display, window, running["widgets"]["export_cancel"])
    cancelled = after_frames(trace, lambda r: "cancelled" in files_message(r), "the cancel")
    assert "walk.mp4 was not written" in files_message(cancelled)
    assert left_files(tmp_path) == [], "a cancelled export leaves no file"

    # Export frames 301 to 360 only: type the first frame into the range.
    form = latest_when(trace, lambda r: "export_start" in r["widgets"], "the form again")
    x, y, width, height = form["widgets"]["export_frames"]
    click(display, window, [x, y, width / 4, height])
    xdotool(display, "key", "ctrl+a")
    xdotool(display, "type", "301")
    xdotool(display, "key", "Return")
    form = latest_when(trace, lambda r: "export_start" in r["widgets"], "the range typed")
    click(display, window, form["widgets"]["export_start"])
    done = after_frames(trace, lambda r: "saved" in files_message(r), "the export to finish")
    assert str(tmp_path / "walk.mp4") in files_message(done) and "60 frames" in files_message(done)
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "walk.mp4"))
    meta = next(reader)
    assert meta["size"] == (1280, 720) and meta["fps"] == 120 and sum(1 for _ in reader) == 60
    assert left_files(tmp_path) == ["walk.mp4"]
    xdotool(display, "key", "Escape")
    assert process.wait(timeout=60) == 0
