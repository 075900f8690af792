"""Frame time of the viewer's renderer at 1280x720 offscreen, and startup time.

Prints, as medians over frames and runs:

- three kinds of frame: the walk playing under a still camera, a paused
  frame under a still view (as while dragging a target: the sky and floor
  come from the renderer's cached backdrop) and a paused frame under an
  orbiting camera (drawn in full every frame);
- CPU per frame: the shown frame's posture, forward kinematics and the
  instance buffer writes;
- GPU per frame: submitting the draw calls and waiting for them to finish
  (on Mesa llvmpipe the "GPU" is the CPU too), without and with 4x MSAA;
- the same frame split into the renderer's passes (``Renderer.passes``), each
  timed alone between two ``glFinish`` (so their sum is a little more than
  the whole frame, which overlaps them);
- ImGui: the viewer's panels (main and inverse kinematics) drawn over the
  frame by the OpenGL 3 backend after their rectangles are cleared to the
  panel colour, as the window does each frame;
- startup to the first frame: ``kinematics-viewer --headless --screenshot``
  as a fresh process, the in-process steps of it, and (when Xvfb is
  installed) the real window on a private Xvfb server up to its first
  traced frame.

The baseline is the renderer before the planar shadow (commit bc00824: a
shadow map, every pass into an offscreen target blitted to the screen),
measured the same way on the same machine: BASELINE_MS below.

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
sys.path.insert(0, str(REPO))

from timing import SAMPLE_DATA  # noqa: E402

SIZE = (1280, 720)
FRAMES = 100
RUNS = 5
# The renderer of commit bc00824 (shadow map, floor, sky, blit), measured with this
# script's method on the development machine (llvmpipe, 2 cores), 1280x720, 0x MSAA:
# median ms per pass, and the whole frame (submit + finish).
BASELINE = "bc00824"
BASELINE_MS = {
    "shadow map": 2.41,
    "clear": 0.58,
    "bones": 1.11,
    "joints": 1.30,
    "floor": 3.94,
    "sky": 1.21,
    "blit": 0.28,
}
BASELINE_FRAME_MS = 10.54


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


MODES = {
    "playing": "the walk playing, camera still",
    "still": "a paused frame, view still (as while dragging a target)",
    "orbiting": "a paused frame, camera orbiting",
}


def next_frame(state, mode: str, frame: int) -> None:
    """Set ``state`` up for the ``frame``-th frame of a run in ``mode`` (a key of MODES)."""
    if mode == "playing":
        state.playback.seek(frame % state.num_frames(), state.num_frames())
    elif mode == "orbiting":
        state.camera.yaw += 0.01


def frame_times(view, state, mode: str = "playing") -> tuple[float, float]:
    """Median CPU and GPU milliseconds per frame over RUNS runs of FRAMES frames."""
    from viewer.render.frame import current_points, upload_points

    renderer, target = view.renderer, view.target
    cpu_runs, gpu_runs = [], []
    for _ in range(RUNS):
        cpu, gpu = [], []
        for frame in range(FRAMES):
            next_frame(state, mode, frame)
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


def pass_times(view, state, mode: str = "playing") -> dict[str, float]:
    """Median milliseconds of each renderer pass over RUNS x FRAMES frames.

    A pass that runs on only some of the frames (caching the backdrop) is
    left out: its median would stand for a few frames only.
    """
    from viewer.render.frame import current_points, upload_points

    renderer, ctx = view.renderer, view.ctx
    times: dict[str, list[float]] = {}
    for frame in range(RUNS * FRAMES):
        next_frame(state, mode, frame)
        upload_points(renderer, state, current_points(state))
        ctx.finish()
        for name, draw in renderer.passes(state.camera, view.target, state.display):
            began = time.perf_counter()
            draw()
            ctx.finish()
            times.setdefault(name, []).append(time.perf_counter() - began)
    most = max(len(t) for t in times.values())
    return {name: statistics.median(t) * 1000 for name, t in times.items() if len(t) > most / 2}


def imgui_ms(view, state) -> float:
    """Median milliseconds to draw the viewer's panels with ImGui over the scene."""
    from imgui_bundle import imgui, implot

    from viewer.ui.ik_panel import draw_ik_panel
    from viewer.ui.panels import draw_panels, fill_panels

    imgui.create_context()
    implot.create_context()
    io = imgui.get_io()
    io.set_ini_filename("")
    io.display_size = SIZE
    imgui.backends.opengl3_init("#version 330")
    times = []
    for frame in range(FRAMES):
        view.render(state)
        imgui.backends.opengl3_new_frame()
        imgui.new_frame()
        requests = draw_panels(state)
        draw_ik_panel(state, requests)
        imgui.render()
        view.target.use()
        view.ctx.finish()
        began = time.perf_counter()
        fill_panels(view.target, requests.panel_rects, 1.0, SIZE[1])
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())
        view.ctx.finish()
        if frame:  # the first frame uploads the font atlas
            times.append(time.perf_counter() - began)
    imgui.backends.opengl3_shutdown()
    implot.destroy_context()
    imgui.destroy_context()
    return statistics.median(times) * 1000


