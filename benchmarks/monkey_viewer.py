"""GUI monkey of the viewer: seeded random input on the real window, watching for anything wrong.

Usage::

    make monkey                                # seeds 1 and 2, 5 minutes each
    python benchmarks/monkey_viewer.py --seed N --minutes M [--size WxH] [--report OUT.json]

The script starts its own Xvfb server (``tests/support/xwindow.py``) and runs
``python -m viewer --trace`` in a temporary folder holding copies of the
bundled ``skeleton.asf`` and ``walk.amc``, a BVH written from them with
:func:`kinematics.write_bvh` and two bad files (an AMC cut off in the middle
of a frame, a BVH claiming ``Frames: 1000000000000``), with ``PATH`` lacking
the desktop's dialog tools so that "Open..." shows the in-window browser.
Then, for the minutes given, a random sequence of actions (seeded by
``--seed``) through xdotool: clicks and drags on the widgets of the latest
trace record (buttons, sliders, combos, the timeline, the browser's
entries), clicks and drags anywhere, left, middle and shift drags and the
wheel on the 3D view, drags of the target spheres, shortcut keys, undo and
redo chords quick (``xdotool key ctrl+z``) and slow (Ctrl held down for
0.2 s), random text typed into fields (Enter or Escape after it), window
resizes between :data:`MIN_SIZE` and :data:`MAX_SIZE`, and files opened
through the browser by typing their path or double-clicking them.

Findings, each recorded with the actions that led to it:

- a traceback or exception text on the viewer's standard error;
- the viewer exiting other than with status 0 after a possible quit
  (Escape, or a click while the File menu or the unsaved-changes prompt is
  up); a clean quit is counted, and the viewer started again;
- a frame over :data:`SLOW_FRAME` seconds (the trace's ``last_ms``, or the
  gap between two records with no wait for input between them);
- a hang: no new trace record within :data:`HANG_SECONDS` after an action
  (every action sends input that wakes the viewer to draw);
- a number that the trace writes as ``null`` (a NaN or an infinity) where
  it must be a number: the clock and frame figures, the camera, the IK
  options and errors, the targets' positions, screen positions and angles,
  and the solve's figures once there is a solve (see :func:`non_finite`).

It prints the figures (actions by kind, frames, the longest frame, the
viewer's RSS at the start, its peak and at the end, from
``/proc/PID/status``) and every finding, and writes them as JSON with
``--report``. Exit status 1 when there is a finding, 0 otherwise, 2 when it
could not run (no Xvfb).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter, deque
from pathlib import Path

from timing import ROOT

sys.path.insert(0, str(ROOT / "tests" / "support"))
from xwindow import find_window, xdotool, xvfb  # noqa: E402  (the tests' Xvfb helpers)

DEFAULT_SIZE = (1280, 720)
MIN_SIZE = (800, 500)
MAX_SIZE = (1600, 1000)
SCREEN = "1700x1100x24"
"""The Xvfb screen: room for the largest window."""
SLOW_FRAME = 2.0
"""A frame longer than this, seconds, is a finding."""
HANG_SECONDS = 10.0
"""No new trace record this long after an action is a hang."""
GIVE_UP_SECONDS = 120.0
"""After a hang, how long to wait for the viewer to draw again before killing it."""
START_SECONDS = 120.0
"""How long the viewer may take to draw its first frames."""
RSS_EVERY = 2.0
"""Seconds between two readings of the viewer's RSS."""
RECENT = 12
"""Actions kept with each finding."""
DIALOG_TOOLS = ("zenity", "kdialog", "matedialog", "qarma")
"""What the viewer looks for on PATH to show the desktop's file dialog."""
TEXT_FIELDS = (
    "browser_path",
    "save_path",
    "export_path",
    "key_frame",
    "export_frames",
    "export_size",
    "export_fps",
)
"""Widgets that take text on a click."""
TYPED_BY_CTRL_CLICK = (
    "frame",
    "falloff",
    "step",
    "epsilon",
    "damping",
    "max_iterations",
    "restarts",
    "angle_tolerance",
)
"""Sliders that take text on a Ctrl+click (the targets' ``target_N`` fields too)."""
ESCAPE_AFTER_TYPING = 0.15
"""How often typing ends with Escape rather than Enter (Escape quits when no field has focus)."""
KEYS = ("space", "Left", "Right", "Home", "End", "f", "w", "e", "F1", "F12")
CHORDS = (("ctrl", "z"), ("ctrl", "y"), ("ctrl", "shift", "z"))
WORDS = ("walk", "take 2", "a.amc", "out.bvh", "x", "ik-", "..", "", "clip.gif", "1:40")
NUMBERS = ("0", "-1", "7", "120", "1e9", "-1e308", "1e308", "nan", "inf", "3.5", "99999999999")
ACTIONS = {
    "click_widget": 30,
    "drag_widget": 8,
    "click_anywhere": 8,
    "drag_anywhere": 5,
    "drag_view": 8,
    "drag_target": 5,
    "wheel": 5,
    "key": 10,
    "chord": 6,
    "type_field": 8,
    "resize": 3,
    "open_file": 3,
    "escape": 0.5,
}
"""Actions and their weights."""


