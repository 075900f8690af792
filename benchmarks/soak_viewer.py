"""Soak test of the viewer: an hour of use compressed into minutes, watching memory and errors.

Usage::

    make soak                                  # 3 minutes (SOAK_MINUTES=10 make soak: longer)
    python benchmarks/soak_viewer.py [--minutes M | --cycles N] [--warmup-cycles N] [--msaa S]

The script starts its own Xvfb server (``tests/xwindow.py``) and drives the real
:class:`viewer.window.ViewerWindow` in this process frame by frame, as its run
loop does but with no idle frames and a clock advancing :data:`FRAME_SECONDS`
per frame. One cycle, repeated until the time is up:

- open a skeleton and its motions, which unloads the previous scene: in turn
  the big CMU ``01.asf`` + ``01_01.amc`` with a joint-limits file, the
  course skeleton with its motions (from ``KINEMATICS_SAMPLE_DATA`` or
  ``../shared/mocap`` when present, the bundled ``assets/`` otherwise), and
  a BVH written from the course skeleton's walk;
- play each motion at several speeds, with and without looping;
- add the preset chains (and a bad chain, which must be refused);
- drag every target along a scripted path, reachable and not;
- switch solvers, joint-limit modes, failure policies, step, damping,
  iterations and restarts while dragging; switch frames of reference; IK off and on;
- bake IK into a range of frames and save it as AMC (into a temporary folder);
- open bad files (a broken AMC, ASF, BVH and joint-limits file, a missing
  file, a wrong suffix, a good skeleton with a broken motion): each must
  report an error naming the file and leave the scene, its motions, targets
  and shown frame as they were;
- drop one more motion on the window;
- remove the chains one by one;
- resize the window and back;
- real X input through xdotool: F12 (screenshot), space (pause and play) and
  a mouse drag that orbits the camera.

Every frame is traced (``--trace``) into the temporary folder.

The undo history keeps the scenes that opening files replaced and the
motions' edits, up to its byte and step limits (``viewer.model.scene.HISTORY_BYTES``,
``HISTORY_STEPS``): an hour of use fills it, and it then drops its oldest
steps. A timed run warms up until it holds :data:`HISTORY_FULL` of either
limit, so that what grows after the warm-up is a leak, not the history
filling up.

It prints the resident memory (VmRSS) after the warm-up cycles and at the
end, the frames, cycles and minutes run, and every failure (an exception in a
step, or a check that did not hold) with its count. Exit status 1 when RSS
grew by more than :data:`MAX_GROWTH` after the warm-up or any step failed,
2 when it could not run (no Xvfb).
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import os
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path

import numpy as np
from timing import ROOT, SAMPLE_DATA

sys.path.insert(0, str(ROOT / "tests" / "support"))
from xwindow import find_window, xdotool, xvfb  # noqa: E402  (the tests' Xvfb helpers)

from kinematics.ik.options import FAILURE_POLICIES, LIMIT_MODES, SOLVER_NAMES  # noqa: E402

DEFAULT_MINUTES = 3.0
WARMUP_CYCLES = 3
"""One round of :func:`scene_sets`."""
HISTORY_FULL = 0.8
"""Fraction of its byte or step limit the undo history holds when a timed run's warm-up ends."""
MAX_WARMUP_CYCLES = 200
"""Most cycles a timed run's warm-up takes waiting for the history to fill."""
MAX_GROWTH = 0.10
"""The largest allowed growth of RSS from the end of the warm-up to the end, a fraction."""
FRAME_SECONDS = 0.1
"""Clock time passed to each frame: playback moves 12 motion frames per frame at 120 Hz."""
FRAMES_PER_ACTION = 4
INPUT_FRAMES = 100
"""Frames drawn at most while waiting for real X input to arrive."""
"""Frames drawn after each scripted action (open, option switch, bake...)."""
DRAG_FRAMES = 40
BAKE_FRAMES = 24
SPEEDS = (0.5, 1.0, 4.0)
CHAINS = (
    "lclavicle:lhand",
    "rhumerus:rhand@world",
    "lfemur:lfoot",
    "rfemur:rfoot@character",
    "lowerback:rfingers",
)
BAD_CHAIN = "lhand:lhumerus"
"""An effector above its base: adding it must raise ValueError."""
WINDOW_SIZE = (960, 600)


