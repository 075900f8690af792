"""The viewer as a user sees it on a CPU renderer: a real window under Xvfb, driven by xdotool.

For this checkout and, side by side, for the viewer of commit ``bc00824`` (by default)
(the baseline of issue 10, extracted with ``git archive`` into a temporary
folder and run with the same Python), at 1280x720 with the IK panel open
(``--chain lhumerus:lhand`` on the bundled skeleton and rest posture):

- dragging the left hand's target in circles for several seconds: median
  and worst frame time and the median frame rate, from the times at which
  the trace's lines appear (the same measure for both), and for this
  checkout also from the trace's own ``last_ms``;
- posing, with no chain (the viewers that have it, issue 22): the left hand's
  joint dragged in the same circles with the whole body, both feet pinned:
  the same frame times, the trace's ``work_ms`` (the frame's own work before
  the swap: the headroom under the display's 16.7 ms) and how far the pinned
  feet drifted;
- paused and untouched for ten seconds: the CPU the viewer's process uses
  (all its threads, from ``/proc/PID/stat``), in cores;
- playing the walk (paused off): the same CPU measure and the frame rate.

``--baseline COMMIT`` compares with another commit, ``--rounds N`` runs both
viewers N times alternately (the first one first in every other round) and
takes each figure's median; each round's dragging median is listed too, as
the spread between processes on a shared machine can be larger than a difference.

Needs Xvfb, xdotool and git. Run: ``.venv/bin/python benchmarks/bench_viewer.py``.
Prints medians; asserts nothing.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "bc00824"
SIZE = (1280, 720)
DRAG_SECONDS = 6.0
IDLE_SECONDS = 10.0
TICKS = os.sysconf("SC_CLK_TCK")


class Viewer:
    """One viewer process on a display, its trace file and the arrival time of each line."""

    def __init__(self, display: str, source: Path, folder: Path, *args: str):
        self.trace = folder / "trace.jsonl"
        self.trace.unlink(missing_ok=True)
        command = [sys.executable, "-m", "viewer", "--trace", str(self.trace)]
        command += ["--size", f"{SIZE[0]}x{SIZE[1]}", *args]
        environment = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(source)}
        # Its own state folder: the autosave a killed viewer leaves is offered to no other one
        # (its prompt would take the mouse), and none is left in the user's.
        environment["XDG_STATE_HOME"] = tempfile.mkdtemp(prefix="state-", dir=folder)
        self.display = display
        self.process = subprocess.Popen(
            command, cwd=folder, env=environment, stderr=subprocess.PIPE, text=True
        )
        self.arrivals: list[float] = []
        self._watching = True
        self._watcher = threading.Thread(target=self._watch, daemon=True)
        self._watcher.start()

    def _watch(self) -> None:
        """Note the time each new trace line appears, reading only what was added (every ms)."""
        offset = 0
        while self._watching:
            try:
                with open(self.trace, "rb") as trace:
                    trace.seek(offset)
                    added = trace.read()
            except OSError:
                added = b""
            offset += len(added)
            now = time.perf_counter()
            self.arrivals.extend([now] * added.count(b"\n"))
            time.sleep(0.001)

    def records(self) -> list[dict]:
        lines = self.trace.read_text().splitlines() if self.trace.exists() else []
        return [json.loads(line) for line in lines if line.endswith("}")]

    def wait(self, condition, seconds: float = 120.0) -> dict:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            records = self.records()
            if records and condition(records[-1]):
                return records[-1]
            if self.process.poll() is not None:
                sys.exit(f"the viewer stopped: {self.process.stderr.read()}")
            time.sleep(0.05)
        sys.exit("the viewer did not get ready")

    def xdotool(self, *args: str) -> None:
        subprocess.run(["xdotool", *args], env={**os.environ, "DISPLAY": self.display}, check=True)

    def cpu_seconds(self) -> float:
        fields = Path(f"/proc/{self.process.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / TICKS

    def close(self) -> None:
        self._watching = False
        self._watcher.join()
        self.process.kill()
        self.process.wait()


def cores_used(viewer: Viewer, seconds: float) -> float:
    """The viewer's CPU time over ``seconds`` of wall time, in cores."""
    before, started = viewer.cpu_seconds(), time.perf_counter()
    time.sleep(seconds)
    return (viewer.cpu_seconds() - before) / (time.perf_counter() - started)