def write_files(folder: Path) -> dict[str, Path]:
    """The files the monkey opens, written into ``folder``; by name.

    Copies of the bundled skeleton and walk, a BVH written from them, an AMC
    cut off in the middle of a frame and a BVH whose header claims a
    trillion frames.
    """
    from kinematics import read_amc, read_asf, write_bvh

    assets = ROOT / "assets"
    skeleton, walk = folder / "skeleton.asf", folder / "walk.amc"
    shutil.copy(assets / "skeleton.asf", skeleton)
    shutil.copy(assets / "walk.amc", walk)
    bvh = folder / "walk.bvh"
    asf = read_asf(skeleton)
    write_bvh(bvh, asf, read_amc(walk, asf))
    text = walk.read_text()
    truncated = folder / "truncated.amc"
    truncated.write_text(text[: len(text) // 2].rsplit(" ", 1)[0])
    huge = folder / "huge.bvh"
    huge.write_text(re.sub(r"Frames:\s*\d+", "Frames: 1000000000000", bvh.read_text()))
    return {path.name: path for path in (skeleton, walk, bvh, truncated, huge)}


def dialog_free_path() -> str:
    """``$PATH`` without the folders that hold a desktop file-dialog tool."""
    folders = os.environ.get("PATH", "").split(os.pathsep)
    return os.pathsep.join(
        folder
        for folder in folders
        if folder and not any((Path(folder) / tool).exists() for tool in DIALOG_TOOLS)
    )


def rss_mib(pid: int) -> float | None:
    """Resident memory of process ``pid``, MiB (VmRSS); None once it has gone."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return None


def is_number(value) -> bool:
    """Whether ``value`` is a finite int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def non_finite(record: dict) -> list[str]:
    """Where a trace record has ``null`` (or anything but a finite number) where a number is due.

    The trace writes NaN and infinities as ``null``. Legitimately ``null``:
    ``motion``, ``message``, ``hovered``, ``selected``, ``dragged``,
    ``prompt``, ``up``, a target's ``rotation`` and ``orientation_error``
    (orientation free, or not measured), and a target's ``effector``,
    ``converged``, ``error``, ``iterations``, ``restarts`` and ``seconds``
    before its first solve (``solve_converged`` null). Everything else
    numeric must be a finite number.

    Returns
    -------
    places : list of str
        Dotted paths into the record, such as ``targets.0.target_screen.1``.
    """
    places = []

    def due(path: str, value) -> None:
        if isinstance(value, list):
            for index, item in enumerate(value):
                due(f"{path}.{index}", item)
        elif not is_number(value):
            places.append(path)

    for name in ("rendered", "clock", "time", "fps", "frame_ms", "last_ms", "waits", "waited"):
        due(name, record.get(name))
    due("speed", record.get("speed"))
    if record.get("motion") is not None:
        due("frame", record.get("frame"))
    for name, value in record.get("camera", {}).items():
        due(f"camera.{name}", value)
    ik = record.get("ik", {})
    for name in ("step", "epsilon", "max_iterations", "damping", "restarts", "angle_tolerance"):
        due(f"ik.{name}", ik.get(name))
    due("ik.errors", ik.get("errors", []))
    for index, target in enumerate(record.get("targets", [])):
        place = f"targets.{index}"
        for name in ("target", "target_screen", "angles"):
            due(f"{place}.{name}", target.get(name))
        if target.get("rotation") is not None:
            due(f"{place}.rotation", target["rotation"])
        if target.get("orientation_error") is not None:
            due(f"{place}.orientation_error", target["orientation_error"])
        if target.get("solve_converged") is not None:
            for name in ("effector", "error", "iterations", "restarts", "seconds"):
                due(f"{place}.{name}", target.get(name))
    for name, rect in record.get("widgets", {}).items():
        due(f"widgets.{name}", rect)
    return places


TRACEBACK = re.compile(r"Traceback \(most recent call last\):\n(?:[ \t].*\n|\n)*?\S.*\n")
ERROR_LINE = re.compile(r"^.*\b\w*(?:Error|Exception)\b.*$", re.MULTILINE)


def stderr_problems(text: str) -> list[tuple[str, str]]:
    """Tracebacks, and other lines naming an error or exception, in a viewer's standard error.

    Returns
    -------
    problems : list of tuple
        ``(key, text)``: the exception's last line (or the line itself) and the whole text.
    """
    problems = []
    for match in TRACEBACK.finditer(text):
        block = match.group(0)
        problems.append((block.rstrip().splitlines()[-1], block))
    rest = TRACEBACK.sub("", text)
    problems += [(line.strip(), line) for line in ERROR_LINE.findall(rest)]
    return problems


@dataclasses.dataclass
class MonkeyReport:
    """What a monkey run did and saw.

    Attributes
    ----------
    seed : int
    minutes : float
        Wall time of the run.
    actions : Counter
        Actions done, by kind.
    frames : int
        Trace records read (frames drawn), over every start of the viewer.
    longest_frame_ms : float
        The longest frame seen (``last_ms``, or a gap with no wait), ms.
    starts, clean_quits : int
        Times the viewer was started, and quit with exit status 0 after a quit.
    rss_start, rss_peak, rss_end : float
        The viewer's RSS after its first start, the highest seen and the last, MiB.
    findings : list of dict
        ``kind``, ``detail``, ``count``, ``action`` (the number of the
        action after which it was first seen), ``start`` (of the viewer) and
        ``recent`` (the actions up to it).
    log : list of str
        Every action done, with its start of the viewer and seconds since the run began.
    """

    seed: int
    minutes: float = 0.0
    actions: Counter = dataclasses.field(default_factory=Counter)
    frames: int = 0
    longest_frame_ms: float = 0.0
    starts: int = 0
    clean_quits: int = 0
    rss_start: float = 0.0
    rss_peak: float = 0.0
    rss_end: float = 0.0
    findings: list[dict] = dataclasses.field(default_factory=list)
    log: list[str] = dataclasses.field(default_factory=list)


class Viewer:
    """One run of the viewer process with its trace and standard error in ``folder``.

    Parameters
    ----------
    display : str
    folder : Path
        Working directory; the trace and standard error are written there.
    number : int
        This start's number, in the files' names.
    args : list of str
        The viewer's arguments after ``--trace FILE``.
    """

    def __init__(self, display: str, folder: Path, number: int, args: list[str]):
        self.trace = folder / f"trace-{number}.jsonl"
        self.errors = folder / f"stderr-{number}.txt"
        env = {
            **os.environ,
            "DISPLAY": display,
            "PYTHONPATH": str(ROOT),
            "PATH": dialog_free_path(),
        }
        with open(self.errors, "w") as errors:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "viewer", "--trace", str(self.trace), *args],
                cwd=folder,
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=errors,
            )
        self._offset = 0
        self._partial = ""

    def new_records(self) -> list[dict]:
        """The trace records completed since the last call."""
        try:
            with open(self.trace, encoding="utf-8") as file:
                file.seek(self._offset)
                text = file.read()
                self._offset = file.tell()
        except FileNotFoundError:
            return []
        lines = (self._partial + text).split("\n")
        self._partial = lines.pop()
        return [json.loads(line) for line in lines if line]

    def stderr_text(self) -> str:
        """All the viewer has written on its standard error so far."""
        return self.errors.read_text(errors="replace")

    def stop(self) -> None:
        """Kill the process if it is still running."""
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()