def rss_mib() -> float:
    """Resident memory of this process, MiB (VmRSS of /proc/self/status)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


def settled_rss() -> float:
    """RSS after a full garbage collection, MiB."""
    gc.collect()
    return rss_mib()


LIMITS = {"lhumerus": {"rx": [-100, 60], "rz": [-80, 90]}, "rfemur": {"rx": [-120, 20]}}
"""Joint limits opened with the first skeleton (a JSON file)."""


def scene_sets(data: Path, folder: Path) -> list[list[Path]]:
    """The sets of files a cycle opens in turn, each starting a new scene.

    The CMU files (``01.asf`` and ``01_01.amc`` with joint limits, the course
    skeleton with its motions) or, without them, the bundled assets; then a
    BVH written into ``folder`` from the second set's skeleton and first motion.
    """
    from kinematics import read_amc, read_asf, write_bvh

    assets = ROOT / "assets"
    if (data / "01.asf").is_file() and (data / "01_01.amc").is_file():
        first = [data / "01.asf", data / "01_01.amc"]
        second = [
            data / name for name in ("skeleton.asf", "walk.amc", "running.amc", "ik_pose.amc")
        ]
        second = second if all(path.is_file() for path in second) else first
    else:
        first = [assets / "skeleton.asf", assets / "walk.amc", assets / "wave.amc"]
        second = [assets / "skeleton.asf", assets / "rest.amc"]
    limits = folder / "limits.json"
    limits.write_text(json.dumps(LIMITS))
    skeleton = read_asf(second[0])
    bvh = folder / f"{second[1].stem}.bvh"
    write_bvh(bvh, skeleton, read_amc(second[1], skeleton))
    return [[*first, limits], second, [bvh]]


def write_bad_files(folder: Path, skeleton: Path, motion: Path, bvh: Path) -> list[list[Path]]:
    """Files that must fail to open, each list opened at once; written into ``folder``."""
    lines = motion.read_text().splitlines(keepends=True)
    broken_amc = folder / "broken.amc"
    broken_amc.write_text("".join(lines[:40]) + "lhumerus 1 2 three\n")
    broken_asf = folder / "broken.asf"
    broken_asf.write_text(skeleton.read_text().replace("length", "lenght", 3))
    broken_bvh = folder / "broken.bvh"
    broken_bvh.write_text(bvh.read_text().replace("CHANNELS", "CHANELS", 2))
    broken_limits = folder / "broken.json"
    broken_limits.write_text(json.dumps({"nobone": {"rx": [0, 1]}}))
    wrong_suffix = folder / "motion.txt"
    wrong_suffix.write_text("1\n")
    return [
        [broken_amc],
        [broken_asf],
        [broken_bvh],
        [broken_limits],
        [folder / "missing.amc"],
        [wrong_suffix],
        [skeleton, broken_amc],
    ]


@dataclasses.dataclass
class SoakReport:
    """What a soak run did and saw.

    Attributes
    ----------
    frames, cycles : int
    minutes : float
        Wall time of the whole run, warm-up included.
    rss_start, rss_end : float
        RSS after the warm-up cycles and at the end, MiB.
    rss_frames : list of tuple
        ``(frames drawn, RSS in MiB)`` after the warm-up and after each round
        of the scene sets past it.
    history_start, history_end : float
        MiB the undo history held after the warm-up and at the end.
    failures : Counter
        ``"step: error"`` to the number of times it happened.
    """

    frames: int = 0
    cycles: int = 0
    minutes: float = 0.0
    rss_start: float = 0.0
    rss_end: float = 0.0
    rss_frames: list[tuple[int, float]] = dataclasses.field(default_factory=list)
    history_start: float = 0.0
    history_end: float = 0.0
    failures: Counter = dataclasses.field(default_factory=Counter)

    @property
    def growth(self) -> float:
        """RSS growth from the end of the warm-up to the end, a fraction."""
        return (self.rss_end - self.rss_start) / self.rss_start if self.rss_start else 0.0

    def kib_per_thousand_frames(self) -> float | None:
        """Least-squares slope of RSS against frames after the warm-up, KiB per 1000 frames."""
        if len(self.rss_frames) < 3:
            return None
        frames, rss = np.array(self.rss_frames).T
        return float(np.polyfit(frames, rss, 1)[0]) * 1024.0 * 1000.0


class Soak:
    """The real viewer window, driven through the cycle of the module docstring.

    Parameters
    ----------
    folder : Path
        Where bad files and saved motions go.
    size : tuple of int
        Window size in screen points.
    data : Path
        Folder of the CMU sample files (the bundled assets without them).
    samples : int or None
        MSAA samples per pixel; the viewer's default if ``None``.
    """

    def __init__(self, folder: Path, size: tuple[int, int], data: Path, samples: int | None):
        from viewer.edit.commands import switch_scene
        from viewer.model.scene import load_files
        from viewer.model.state import ViewerState
        from viewer.window import ViewerWindow

        self.folder = folder
        self.sets = scene_sets(data, folder)
        first = self.sets[0]
        self.bad = write_bad_files(folder, first[0], first[1], self.sets[-1][0])
        self.state = ViewerState()
        switch_scene(self.state, load_files(first, None), "opened")
        self.size = size
        self.window = ViewerWindow(
            self.state,
            size,
            trace_path=folder / "trace.jsonl",
            screenshot_path=folder / "shot.png",
            samples=samples,
        )
        self.report = SoakReport()
        self.display = os.environ["DISPLAY"]
        self.window_id = find_window(self.display)
        self.rng = np.random.default_rng(12)
        self.homes: dict = {}
        """Each target's centre of its scripted path (where it was added), by target."""

    def frames(self, count: int = FRAMES_PER_ACTION) -> None:
        """Draw ``count`` frames as the run loop does."""
        for _ in range(count):
            self.state.stats.record(FRAME_SECONDS)
            self.window.frame(FRAME_SECONDS)
            self.report.frames += 1

    def frames_until(self, condition) -> bool:
        """Draw frames until ``condition()`` holds, at most :data:`INPUT_FRAMES`; whether it did.

        X input reaches the window when the server has passed it on, a frame or more later.
        """
        for _ in range(INPUT_FRAMES):
            self.frames(1)
            if condition():
                return True
        return False

    def check(self, step: str, holds: bool, what: str) -> None:
        """Count a failure of ``step`` unless ``holds``."""
        if not holds:
            self.report.failures[f"{step}: {what}"] += 1

    def cycle(self, number: int) -> None:
        """One cycle of every step; an exception is counted and the next step goes on."""
        steps = [
            ("open", lambda: self.open(self.sets[number % len(self.sets)])),
            ("play", self.play),
            ("add chains", self.add_chains),
            ("drag", self.drag),
            ("ik options", self.switch_options),
            ("bake", self.bake),
            ("bad files", self.open_bad_files),
            ("drop motion", self.drop_motion),
            ("remove chains", self.remove_chains),
            ("resize", self.resize),
            ("xdotool", self.real_input),
        ]
        for name, step in steps:
            try:
                step()
            except Exception as error:  # a soak test counts everything that escapes
                where = traceback.extract_tb(error.__traceback__)[-1]
                place = f"{Path(where.filename).name}:{where.lineno}"
                self.report.failures[f"{name}: {type(error).__name__}: {error} ({place})"] += 1
        self.report.cycles += 1

    def open(self, paths: list[Path]) -> None:
        """Open a skeleton and its motions: the previous scene and its targets go."""
        from viewer.render.frame import frame_camera
        from viewer.window import open_files

        before = self.state.scene
        self.check("open", open_files(self.state, paths), self.state.message)
        frame_camera(self.state)
        self.check("open", self.state.scene is not before, "the scene was not replaced")
        self.check("open", not self.state.ik.targets, "targets kept across skeletons")
        self.frames()

    def play(self) -> None:
        """Play every motion at several speeds, looping and not, and step frames."""
        state = self.state
        for index in range(len(state.scene.motions)):
            state.select(index)
            for speed, loop in zip(SPEEDS, (True, False, True), strict=True):
                state.playback.speed, state.playback.loop = speed, loop
                state.playback.playing = True
                start = state.playback.position
                self.frames()
                moved = state.playback.position != start or not state.playback.playing
                self.check("play", moved or state.num_frames() < 2, "playback did not move")
            state.playback.step(5, state.num_frames())
            self.frames(1)
        state.playback.playing = False

    def add_chains(self) -> None:
        """Add the preset chains, then a bad one that must be refused."""
        from viewer.edit.commands import add_target

        state = self.state
        for text in CHAINS:
            add_target(state, text)
            self.frames()
        count = len(state.ik.targets)
        try:
            add_target(state, BAD_CHAIN)
        except ValueError:
            pass
        else:
            self.check("add chains", False, f"{BAD_CHAIN} was accepted")
        self.check("add chains", len(state.ik.targets) == count, "a bad chain changed the targets")
        self.frames()

    def move_targets(self, phase: float, reach: float) -> None:
        """Put every target on a circle round its start, ``reach`` times its chain's length."""
        skeleton = self.state.scene.skeleton
        for rank, target in enumerate(self.state.ik.targets):
            home = self.homes.setdefault(target, target.position.copy())
            length = float(skeleton.length[target.chain.bones].sum())
            angle = phase + rank
            offset = np.array([np.cos(angle), 0.5 * np.sin(2 * angle), np.sin(angle)])
            target.position = home + reach * length * offset

    def drag(self) -> None:
        """Drag every target along its scripted path, playing and paused, in reach and beyond."""
        state = self.state
        for frame in range(DRAG_FRAMES):
            state.playback.playing = frame >= DRAG_FRAMES // 2
            reach = 0.3 if frame % 10 < 7 else 2.5
            self.move_targets(frame * 0.15, reach)
            self.frames(1)
        state.playback.playing = False
        for target in state.ik.targets:
            position = target.position
            self.check("drag", np.isfinite(position).all(), "a target is not finite")

    def switch_options(self) -> None:
        """Each solver, limit mode and failure policy with other options varied; IK off and on."""
        state = self.state
        phase = 0.0
        for solver in SOLVER_NAMES:
            for limits in LIMIT_MODES:
                for on_failure in FAILURE_POLICIES:
                    state.ik.options = dataclasses.replace(
                        state.ik.options,
                        solver=solver,
                        limits=limits,
                        on_failure=on_failure,
                        step=float(self.rng.choice([0.05, 0.1, 0.5])),
                        damping=float(self.rng.choice([0.1, 0.25, 1.0])),
                        max_iterations=int(self.rng.choice([20, 200, 1000])),
                        restarts=int(self.rng.choice([0, 1, 4])),
                    )
                    state.ik.restart()
                    phase += 0.4
                    self.move_targets(phase, 0.3)
                    self.frames(2)
                    self.check("ik options", state.ik.used == state.ik.options, "not solved")
        for target in state.ik.targets:
            target.set_reference("world" if target.reference == "character" else "character")
            self.frames(1)
        state.ik.enabled = False
        self.frames(2)
        state.ik.enabled = True
        state.ik.options = dataclasses.replace(state.ik.options, solver="dls", max_iterations=200)
        self.frames(2)
        self.check("ik options", state.ik.enabled, f"IK switched itself off: {state.message}")

    def bake(self) -> None:
        """Bake the targets into a range of frames and save the motion as AMC."""
        from viewer.edit.bake_save import bake_selected, save_selected

        state = self.state
        state.select(0)
        state.seek_number(state.first_frame() + int(self.rng.integers(0, state.num_frames())))
        first = state.frame_number()
        state.ik_controls.bake_range = [first, min(first + BAKE_FRAMES, state.last_frame())]
        bake_selected(state)
        baked = state.messages.get("bake")
        self.check("bake", baked is not None and not baked.error, baked and baked.text)
        self.check("bake", bool(state.unsaved()), "bake left nothing unsaved")
        self.frames()
        state.ik_controls.save_path = str(self.folder / "soak-ik.amc")
        self.check("bake", save_selected(state), state.message)
        self.check("bake", not state.unsaved(), "unsaved after saving")
        state.ik_controls.save_path = ""
        self.frames()

    def open_bad_files(self) -> None:
        """Each bad file reports ``FILE:...: message`` and leaves everything as it was."""
        from viewer.window import open_files

        state = self.state
        state.seek_number(state.first_frame() + 3)
        for paths in self.bad:
            scene, motions = state.scene, list(state.scene.motions)
            targets, shown = list(state.ik.targets), (state.motion_index, state.playback.frame)
            opened = open_files(state, paths)
            self.frames(2)
            name = paths[-1].name
            self.check("bad files", not opened, f"{name} opened")
            self.check("bad files", state.message_is_error, f"{name}: no error shown")
            self.check("bad files", name in state.message, f"{name} not named: {state.message}")
            same = state.scene is scene and state.scene.motions == motions
            self.check("bad files", same, f"{name} changed the scene")
            self.check("bad files", state.ik.targets == targets, f"{name} changed the targets")
            now = (state.motion_index, state.playback.frame)
            self.check("bad files", now == shown, f"{name} changed the frame shown")

    def drop_motion(self) -> None:
        """Drop the scene's first motion file on the window again: it is appended."""
        count = len(self.state.scene.motions)
        self.window.on_drop(self.window.window, [str(self.state.scene.motions[0].path)])
        self.frames()
        added = len(self.state.scene.motions) == count + 1
        self.check("drop motion", added, f"not added: {self.state.message}")

    def resize(self) -> None:
        """Resize the window (the renderer's targets and the panels follow), then back."""
        import glfw

        width, height = self.size
        for size in ((width + 160, height + 120), (800, 500), (width, height)):
            glfw.set_window_size(self.window.window, *size)
            self.frames(2)
        shown = tuple(glfw.get_window_size(self.window.window))
        self.check("resize", shown == self.size, f"the window is {shown}, not {self.size}")

    def empty_point(self) -> tuple[int, int]:
        """A point of the 3D view with the cursor moved onto it and no target or joint under it:
        a press there orbits (on a joint it would pose the body)."""
        from imgui_bundle import imgui

        controls, width, height = self.state.ik_controls, self.size[0], self.size[1]

        def at(point: tuple[int, int]) -> bool:
            mouse = imgui.get_io().mouse_pos
            return (round(mouse.x), round(mouse.y)) == point

        for share in (0.5, 0.3, 0.7, 0.2, 0.8):
            point = (width // 2, round(height * share))
            xdotool(self.display, "mousemove", "--window", self.window_id, *map(str, point))
            # ImGui takes queued input one event per frame: the hover is judged once it has this.
            self.frames_until(lambda p=point: at(p))
            self.frames(1)
            if controls.hovered is None and controls.hovered_joint is None:
                break
        return point

    def real_input(self) -> None:
        """Space twice, F12 and a mouse drag on the 3D view (orbit), through the X server."""
        state, display, window = self.state, self.display, self.window_id
        xdotool(display, "windowfocus", "--sync", window)
        state.messages.pop("view", None)
        xdotool(display, "key", "F12")
        saved = self.frames_until(lambda: "view" in state.messages)
        shot = state.messages.get("view")
        self.check("xdotool", saved and not shot.error, f"F12 saved no screenshot: {shot}")
        for _ in range(2):
            playing = state.playback.playing
            xdotool(display, "key", "space")
            toggled = self.frames_until(lambda p=playing: state.playback.playing != p)
            self.check("xdotool", toggled, "space did not toggle play")
        yaw = state.camera.yaw
        centre_x, centre_y = self.empty_point()
        xdotool(display, "mousedown", "1")
        self.frames(1)
        for step in range(1, 6):
            xdotool(
                display, "mousemove", "--window", window, str(centre_x + 20 * step), str(centre_y)
            )
            self.frames(1)
        xdotool(display, "mouseup", "1")
        orbited = self.frames_until(lambda: state.camera.yaw != yaw)
        self.check("xdotool", orbited, "the mouse drag did not orbit")
        self.frames(2)

    def remove_chains(self) -> None:
        """Remove the targets one by one, from the middle."""
        from viewer.edit.commands import remove_target

        state = self.state
        while state.ik.targets:
            remove_target(state, len(state.ik.targets) // 2)
            self.frames(2)
        self.homes.clear()
        self.check("remove chains", state.ik.solution is None, "a solution is left")

    def close(self) -> None:
        """Close the window."""
        self.window.close()


def filling(history) -> bool:
    """Whether the undo history holds less than :data:`HISTORY_FULL` of its byte and step limits."""
    return (
        history.nbytes < HISTORY_FULL * history.limit
        and len(history.undo_names) < HISTORY_FULL * history.steps
    )


def soak(
    minutes: float | None = None,
    cycles: int | None = None,
    warmup_cycles: int = WARMUP_CYCLES,
    size: tuple[int, int] = WINDOW_SIZE,
    data: Path = SAMPLE_DATA,
    samples: int | None = None,
) -> SoakReport:
    """Run the soak cycle on ``$DISPLAY`` for ``minutes`` (after warm-up) or ``cycles`` in all.

    A timed run goes on to the end of a round of the scene sets (each cycle
    opens the next), so that RSS is measured at the end on the scene it was
    measured on after the warm-up.

    Parameters
    ----------
    minutes : float, optional
        Wall time to run after the warm-up; :data:`DEFAULT_MINUTES` without ``cycles``.
    cycles : int, optional
        Run exactly this many cycles, warm-up included, instead.
    warmup_cycles : int
        Cycles before RSS is first measured (numba kernels, GL and ImGui caches
        fill up); a timed run goes on, a round of scene sets at a time, until
        the undo history holds :data:`HISTORY_FULL` of either limit.
    size : tuple of int
        Window size in screen points.
    data : Path
        Folder of the CMU sample files.
    samples : int, optional
        MSAA samples per pixel; the viewer's default if omitted.

    Returns
    -------
    report : SoakReport
    """
    began = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="soak-") as folder:
        run = Soak(Path(folder), size, data, samples)
        try:
            rounds = len(run.sets)
            history = run.state.history
            number = 0
            while number < warmup_cycles or (
                cycles is None
                and number < MAX_WARMUP_CYCLES
                and (filling(history) or number % rounds != 0)
            ):
                run.cycle(number)
                number += 1
            warmup_cycles = number
            run.report.history_start = history.nbytes / 2**20
            run.report.rss_start = settled_rss()
            run.report.rss_frames.append((run.report.frames, run.report.rss_start))
            deadline = time.monotonic() + 60.0 * (minutes or DEFAULT_MINUTES)

            def more(number: int) -> bool:
                """Whether to run cycle ``number``: time left, or a round of scenes unfinished."""
                if cycles is not None:
                    return number < cycles
                return time.monotonic() < deadline or (number - warmup_cycles) % rounds != 0

            number = warmup_cycles
            while more(number):
                run.cycle(number)
                number += 1
                if (number - warmup_cycles) % rounds == 0:
                    run.report.rss_frames.append((run.report.frames, settled_rss()))
            run.report.rss_end = settled_rss()
            run.report.history_end = history.nbytes / 2**20
        finally:
            run.close()
    run.report.minutes = (time.monotonic() - began) / 60.0
    return run.report


def print_report(report: SoakReport) -> None:
    """The figures and the failures, one line each."""
    print(
        f"soak: {report.frames} frames, {report.cycles} cycles, {report.minutes:.1f} minutes; "
        f"RSS after warm-up {report.rss_start:.1f} MiB, at the end {report.rss_end:.1f} MiB "
        f"({100 * report.growth:+.1f}%, limit +{100 * MAX_GROWTH:.0f}%); undo history "
        f"{report.history_start:.1f} MiB after warm-up, {report.history_end:.1f} MiB at the end"
    )
    slope = report.kib_per_thousand_frames()
    if slope is not None:
        low, high = min(r for _, r in report.rss_frames), max(r for _, r in report.rss_frames)
        print(
            f"soak: RSS after each round of scenes {low:.1f} to {high:.1f} MiB, "
            f"trend {slope:+.0f} KiB per 1000 frames"
        )
    for failure, count in report.failures.most_common():
        print(f"  FAILED {count}x {failure}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--minutes",
        type=float,
        default=float(os.environ.get("SOAK_MINUTES", DEFAULT_MINUTES)),
        help="wall time after the warm-up (default: $SOAK_MINUTES or %(default)s)",
    )
    parser.add_argument("--cycles", type=int, help="run this many cycles in all instead")
    parser.add_argument("--warmup-cycles", type=int, default=WARMUP_CYCLES)
    parser.add_argument("--msaa", type=int, help="MSAA samples (default: the viewer's)")
    arguments = parser.parse_args()
    import pytest

    try:
        with xvfb() as display:
            os.environ["DISPLAY"] = display
            report = soak(
                arguments.minutes,
                arguments.cycles,
                arguments.warmup_cycles,
                samples=arguments.msaa,
            )
    except pytest.skip.Exception as why:
        print(f"soak: cannot run: {why}", file=sys.stderr)
        return 2
    print_report(report)
    return 1 if report.failures or report.growth > MAX_GROWTH else 0


if __name__ == "__main__":
    sys.exit(main())