def drag_figures(viewer: Viewer) -> dict:
    """Drag the first target in circles; frame times while dragging."""
    record = viewer.wait(lambda r: r.get("targets") and r["targets"][0]["converged"])
    begun, ended = circle_drag(viewer, record["targets"][0]["target_screen"])
    return frame_figures(viewer, begun, ended)


def posing_figures(viewer: Viewer, panel: bool) -> dict | None:
    """Drag the left hand's joint in circles with the whole body and the feet pinned.

    With ``panel``, the IK panel is opened first (its title clicked). None
    for a viewer without posing (its trace has no ``posing``).
    """
    viewer.wait(lambda r: r.get("rendered", 0) > 5)
    time.sleep(1.0)  # the panels laid out, the view centred beside them
    record = viewer.records()[-1]
    if "posing" not in record:
        return None
    if panel:
        x, y, width, height = record["widgets"]["right_title"]
        viewer.xdotool("mousemove", str(round(x + width / 2)), str(round(y + height / 2)))
        viewer.xdotool("click", "1")
        record = viewer.wait(lambda r: r["panels"]["right_open"])
        time.sleep(1.0)
        record = viewer.records()[-1]

    def dragging(record) -> bool:
        return record["posing"]["dragged"] == "lhand"

    begun, ended = circle_drag(viewer, record["posing"]["joints_screen"]["lhand"])
    figures = frame_figures(viewer, begun, ended, dragging)
    dragged = [r for r in viewer.records() if dragging(r)]
    work = [r["work_ms"] for r in dragged]
    figures["work_median_ms"] = statistics.median(work[5:]) if len(work) > 10 else None
    figures["work_worst_ms"] = max(work[5:]) if len(work) > 10 else None
    drift = [pin["distance"] for r in dragged for pin in r["posing"]["pins"]]
    figures["pins"] = max(len(r["posing"]["pins"]) for r in dragged)
    figures["drift"] = max(drift) if drift else None
    return figures


def circle_drag(viewer: Viewer, at) -> tuple[float, float]:
    """Press at ``at`` (window points), drag in circles for DRAG_SECONDS, release.

    Returns when the circles began and ended (``time.perf_counter()``).
    """
    window = subprocess.run(
        ["xdotool", "search", "--name", "Kinematics viewer"],
        env={**os.environ, "DISPLAY": viewer.display},
        capture_output=True,
        text=True,
    ).stdout.split()[0]
    x, y = (round(v) for v in at)
    viewer.xdotool("windowfocus", "--sync", window)  # a later viewer's window is not focused
    viewer.xdotool("mousemove", "--window", window, str(x), str(y))
    time.sleep(0.5)
    viewer.xdotool("mousedown", "1")
    time.sleep(0.3)
    steps = []
    count = int(DRAG_SECONDS / 0.016)
    for step in range(count):
        angle = 2 * 3.14159 * step / 120
        steps += ["mousemove", "--window", window]
        steps += [
            str(round(x + 60 * (1 - __import__("math").cos(angle)))),
            str(round(y + 60 * __import__("math").sin(angle))),
            "sleep",
            "0.016",
        ]
    begun = time.perf_counter()
    viewer.xdotool(*steps)
    ended = time.perf_counter()
    viewer.xdotool("mouseup", "1")
    return begun, ended