class Monkey:
    """The seeded random actions on the viewer's window, and the checks after each.

    Parameters
    ----------
    seed : int
    display : str
    folder : Path
        The temporary folder: the files to open, traces, screenshots, saves.
    size : tuple of int
        The window's size at each start.
    """

    def __init__(self, seed: int, display: str, folder: Path, size: tuple[int, int]):
        self.rng = random.Random(seed)
        self.display = display
        self.folder = folder
        self.files = write_files(folder)
        self.start_size = size
        self.report = MonkeyReport(seed)
        self.recent: deque[str] = deque(maxlen=RECENT)
        self.seen: dict[tuple[str, str], dict] = {}
        self.viewer: Viewer | None = None
        self.window = ""
        self.size = size
        self.latest: dict = {}
        self.quit_possible = self.killed = False
        self.rss_read = 0.0
        self.previous: dict | None = None

    # -- the viewer's runs -----------------------------------------------------------

    def start(self) -> bool:
        """Start the viewer on the copied skeleton and walk (an IK chain every other time).

        Returns
        -------
        started : bool
            False (a finding) when it exited or drew nothing within :data:`START_SECONDS`.
        """
        number = self.report.starts
        args = ["--size", f"{self.start_size[0]}x{self.start_size[1]}"]
        if number % 2 == 0:
            args += ["--chain", "lhumerus:lhand"]
        args += [str(self.files["skeleton.asf"]), str(self.files["walk.amc"])]
        self.viewer = Viewer(self.display, self.folder, number, args)
        self.report.starts += 1
        self.size, self.latest, self.quit_possible = self.start_size, {}, False
        self.previous = None
        deadline = time.monotonic() + START_SECONDS
        while self.report.frames == 0 or not self.latest:
            if self.viewer.process.poll() is not None or time.monotonic() > deadline:
                self.find("start", f"the viewer did not start: {self.viewer.stderr_text()[-2000:]}")
                return False
            self.take_records()
            time.sleep(0.1)
        self.window = find_window(self.display)
        rss = rss_mib(self.viewer.process.pid) or 0.0
        if number == 0:
            self.report.rss_start = rss
        self.note_rss(rss)
        return True

    def alive(self) -> bool:
        """Whether the viewer still runs; when it has exited, judge the exit and its stderr."""
        process = self.viewer.process
        if process.poll() is None:
            return True
        self.take_records()
        self.check_stderr()
        code = process.returncode
        if self.killed:  # after a hang, already a finding
            self.killed = False
        elif code == 0 and self.quit_possible:
            self.report.clean_quits += 1
        elif code == 0:
            self.find("exit", "exit status 0 with no quit asked for")
        else:
            tail = self.viewer.stderr_text()[-1500:]
            self.find("crash", f"exit status {code}: {tail}")
        return False

    def note_rss(self, rss: float | None) -> None:
        """Keep an RSS reading as the latest and, if higher, the peak."""
        if rss is not None:
            self.report.rss_end = rss
            self.report.rss_peak = max(self.report.rss_peak, rss)
        self.rss_read = time.monotonic()

    # -- findings --------------------------------------------------------------------

    def find(self, kind: str, detail: str, same: str | None = None) -> None:
        """Record a finding, counted once per kind and ``same`` (by default its detail)."""
        key = (kind, detail if same is None else same)
        if key in self.seen:
            self.seen[key]["count"] += 1
            return
        finding = {
            "kind": kind,
            "detail": detail,
            "count": 1,
            "action": sum(self.report.actions.values()),
            "start": self.report.starts,
            "recent": list(self.recent),
        }
        self.seen[key] = finding
        self.report.findings.append(finding)
        print(f"monkey: FINDING {kind}: {detail[:300]}", flush=True)

    def take_records(self) -> list[dict]:
        """Read the new trace records and check each: frame time, gaps, non-finite numbers."""
        records = self.viewer.new_records()
        for record in records:
            self.report.frames += 1
            longest = record.get("last_ms") or 0.0
            previous = self.previous
            if previous is not None and record.get("waits") == previous.get("waits"):
                longest = max(longest, 1000.0 * (record["clock"] - previous["clock"]))
            self.report.longest_frame_ms = max(self.report.longest_frame_ms, longest)
            if longest > 1000.0 * SLOW_FRAME:
                detail = f"{longest:.0f} ms at trace record {record['rendered']}"
                self.find("slow frame", detail, same="")
            places = non_finite(record)
            if places:
                self.find("non-finite", ", ".join(places[:8]))
            self.previous = record
        if records:
            self.latest = records[-1]
        return records

    def check_stderr(self) -> None:
        """Every traceback or error text on the viewer's standard error is a finding."""
        for key, text in stderr_problems(self.viewer.stderr_text()):
            self.find("stderr", text.strip() if key == text.strip() else f"{key}\n{text}")

    def await_frame(self, since: float) -> None:
        """Wait for a trace record made after ``since``; a hang if none comes in time."""
        deadline = since + HANG_SECONDS
        hung = False
        while self.viewer.process.poll() is None:
            records = self.take_records()
            if any(record["clock"] >= since for record in records):
                return
            now = time.monotonic()
            if now > deadline and not hung:
                hung = True
                self.find("hang", f"no frame within {HANG_SECONDS:.0f} s after {self.recent[-1]}")
            if now > since + GIVE_UP_SECONDS:
                self.find("hang", f"no frame within {GIVE_UP_SECONDS:.0f} s: the viewer killed")
                self.killed = True
                self.viewer.stop()
                return
            time.sleep(0.02)

    # -- the actions -----------------------------------------------------------------

    def widgets(self, names=None) -> dict[str, list[float]]:
        """The latest record's widget rectangles inside the window (of ``names`` if given)."""
        width, height = self.size
        return {
            name: rect
            for name, rect in self.latest.get("widgets", {}).items()
            if (names is None or name in names or name.startswith(tuple(names)))
            and rect[2] > 0
            and rect[3] > 0
            and 0 <= rect[0] + rect[2] / 2 < width
            and 0 <= rect[1] + rect[3] / 2 < height
        }

    def inside(self, rect: list[float]) -> tuple[int, int]:
        """A random point in ``rect`` ``[x, y, width, height]``, clipped to the window."""
        x = rect[0] + self.rng.uniform(0.15, 0.85) * rect[2]
        y = rect[1] + self.rng.uniform(0.25, 0.75) * rect[3]
        return self.clip(x, y)

    def clip(self, x: float, y: float) -> tuple[int, int]:
        """The nearest point inside the window."""
        return (
            min(max(round(x), 1), self.size[0] - 2),
            min(max(round(y), 1), self.size[1] - 2),
        )

    def near(self, point: tuple[int, int], dx: float, dy: float) -> tuple[int, int]:
        """A random point within ``dx`` and ``dy`` of ``point``, clipped to the window."""
        return self.clip(point[0] + self.rng.uniform(-dx, dx), point[1] + self.rng.uniform(-dy, dy))

    def anywhere(self) -> tuple[int, int]:
        """A random point in the window."""
        return self.clip(self.rng.uniform(0, self.size[0]), self.rng.uniform(0, self.size[1]))

    def view_point(self) -> tuple[int, int]:
        """A random point of the 3D view, between the panels."""
        widgets = self.latest.get("widgets", {})
        left = widgets.get("left_title", [0, 0, 0, 0])
        right = widgets.get("right_title", [self.size[0], 0, 0, 0])
        low, high = left[0] + left[2] + 10, right[0] - 10
        if high - low < 40:
            low, high = 0, self.size[0]
        return self.clip(self.rng.uniform(low, high), self.rng.uniform(30, self.size[1] - 30))

    def xdo(self, *args) -> None:
        """Run xdotool with these arguments on the monkey's display."""
        xdotool(self.display, *map(str, args))

    def move(self, point: tuple[int, int]) -> list:
        """xdotool words that move the mouse to ``point`` in the window."""
        return ["mousemove", "--window", self.window, point[0], point[1]]

    def drag_words(self, start, end, button: int = 1, steps: int = 6) -> list:
        """xdotool words of a drag from ``start`` to ``end`` with ``button``, in ``steps`` moves."""
        words = [*self.move(start), "mousedown", button, "sleep", 0.05]
        for step in range(1, steps + 1):
            t = step / steps
            point = self.clip(
                start[0] + t * (end[0] - start[0]), start[1] + t * (end[1] - start[1])
            )
            words += [*self.move(point), "sleep", 0.03]
        return [*words, "mouseup", button]

    def quit_on_click(self) -> bool:
        """Whether a click now may quit: the File menu is open, or the quit prompt is up."""
        widgets = self.latest.get("widgets", {})
        return "menu_quit" in widgets or self.latest.get("prompt") is not None

    def click_at(self, point, button: int = 1, repeat: int = 1) -> None:
        """Move to ``point`` and click ``button`` ``repeat`` times."""
        self.quit_possible |= self.quit_on_click()
        self.xdo(*self.move(point), "click", "--repeat", repeat, "--delay", 60, button)

    def click_widget(self) -> str:
        """Click (now and then double-click) a widget of the latest record."""
        widgets = self.widgets()
        if not widgets:
            return self.click_anywhere()
        name = self.rng.choice(sorted(widgets))
        repeat = 2 if self.rng.random() < 0.15 else 1
        self.click_at(self.inside(widgets[name]), repeat=repeat)
        return f"click widget {name}" + (" twice" if repeat == 2 else "")

    def drag_widget(self) -> str:
        """Drag from a widget (a slider, the timeline, the curves) to a point nearby."""
        widgets = self.widgets()
        if not widgets:
            return self.drag_anywhere()
        name = self.rng.choice(sorted(widgets))
        start = self.inside(widgets[name])
        end = self.near(start, 200, 30)
        self.quit_possible |= self.quit_on_click()
        self.xdo(*self.drag_words(start, end))
        return f"drag widget {name} {start} -> {end}"

    def click_anywhere(self) -> str:
        """A left (now and then right) click anywhere in the window."""
        point, button = self.anywhere(), 3 if self.rng.random() < 0.2 else 1
        self.click_at(point, button)
        return f"click {button} at {point}"

    def drag_anywhere(self) -> str:
        """A left drag between two random points of the window."""
        start, end = self.anywhere(), self.anywhere()
        self.quit_possible |= self.quit_on_click()
        self.xdo(*self.drag_words(start, end))
        return f"drag {start} -> {end}"

    def drag_view(self) -> str:
        """Orbit (left), pan (middle or shift+left) on the 3D view."""
        start = self.view_point()
        end = self.near(start, 300, 200)
        kind = self.rng.choice(("left", "middle", "shift"))
        words = self.drag_words(start, end, 2 if kind == "middle" else 1, self.rng.randint(2, 12))
        if kind == "shift":
            words = ["keydown", "shift", *words, "keyup", "shift"]
        self.xdo(*words)
        return f"{kind} drag on the view {start} -> {end}"

    def drag_target(self) -> str:
        """Drag a target sphere (or the selected target's gizmo, on it) somewhere."""
        targets = [t for t in self.latest.get("targets", []) if None not in t["target_screen"]]
        if not targets:
            return self.drag_view()
        target = self.rng.choice(targets)
        start = self.clip(*target["target_screen"])
        end = self.near(start, 250, 250)
        self.xdo(*self.drag_words(start, end, steps=self.rng.randint(3, 15)))
        return f"drag target {target['chain']} {start} -> {end}"

    def wheel(self) -> str:
        """Turn the wheel a few steps, in or out, over the view."""
        point, button = self.view_point(), self.rng.choice((4, 5))
        count = self.rng.randint(1, 6)
        self.xdo(*self.move(point), "click", "--repeat", count, "--delay", 30, button)
        return f"wheel {'in' if button == 4 else 'out'} x{count} at {point}"

    def key(self) -> str:
        """Press a shortcut key."""
        name = self.rng.choice(KEYS)
        self.xdo("key", name)
        return f"key {name}"

    def chord(self) -> str:
        """Undo or redo, as a quick chord (``ctrl+z``) or a slow one (Ctrl held 0.2 s)."""
        *held, key = self.rng.choice(CHORDS)
        if self.rng.random() < 0.5:
            self.xdo("key", "+".join([*held, key]))
            return f"quick {'+'.join([*held, key])}"
        words = [word for name in held for word in ("keydown", name, "sleep", 0.2)]
        words += ["key", key, "sleep", 0.2] + [word for name in held for word in ("keyup", name)]
        self.xdo(*words)
        return f"slow {'+'.join([*held, key])}"

    def text(self) -> str:
        """Random text to type: a word, a number, or a mix."""
        pick = self.rng.random()
        if pick < 0.4:
            return self.rng.choice(NUMBERS)
        if pick < 0.7:
            return self.rng.choice(WORDS)
        alphabet = "abcdefxyz0123456789 .-_,:+"
        return "".join(self.rng.choice(alphabet) for _ in range(self.rng.randint(1, 24)))

    def type_field(self) -> str:
        """Click a text field (Ctrl+click a slider or a target's field), type, Enter or Escape."""
        fields = self.widgets(TEXT_FIELDS)
        typed = self.widgets((*TYPED_BY_CTRL_CLICK, "target_"))
        typed = {name: rect for name, rect in typed.items() if not name.startswith("to_effector")}
        if not fields and not typed:
            return self.key()
        name = self.rng.choice(sorted({**fields, **typed}))
        point = self.inside({**fields, **typed}[name])
        if name in fields:
            self.xdo(*self.move(point), "click", 1, "sleep", 0.1, "key", "ctrl+a")
        else:
            self.xdo(*self.move(point), "keydown", "ctrl", "click", 1, "keyup", "ctrl")
            self.xdo("sleep", 0.1, "key", "ctrl+a")
        text, end = self.text(), "Escape" if self.rng.random() < ESCAPE_AFTER_TYPING else "Return"
        self.xdo("type", "--delay", 8, text)
        self.xdo("sleep", 0.2, "key", end)
        self.quit_possible |= end == "Escape"
        return f"type {text!r} into {name}, {end}"

    def resize(self) -> str:
        """Resize the window to a random size within :data:`MIN_SIZE` and :data:`MAX_SIZE`."""
        size = self.size
        while size == self.size:
            size = tuple(
                self.rng.randint(low, high) for low, high in zip(MIN_SIZE, MAX_SIZE, strict=True)
            )
        self.xdo("windowsize", self.window, *size)
        self.size = size
        return f"resize to {size[0]}x{size[1]}"

    def open_file(self) -> str:
        """Open the browser if shut; else open a file: type its path, or double-click it."""
        if self.latest.get("panels", {}).get("browser") is None:
            opener = self.widgets(("open_files",))
            if not opener:
                return self.click_widget()
            self.click_at(self.inside(opener["open_files"]))
            return "click widget open_files"
        name = self.rng.choice(sorted(self.files))
        entries = self.widgets((f"browser_entry:{name}",))
        if entries and self.rng.random() < 0.5:
            self.click_at(self.inside(entries[f"browser_entry:{name}"]), repeat=2)
            return f"double-click {name} in the browser"
        return self.type_path(str(self.files[name]))

    def type_path(self, path: str) -> str:
        """Type ``path`` into the browser's path field and press Enter."""
        field = self.widgets(("browser_path",)).get("browser_path")
        if field is None:
            return self.key()
        self.xdo(*self.move(self.inside(field)), "click", 1, "sleep", 0.1, "key", "ctrl+a")
        self.xdo("type", "--delay", 8, path)
        self.xdo("sleep", 0.2, "key", "Return")
        return f"type the path {path} into the browser"

    def escape(self) -> str:
        """Press Escape: quits, asking first about unsaved changes."""
        self.quit_possible = True
        self.xdo("key", "Escape")
        return "key Escape"

    def answer_prompt(self) -> str | None:
        """Click one of the unsaved-changes prompt's buttons, if it is up."""
        answers = self.widgets(("prompt_",))
        if not answers:
            return None
        name = self.rng.choice(sorted(answers))
        self.click_at(self.inside(answers[name]))
        return f"answer the prompt: {name}"

    def keep_browser_home(self) -> str | None:
        """Bring the browser back to the monkey's folder if it has wandered off."""
        browser = self.latest.get("panels", {}).get("browser")
        if browser is None or Path(browser).resolve() == self.folder.resolve():
            return None
        return self.type_path(str(self.folder))

    def act(self) -> str:
        """Choose and do one action; its description."""
        prompt_first = self.latest.get("prompt") is not None and self.rng.random() < 0.6
        done = prompt_first and self.answer_prompt()
        kind = "answer_prompt"
        if not done:
            done, kind = self.keep_browser_home(), "browser_home"
        if done:
            self.report.actions[kind] += 1
            return done
        if self.latest.get("panels", {}).get("browser") is not None and self.rng.random() < 0.4:
            kind = "open_file"
        else:
            kind = self.rng.choices(list(ACTIONS), weights=list(ACTIONS.values()))[0]
        self.report.actions[kind] += 1
        return getattr(self, kind)()

    def run(self, minutes: float) -> None:
        """Act until ``minutes`` have passed, starting the viewer again after each quit."""
        first = time.monotonic()
        deadline = first + 60.0 * minutes
        if not self.start():
            return
        while time.monotonic() < deadline:
            if not self.alive():
                if not self.start():
                    return
                continue
            began = time.monotonic()
            self.recent.append(self.act())
            self.report.log.append(
                f"{began - first:8.2f} s start {self.report.starts}: {self.recent[-1]}"
            )
            self.await_frame(began)
            if time.monotonic() - self.rss_read > RSS_EVERY:
                self.note_rss(rss_mib(self.viewer.process.pid))
                self.check_stderr()
        self.note_rss(rss_mib(self.viewer.process.pid))
        self.alive()
        self.take_records()
        self.check_stderr()
        self.viewer.stop()


