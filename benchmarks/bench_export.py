"""Export speed: frames per second of MP4 and GIF export beside the render-only rate.

For each size (1280x720, 640x360), as medians over runs of FRAMES frames of
the bundled walk (no MSAA, as on llvmpipe by default):

- render only: the headless screenshot path per frame (posture, FK, draw,
  read the pixels back), the baseline;
- MP4: the same frames through :class:`viewer.export.job.Export` into H.264
  (ffmpeg in its own process), until the file is in place;
- GIF: FRAMES frames at 50 fps (a wider range of the motion) into an
  animated GIF (quantized to one palette), 640x360 only.

The difference between render-only and export is the encoding overhead.

Usage: ``python benchmarks/bench_export.py``
"""

from __future__ import annotations

import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from kinematics.core.frame_range import FrameRange  # noqa: E402
from viewer.app import initial_state  # noqa: E402
from viewer.export.job import Export, settings_for  # noqa: E402
from viewer.render.frame import frame_camera  # noqa: E402
from viewer.render.headless import OffscreenView  # noqa: E402

FILES = [ROOT / "assets" / "skeleton.asf", ROOT / "assets" / "walk.amc"]
SIZES = [(1280, 720), (640, 360)]
FRAMES = 120
RUNS = 3
TARGET_FPS = 30  # at 640x360 on the development machine (llvmpipe, 2 cores)


def scene():
    state = initial_state(FILES)
    state.playback.playing = False
    frame_camera(state)
    return state


def render_only(view: OffscreenView) -> float:
    """Frames per second of rendering and reading back FRAMES frames."""
    state = scene()
    began = time.perf_counter()
    for index in range(FRAMES):
        state.playback.seek(index, state.num_frames())
        view.render(state)
    return FRAMES / (time.perf_counter() - began)


def export(view: OffscreenView, name: str, fps: float) -> float:
    """Frames per second of exporting FRAMES frames at ``fps`` to ``name``, file finished."""
    state = scene()
    last = 1 + math.ceil((FRAMES - 1) * state.frame_rate() / fps)
    with tempfile.TemporaryDirectory() as folder:
        settings = settings_for(state, Path(folder) / name, view.size, FrameRange(1, last), fps)
        began = time.perf_counter()
        job = Export(state, settings, view)
        while not job.finished:
            job.step()
        job.finish()
        return job.progress.done / (time.perf_counter() - began)


def main() -> None:
    print(f"export of {FRAMES} frames of walk.amc, frames per second (median of {RUNS} runs)")
    print(f"  {'size':<10}{'render only':>12}{'MP4':>8}{'GIF':>8}")
    for size in SIZES:
        view = OffscreenView(size, samples=0)
        try:
            render_only(view)  # warm up: shaders, numba, ffmpeg on disk
            rows = {"render": [], "mp4": [], "gif": []}
            for _ in range(RUNS):
                rows["render"].append(render_only(view))
                rows["mp4"].append(export(view, "out.mp4", 120.0))
                if size == (640, 360):
                    rows["gif"].append(export(view, "out.gif", 50.0))
        finally:
            view.release()
        render, mp4 = statistics.median(rows["render"]), statistics.median(rows["mp4"])
        gif = f"{statistics.median(rows['gif']):8.0f}" if rows["gif"] else f"{'-':>8}"
        print(f"  {size[0]}x{size[1]:<5}{render:12.0f}{mp4:8.0f}{gif}")
    print(f"  target: MP4 at 640x360 at least {TARGET_FPS} fps")


if __name__ == "__main__":
    main()