def frame_figures(viewer: Viewer, begun: float, ended: float, dragging=None) -> dict:
    """Frame times of the frames drawn from half a second after ``begun`` to ``ended``.

    ``dragging(record)`` tells the trace's records of the drag (a target's by default).
    """
    dragging = dragging or (lambda record: record.get("dragging"))
    times = [t for t in viewer.arrivals if begun + 0.5 <= t <= ended]
    gaps = [1e3 * (b - a) for a, b in zip(times, times[1:], strict=False)]
    own = [r["last_ms"] for r in viewer.records() if dragging(r) and r.get("last_ms", 0) > 0]
    return {
        "median_ms": statistics.median(gaps) if gaps else float("nan"),
        "worst_ms": max(gaps) if gaps else float("nan"),
        "fps": 1e3 / statistics.median(gaps) if gaps else 0.0,
        "own_median_ms": statistics.median(own[5:]) if len(own) > 10 else None,
        "own_worst_ms": max(own[5:]) if len(own) > 10 else None,
    }


def measure(display: str, source: Path, folder: Path) -> dict:
    """Every figure for the viewer whose code is in ``source``."""
    assets = ROOT / "assets"
    figures = {}
    rest = [str(assets / "skeleton.asf"), str(assets / "rest.amc")]
    viewer = Viewer(display, source, folder, "--chain", "lhumerus:lhand", "--paused", *rest)
    try:
        figures["drag"] = drag_figures(viewer)
        time.sleep(1.0)
        figures["idle_cores"] = cores_used(viewer, IDLE_SECONDS)
    finally:
        viewer.close()
    for name, panel in (("posing", False), ("posing_panel", True)):
        viewer = Viewer(display, source, folder, "--paused", *rest)
        try:
            figures[name] = posing_figures(viewer, panel)
        finally:
            viewer.close()
    walk = [str(assets / "skeleton.asf"), str(assets / "walk.amc")]
    viewer = Viewer(display, source, folder, *walk)
    try:
        viewer.wait(lambda r: r.get("rendered", 0) > 20)
        count = len(viewer.arrivals)
        started = time.perf_counter()
        figures["playing_cores"] = cores_used(viewer, 5.0)
        figures["playing_fps"] = (len(viewer.arrivals) - count) / (time.perf_counter() - started)
    finally:
        viewer.close()
    return figures