def monkey(
    seed: int, minutes: float, size: tuple[int, int] = DEFAULT_SIZE, folder: Path | None = None
) -> MonkeyReport:
    """Run the monkey on its own Xvfb for ``minutes``.

    Parameters
    ----------
    seed : int
        Seeds the choice of actions.
    minutes : float
        Wall time of the random input.
    size : tuple of int
        The window's size at each start of the viewer.
    folder : Path, optional
        Where the files, traces and standard errors go, kept afterwards (a
        temporary folder, removed, by default).

    Returns
    -------
    report : MonkeyReport
    """
    began = time.monotonic()
    with xvfb(SCREEN) as display, tempfile.TemporaryDirectory(prefix="monkey-") as temporary:
        folder = Path(temporary) if folder is None else folder
        folder.mkdir(parents=True, exist_ok=True)
        run = Monkey(seed, display, folder.absolute(), size)
        try:
            run.run(minutes)
        finally:
            if run.viewer is not None:
                run.viewer.stop()
    run.report.minutes = (time.monotonic() - began) / 60.0
    return run.report


def print_report(report: MonkeyReport) -> None:
    """The figures, then each finding with the actions that led to it."""
    done = sum(report.actions.values())
    kinds = ", ".join(f"{kind} {count}" for kind, count in report.actions.most_common())
    print(
        f"monkey seed {report.seed}: {done} actions in {report.minutes:.1f} minutes ({kinds}); "
        f"{report.frames} frames, longest {report.longest_frame_ms:.0f} ms; "
        f"{report.starts} starts, {report.clean_quits} clean quits; "
        f"RSS start {report.rss_start:.1f} MiB, peak {report.rss_peak:.1f} MiB, "
        f"end {report.rss_end:.1f} MiB; {len(report.findings)} findings"
    )
    for finding in report.findings:
        print(
            f"  FINDING {finding['kind']} ({finding['count']}x, first after action "
            f"{finding['action']} of start {finding['start']}): {finding['detail']}"
        )
        for action in finding["recent"]:
            print(f"      {action}")