def print_passes(now: dict[str, float], before: dict[str, float] | None) -> None:
    """The pass split as a table, with the baseline's beside it when given."""
    print("    passes, each between two glFinish" + (f" | baseline {BASELINE}" if before else ""))
    now_rows, before_rows = list(now.items()), list((before or {}).items())
    for row in range(max(len(now_rows), len(before_rows))):
        left = f"{now_rows[row][0]:>28} {now_rows[row][1]:6.2f} ms" if row < len(now_rows) else ""
        right = (
            f" | {before_rows[row][0]:>14} {before_rows[row][1]:6.2f} ms"
            if row < len(before_rows)
            else (" |" if before else "")
        )
        print(f"      {left:<39}{right}")
    left = f"{'sum':>28} {sum(now.values()):6.2f} ms"
    right = f" | {'sum':>14} {sum(before.values()):6.2f} ms" if before else ""
    print(f"      {left:<39}{right}")
    if before:
        frame = BASELINE_FRAME_MS
        print(f"      {'':39} | {'whole frame':>14} {frame:6.2f} ms = {1000 / frame:.0f} fps")


def main() -> None:
    files = [Path(a) for a in sys.argv[1:]] or [
        SAMPLE_DATA / "skeleton.asf",
        SAMPLE_DATA / "walk.amc",
    ]
    sys.path.insert(0, str(REPO))
    began = time.perf_counter()
    from viewer.edit.commands import switch_scene
    from viewer.model.scene import load_files
    from viewer.model.state import ViewerState
    from viewer.render.frame import frame_camera
    from viewer.render.headless import OffscreenView, create_offscreen_context

    imported = time.perf_counter()
    ctx = create_offscreen_context()
    view = OffscreenView(SIZE, ctx)
    ctx.finish()
    context_ready = time.perf_counter()
    state = ViewerState()
    switch_scene(state, load_files(files, None), "bench")
    frame_camera(state)
    loaded = time.perf_counter()
    view.render(state)
    first_frame = time.perf_counter()

    bones = state.scene.skeleton.num_bones
    print(
        f"renderer: {ctx.info['GL_RENDERER']}, {SIZE[0]}x{SIZE[1]}, {bones} bones, "
        f"median over {RUNS} runs x {FRAMES} frames"
    )
    for samples in (view.renderer.samples, 4):
        measured = view if samples == view.renderer.samples else OffscreenView(SIZE, ctx, samples)
        for mode, what in MODES.items():
            cpu_ms, gpu_ms = frame_times(measured, state, mode)
            total = cpu_ms + gpu_ms
            print(
                f"  {samples}x MSAA, {what}: CPU (posture + FK + buffer writes)"
                f" {cpu_ms:6.3f} ms, GPU (submit + finish) {gpu_ms:6.2f} ms,"
                f" total {total:6.2f} ms = {1000 / total:.0f} fps"
            )
            baseline = BASELINE_MS if samples == 0 and mode == "playing" else None
            print_passes(pass_times(measured, state, mode), baseline)
    print(f"  ImGui panels over the 0x MSAA frame: {imgui_ms(view, state):6.2f} ms")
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
