"""Frame time of the viewer's renderer at 1280x720 offscreen, and startup time.

Prints, as medians over frames and runs:

- CPU per frame: the shown frame's posture, forward kinematics and the
  instance buffer writes;
- GPU per frame: submitting the draw calls and waiting for them to finish
  (on Mesa llvmpipe the "GPU" is the CPU too), without and with 4x MSAA;
- the same frame split into the renderer's passes (``Renderer.passes``), each
  timed alone between two ``glFinish`` (so their sum is a little more than
  the whole frame, which overlaps them);
- startup to the first frame: ``kinematics-viewer --headless --screenshot``
  as a fresh process, the in-process steps of it, and (when Xvfb is
  installed) the real window on a private Xvfb server up to its first
  traced frame.

The baseline is the renderer before the single-pass floor and planar shadow
(commit bc00824, shadow map and separate floor and sky passes), measured with
this script's pass split on the same machine: BASELINE_MS below.

Usage: ``python benchmarks/bench_render.py [SKELETON.asf MOTION.amc]``; the
CMU sample walk (``KINEMATICS_SAMPLE_DATA`` or ``../shared/mocap``) by default.
"""

from __future__ import annotations

import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SAMPLE_DATA = Path(os.environ.get("KINEMATICS_SAMPLE_DATA", REPO.parent / "shared" / "mocap"))
SIZE = (1280, 720)
FRAMES = 100
RUNS = 5
# Median ms per pass at 1280x720 without MSAA on the development machine's llvmpipe
# (2 cores), renderer of commit bc00824, and its whole frame (GPU part).
BASELINE_MS = {
    "shadow map": 2.41,
    "clear": 0.58,
    "bones": 1.11,
    "joints": 1.30,
    "floor": 3.94,
    "sky": 1.21,
    "blit": 0.28,
    "whole frame": 10.54,
}


def startup_seconds(files: list[Path]) -> float:
    """Wall time of one headless screenshot run in a new Python process."""
    with tempfile.TemporaryDirectory() as directory:
        out = Path(directory) / "first.png"
        command = [sys.executable, "-m", "viewer", "--headless", "--screenshot", str(out)]
        command += ["--size", f"{SIZE[0]}x{SIZE[1]}", *map(str, files)]
        began = time.perf_counter()
        subprocess.run(command, cwd=REPO, check=True)
        return time.perf_counter() - began


def window_startup_seconds(files: list[Path]) -> float | None:
    """Seconds from starting the windowed viewer on Xvfb to its first traced frame."""
    if not shutil.which("Xvfb"):
        return None
    number = random.choice([n for n in range(99, 600) if not Path(f"/tmp/.X{n}-lock").exists()])
    server = subprocess.Popen(
        ["Xvfb", f":{number}", "-screen", "0", "1280x800x24"], stderr=subprocess.DEVNULL
    )
    try:
        while not Path(f"/tmp/.X11-unix/X{number}").exists():
            time.sleep(0.05)
        with tempfile.TemporaryDirectory() as directory:
            trace = Path(directory) / "trace.jsonl"
            command = [sys.executable, "-m", "viewer", "--trace", str(trace), *map(str, files)]
            env = {**os.environ, "DISPLAY": f":{number}", "PYTHONPATH": str(REPO)}
            began = time.perf_counter()
            viewer = subprocess.Popen(command, cwd=REPO, env=env)
            while not (trace.exists() and trace.read_text().strip()) and viewer.poll() is None:
                time.sleep(0.01)
            elapsed = time.perf_counter() - began
            viewer.terminate()
            viewer.wait()
            return elapsed
    finally:
        server.terminate()
        server.wait()


def frame_times(view, state) -> tuple[float, float]:
    """Median CPU and GPU milliseconds per frame over RUNS runs of FRAMES frames."""
    from viewer.frame import current_points, upload_points

    renderer, target, count = view.renderer, view.target, state.num_frames()
    cpu_runs, gpu_runs = [], []
    for _ in range(RUNS):
        cpu, gpu = [], []
        for frame in range(FRAMES):
            state.playback.seek(frame % count, count)
            t0 = time.perf_counter()
            upload_points(renderer, state, current_points(state))
            t1 = time.perf_counter()
            renderer.render(state.camera, target, state.display)
            view.ctx.finish()
            t2 = time.perf_counter()
            cpu.append(t1 - t0)
            gpu.append(t2 - t1)
        cpu_runs.append(statistics.median(cpu))
        gpu_runs.append(statistics.median(gpu))
    return statistics.median(cpu_runs) * 1000, statistics.median(gpu_runs) * 1000