def parse_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` within :data:`MIN_SIZE` and :data:`MAX_SIZE`."""
    width, height = (int(part) for part in text.lower().split("x"))
    if not (MIN_SIZE[0] <= width <= MAX_SIZE[0] and MIN_SIZE[1] <= height <= MAX_SIZE[1]):
        raise argparse.ArgumentTypeError(f"{text}: from {MIN_SIZE} to {MAX_SIZE}")
    return width, height


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--minutes", type=float, default=5.0)
    parser.add_argument("--size", type=parse_size, default=DEFAULT_SIZE, help="WIDTHxHEIGHT")
    parser.add_argument("--report", type=Path, help="also write the report here as JSON")
    parser.add_argument(
        "--folder", type=Path, help="work here and keep it (default: a temporary one)"
    )
    arguments = parser.parse_args()
    import pytest

    try:
        report = monkey(arguments.seed, arguments.minutes, arguments.size, arguments.folder)
    except pytest.skip.Exception as why:
        print(f"monkey: cannot run: {why}", file=sys.stderr)
        return 2
    print_report(report)
    if arguments.report:
        figures = {**dataclasses.asdict(report), "actions": dict(report.actions)}
        arguments.report.write_text(json.dumps(figures, indent=1))
    return 1 if report.findings else 0


if __name__ == "__main__":
    sys.exit(main())
