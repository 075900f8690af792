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

Then a GIF export as the window runs it (:class:`viewer.export.job.ExportRunner`
advanced once per window frame, on an offscreen context): every frame of
``01_01.amc`` (``../shared/mocap``, 573 frames at the GIF's 25 fps) at
1280x720, or the bundled walk when that file is absent. It reports the
longest window frame (one ``advance`` call) while frames are written and
while the file is finished, and the process's resident memory before the
export and at most during it.

Usage: ``python benchmarks/bench_export.py [--window-only]``
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from timing import SAMPLE_DATA  # noqa: E402

from kinematics.core.frame_range import FrameRange  # noqa: E402
from viewer.app import initial_state  # noqa: E402
from viewer.export.job import Export, ExportRunner, settings_for  # noqa: E402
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


def resident_mb() -> float:
    """The process's resident memory now, MB (``VmRSS`` of ``/proc/self/status``)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class WindowContext:
    """A standalone context standing in for the window's: with a ``screen`` to go back to."""

    def __init__(self, ctx):
        self._ctx = ctx
        self.screen = ctx.simple_framebuffer((16, 16))

    def __getattr__(self, name):
        return getattr(self._ctx, name)


def window_gif_export(size: tuple[int, int] = (1280, 720)) -> None:
    """A GIF export advanced once per window frame: the longest frames and the memory."""
    mocap = [SAMPLE_DATA / "01.asf", SAMPLE_DATA / "01_01.amc"]
    files = mocap if all(path.exists() for path in mocap) else FILES
    state = initial_state(files)
    state.playback.playing = False
    frame_camera(state)
    view = OffscreenView(size, samples=0)  # its context stands in for the window's
    runner = ExportRunner(WindowContext(view.ctx))
    with tempfile.TemporaryDirectory() as folder:
        controls = state.export
        controls.path = str(Path(folder) / "out.gif")
        controls.frames = [state.first_frame(), state.last_frame()]
        controls.size, controls.fps = list(size), 0.0
        start = True  # the panel's Export, carried out in the first frame
        before = resident_mb()
        most, writing, finishing, frames = before, 0.0, 0.0, 0
        while True:
            began = time.perf_counter()
            runner.advance(state, start=start)
            start = False
            seconds = time.perf_counter() - began
            most = max(most, resident_mb())
            if not runner.running:
                finishing = max(finishing, seconds)
                break
            if runner.job.finished:
                finishing = max(finishing, seconds)
            elif frames:  # the first also sets up the offscreen view and its shaders
                writing = max(writing, seconds)
            frames += 1
        written = Path(controls.path).stat().st_size / 1e6
    view.release()
    shown = f"{files[-1].name}, {size[0]}x{size[1]}, {frames} window frames"
    print(f"\nGIF export in the window: {shown}")
    print(f"  longest window frame writing frames   {writing * 1000:8.0f} ms")
    print(f"  longest window frame finishing        {finishing * 1000:8.0f} ms")
    print(f"  resident memory before / most during  {before:8.0f} / {most:.0f} MB")
    print(f"  file                                  {written:8.1f} MB")
    print(f"  {state.messages['files'].text}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--window-only", action="store_true", help="only the window's GIF export")
    if parser.parse_args().window_only:
        window_gif_export()
        return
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
    window_gif_export()


if __name__ == "__main__":
    main()