def pass_times(view, state) -> dict[str, float]:
    """Median milliseconds of each renderer pass over RUNS x FRAMES frames."""
    from viewer.frame import current_pose, upload_pose

    renderer, ctx, count = view.renderer, view.ctx, state.num_frames()
    times: dict[str, list[float]] = {}
    for frame in range(RUNS * FRAMES):
        state.playback.seek(frame % count, count)
        upload_pose(renderer, state, current_pose(state))
        ctx.finish()
        for name, draw in renderer.passes(state.camera, view.target, state.display):
            began = time.perf_counter()
            draw()
            ctx.finish()
            times.setdefault(name, []).append(time.perf_counter() - began)
    return {name: statistics.median(t) * 1000 for name, t in times.items()}


def main() -> None:
    files = [Path(a) for a in sys.argv[1:]] or [
        SAMPLE_DATA / "skeleton.asf",
        SAMPLE_DATA / "walk.amc",
    ]
    sys.path.insert(0, str(REPO))
    began = time.perf_counter()
    from viewer.frame import frame_camera
    from viewer.headless import OffscreenView, create_offscreen_context
    from viewer.scene import load_files
    from viewer.state import ViewerState

    imported = time.perf_counter()
    ctx = create_offscreen_context()
    view = OffscreenView(SIZE, ctx)
    ctx.finish()
    context_ready = time.perf_counter()
    state = ViewerState()
    state.open(load_files(files, None), "bench")
    frame_camera(state)
    loaded = time.perf_counter()
    view.render(state)
    first_frame = time.perf_counter()

    bones = state.scene.skeleton.num_bones
    print(
        f"renderer: {ctx.info['GL_RENDERER']}, {SIZE[0]}x{SIZE[1]}, {bones} bones, "
        f"median over {RUNS} runs x {FRAMES} frames"
    )
    baseline = BASELINE_MS["whole frame"]
    for samples in (view.renderer.samples, 4):
        measured = view if samples == view.renderer.samples else OffscreenView(SIZE, ctx, samples)
        cpu_ms, gpu_ms = frame_times(measured, state)
        total = cpu_ms + gpu_ms
        print(
            f"  {samples}x MSAA: CPU (posture + FK + buffer writes) {cpu_ms:6.3f} ms,"
            f" GPU (submit + finish) {gpu_ms:6.2f} ms, total {total:6.2f} ms"
            f" = {1000 / total:.0f} fps"
        )
        print(
            f"    passes, each between two glFinish (baseline bc00824, 0x MSAA:"
            f" {baseline:.2f} ms = {1000 / baseline:.0f} fps):"
        )
        measured_passes = pass_times(measured, state)
        rows = max(len(measured_passes), len(BASELINE_MS) - 1)
        now_rows = list(measured_passes.items())
        before_rows = [item for item in BASELINE_MS.items() if item[0] != "whole frame"]
        for row in range(rows):
            now = (
                f"{now_rows[row][0]:>14} {now_rows[row][1]:6.2f} ms" if row < len(now_rows) else ""
            )
            before = (
                f"{before_rows[row][0]:>14} {before_rows[row][1]:6.2f} ms"
                if row < len(before_rows)
                else ""
            )
            print(f"      {now:<26} | {before}")
        print(f"      {'sum':>14} {sum(measured_passes.values()):6.2f} ms{'':8}|")
    print(
        f"startup in process: imports {imported - began:.3f} s, EGL context + programs"
        f" {context_ready - imported:.3f} s, file loading {loaded - context_ready:.3f} s,"
        f" first frame {first_frame - loaded:.3f} s"
    )
    runs = [startup_seconds(files) for _ in range(3)]
    print(
        f"startup to first frame, new process (headless screenshot, 4x MSAA, PNG write):"
        f" {statistics.median(runs):.3f} s (median of 3)"
    )
    window = window_startup_seconds(files)
    if window is not None:
        print(f"startup to first frame, window on Xvfb (GLX llvmpipe): {window:.3f} s")
    ctx.release()


if __name__ == "__main__":
    main()