def baseline_source(folder: Path, commit: str) -> Path:
    """The code of ``commit``, extracted into ``folder``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder


def median_figures(runs: list[dict]) -> dict:
    """Each figure's median over ``runs`` (nested like :func:`measure`'s result)."""
    first = runs[0]
    if isinstance(first, dict):
        return {key: median_figures([run[key] for run in runs]) for key in first}
    if first is None:
        return None
    return statistics.median(runs)


def offscreen_ms() -> float:
    """This checkout's scene alone at SIZE offscreen (as ``bench_render.py`` measures it), ms."""
    from bench_render import frame_times

    from viewer.edit.commands import switch_scene
    from viewer.model.scene import load_files
    from viewer.model.state import ViewerState
    from viewer.render.frame import frame_camera
    from viewer.render.headless import OffscreenView, create_offscreen_context

    view = OffscreenView(SIZE, create_offscreen_context(), 0)
    state = ViewerState()
    switch_scene(
        state,
        load_files([ROOT / "assets" / "skeleton.asf", ROOT / "assets" / "walk.amc"], None),
        "",
    )
    frame_camera(state)
    return sum(frame_times(view, state))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--baseline", default=BASELINE, help=f"the commit to compare against ({BASELINE})"
    )
    parser.add_argument("--rounds", type=int, default=1, help="alternating runs of both viewers")
    options = parser.parse_args()
    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        sys.exit("needs Xvfb and xdotool")
    number = random.choice([n for n in range(120, 600) if not Path(f"/tmp/.X{n}-lock").exists()])
    server = subprocess.Popen(
        ["Xvfb", f":{number}", "-screen", "0", "1600x1000x24", "-nolisten", "tcp"],
        stderr=subprocess.DEVNULL,
    )
    time.sleep(1.0)
    try:
        with tempfile.TemporaryDirectory() as temporary:
            folder = Path(temporary)
            old = baseline_source(folder / "baseline", options.baseline)
            runs = {"this checkout": ROOT, f"baseline {options.baseline}": old}
            rounds = {name: [] for name in runs}
            for round_ in range(options.rounds):
                order = list(runs.items())
                for name, source in order[::-1] if round_ % 2 else order:
                    (folder / f"{name} {round_}").mkdir()
                    rounds[name].append(measure(f":{number}", source, folder / f"{name} {round_}"))
            results = {name: median_figures(figures) for name, figures in rounds.items()}
    finally:
        server.terminate()
    print(
        f"viewer in a real window on Xvfb, {SIZE[0]}x{SIZE[1]} (a target dragged with the IK panel "
        f"open, a joint posed with it closed and open); load "
        f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cpus"
    )
    names = list(results)
    scene = offscreen_ms()
    print(
        f"offscreen scene alone (bench_render.py's measure), this checkout: {scene:.2f} ms"
        f" = {1000 / scene:.0f} fps (the baseline's, as measured for issue 10: 17.5 ms)"
    )
    print(f"{'figure':<58}" + "".join(f"{n:>20}" for n in names))
    rows = [
        ("dragging: median frame time, ms (trace lines)", lambda r: r["drag"]["median_ms"]),
        ("dragging: worst frame time, ms (trace lines)", lambda r: r["drag"]["worst_ms"]),
        ("dragging: median frame rate, fps", lambda r: r["drag"]["fps"]),
        ("dragging: median / worst last_ms from the trace", lambda r: r["drag"]["own_median_ms"]),
        ("", lambda r: r["drag"]["own_worst_ms"]),
    ]
    for name, what in (("posing", "IK panel closed"), ("posing_panel", "IK panel open")):
        rows += [
            (f"posing a joint with the whole body, 2 pins, {what}:", None),
            ("  median frame time, ms (trace lines)", lambda r, n=name: posed(r, n, "median_ms")),
            ("  worst frame time, ms (trace lines)", lambda r, n=name: posed(r, n, "worst_ms")),
            ("  median frame rate, fps", lambda r, n=name: posed(r, n, "fps")),
            (
                "  median / worst last_ms from the trace",
                lambda r, n=name: posed(r, n, "own_median_ms"),
            ),
            ("", lambda r, n=name: posed(r, n, "own_worst_ms")),
            (
                "  median / worst work before the swap (work_ms)",
                lambda r, n=name: posed(r, n, "work_median_ms"),
            ),
            ("", lambda r, n=name: posed(r, n, "work_worst_ms")),
            ("  pins held during the drag", lambda r, n=name: posed(r, n, "pins")),
            ("  the pins' largest drift, file units", lambda r, n=name: posed(r, n, "drift")),
        ]
    rows += [
        ("paused, untouched: CPU used, cores", lambda r: r["idle_cores"]),
        ("playing the walk: CPU used, cores", lambda r: r["playing_cores"]),
        ("playing the walk: frame rate, fps", lambda r: r["playing_fps"]),
    ]
    for label, value in rows:
        if label.endswith(":"):
            print(label)
            continue
        cells = []
        for name in names:
            figure = value(results[name])
            cells.append(f"{cell(figure):>20}")
        print(f"{label:<58}" + "".join(cells))
    print("dragging: each round's median frame time, ms, sorted")
    for name in names:
        each = sorted(figures["drag"]["median_ms"] for figures in rounds[name])
        print(f"  {name}: {', '.join(f'{value:.1f}' for value in each)}")


def cell(figure: float | None) -> str:
    """A figure as the table shows it: 3 decimals, or 3 digits for a small one."""
    if figure is None:
        return "-"
    return f"{figure:.2e}" if 0 < abs(figure) < 0.01 else f"{figure:.3f}"


def posed(results: dict, run: str, name: str):
    """Figure ``name`` of the posing ``run``, or None for a viewer without posing."""
    return None if results[run] is None else results[run][name]


if __name__ == "__main__":
    main()
