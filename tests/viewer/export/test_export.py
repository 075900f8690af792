"""Video, GIF and PNG-sequence export (``--headless --video`` and the job behind the panel).

Decodes what was written (imageio-ffmpeg's ffmpeg for MP4, Pillow for GIF
and PNG) and compares frames with headless screenshots of the same frames.
"""

from __future__ import annotations

import gc
import threading
import time
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image
from pygltflib import GLTF2

from kinematics import joint_positions, read_amc, read_asf, read_gltf
from kinematics.core.frame_range import FrameRange
from viewer.app import initial_state, main
from viewer.edit.commands import add_target
from viewer.export import job as export_module
from viewer.export.encoders import GifWriter
from viewer.export.job import (
    GROUND,
    Export,
    ExportRunner,
    run_export,
    sample_indices,
    settings_for,
)
from viewer.render.frame import current_points, frame_camera, update_ik
from viewer.render.headless import OffscreenView

ASSETS = Path(__file__).resolve().parents[3] / "assets"
FILES = [str(ASSETS / "skeleton.asf"), str(ASSETS / "walk.amc")]  # 360 frames at 120 fps
SIZE = (320, 240)


def decode_mp4(path: Path) -> tuple[dict, list[np.ndarray]]:
    """The metadata and every frame (RGB, (H, W, 3) uint8) of a video."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]
    return meta, frames


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """Peak signal-to-noise ratio of two uint8 images, dB."""
    mse = np.mean((a.astype(float) - b.astype(float)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


def png(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def camera_image(first: int, number: int) -> np.ndarray:
    """Frame ``number`` rendered as a headless export from ``first`` frames it.

    The camera is framed on ``first`` as ``--screenshot --frame first`` frames
    it, then moved with the root along the floor ("Follow root").
    """
    state = initial_state([Path(f) for f in FILES], first)
    state.playback.playing = False
    update_ik(state)
    frame_camera(state)
    start = current_points(state).end[0] * GROUND
    state.seek_number(number)
    state.camera.target = state.camera.target + current_points(state).end[0] * GROUND - start
    view = OffscreenView(SIZE, samples=0)
    try:
        return view.render(state)
    finally:
        view.release()


def export(tmp_path: Path, name: str, *options: str) -> Path:
    out = tmp_path / name
    size = f"{SIZE[0]}x{SIZE[1]}"
    code = main(
        ["--headless", "--video", str(out), "--size", size, "--msaa", "0", *options, *FILES]
    )
    assert code == 0
    return out


# -- sampling in time ---------------------------------------------------------


def test_at_the_motion_rate_every_frame_is_taken():
    np.testing.assert_array_equal(sample_indices(5, 14, 120.0, 120.0), np.arange(5, 15))


@pytest.mark.parametrize(
    "rate, fps, first, last",
    [(120.0, 30.0, 0, 359), (120.0, 25.0, 0, 359), (120.0, 50.0, 3, 100), (30.0, 29.97, 0, 99)],
)
def test_a_lower_rate_takes_the_nearest_frame_of_each_time(rate, fps, first, last):
    indices = sample_indices(first, last, rate, fps)
    times = np.arange(len(indices)) / fps
    assert len(indices) == int((last - first) * fps / rate + 1e-9) + 1
    assert indices[0] == first and indices[-1] <= last and np.all(np.diff(indices) >= 1)
    assert np.all(np.abs((indices - first) / rate - times) <= 0.5 / rate + 1e-12)
    assert (last - indices[-1]) / rate < 1 / fps, "no time slot left out at the end"


# -- MP4, GIF, PNG sequence ---------------------------------------------------


def test_mp4_has_the_frames_size_and_rate_asked_and_matches_screenshots(tmp_path):
    out = export(tmp_path, "walk.mp4", "--frames", "10:49")
    meta, frames = decode_mp4(out)
    assert len(frames) == 40 and meta["fps"] == 120 and tuple(meta["size"]) == SIZE
    shot = tmp_path / "first.png"
    size = f"{SIZE[0]}x{SIZE[1]}"
    args = ["--headless", "--screenshot", str(shot), "--frame", "10", "--size", size]
    assert main([*args, "--msaa", "0", *FILES]) == 0
    assert psnr(frames[0], png(shot)) >= 30
    assert psnr(frames[-1], camera_image(10, 49)) >= 30
    assert psnr(frames[0], frames[-1]) < 30, "the frames differ: the test can fail"


def test_mp4_at_a_lower_rate_samples_the_motion_in_time(tmp_path):
    out = export(tmp_path, "slow.mp4", "--frames", "1:120", "--fps", "30")
    meta, frames = decode_mp4(out)
    assert len(frames) == 30 and meta["fps"] == 30
    assert psnr(frames[-1], camera_image(1, 117)) >= 30  # 1 + round(29 * 4)


def test_a_frames_step_sets_the_rate(tmp_path):
    meta, frames = decode_mp4(export(tmp_path, "step.mp4", "--frames", "1:40:4"))
    assert len(frames) == 10 and meta["fps"] == 30


def test_gltf_export_writes_the_range_of_the_motion_with_its_mesh(tmp_path):
    out = export(tmp_path, "walk.glb", "--frames", "10:49")
    character, motions = read_gltf(out)
    (motion,) = motions.values()
    assert motion.num_frames == 40 and motion.frame_rate == 120
    source = read_asf(FILES[0])
    walk = read_amc(FILES[1], source)
    assert character.joint_names == source.joint_names
    ours = joint_positions(source, walk)[9:49] * source.metres_per_unit  # metres, y up
    theirs = joint_positions(character, motion)
    assert np.abs(theirs - ours).max() < 1e-6 * np.ptp(ours[..., 1])
    assert GLTF2().load(str(out)).meshes, "the capsules are there for tools that show meshes"


def test_gif_has_the_frames_and_the_duration_of_each(tmp_path):
    out = export(tmp_path, "walk.gif", "--frames", "1:100", "--fps", "25")
    gif = Image.open(out)
    assert gif.n_frames == 21 and gif.size == SIZE  # t = 0, 0.04, ..., 0.8 s of 0.825 s
    durations = []
    for index in range(gif.n_frames):
        gif.seek(index)
        durations.append(gif.info["duration"])
    assert durations == [40] * 21
    gif.seek(0)
    assert psnr(np.asarray(gif.convert("RGB")), camera_image(1, 1)) >= 25  # 128 colours


def test_gif_rate_defaults_to_25_and_the_file_is_small(tmp_path):
    out = export(tmp_path, "short.gif", "--frames", "1:120")
    assert Image.open(out).n_frames == 25
    assert out.stat().st_size < 1_000_000


def test_png_sequence_is_named_by_the_motion_frame_numbers(tmp_path):
    export(tmp_path, "walk_%04d.png", "--frames", "10:20", "--fps", "60")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [f"walk_{n:04d}.png" for n in range(10, 21, 2)]
    assert psnr(png(tmp_path / "walk_0020.png"), camera_image(10, 20)) == float("inf")


def test_overlays_draw_in_their_corners_and_only_when_asked(tmp_path):
    plain = export(tmp_path, "plain_%d.png", "--frames", "5", "--chain", "lhumerus:lhand")
    marked = export(
        tmp_path,
        "marked_%d.png",
        "--frames",
        "5",
        "--overlay",
        "frame,error,plot",
        "--chain",
        "lhumerus:lhand",
        "--target",
        "5,15,5",
    )
    plain, marked = png(plain.parent / "plain_5.png"), png(marked.parent / "marked_5.png")
    height, width = SIZE[1], SIZE[0]
    assert not np.array_equal(
        plain[: height // 8, : width // 3], marked[: height // 8, : width // 3]
    )
    corner = (slice(height * 3 // 4, None), slice(width * 3 // 4, None))
    assert not np.array_equal(plain[corner], marked[corner])


# -- bad input: one line, exit 2, nothing rendered or written -------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["--video", "/nonexistent/out.mp4"], "cannot write /nonexistent/out.mp4: the folder"),
        (["--video", "{tmp}/out.avi"], "the names that work are OUT.mp4, OUT.gif, OUT_%04d"),
        (["--video", "{tmp}/out.png"], "needs one frame number field"),
        (["--video", "{tmp}/out.mp4", "--frames", "50:10"], "the first frame 50 comes after"),
        (["--video", "{tmp}/out.mp4", "--size", "321x240"], "needs an even width and height"),
        (["--video", "{tmp}/out.mp4", "--frames", "1:5000"], "frame 5000 is not in walk.amc"),
        (["--video", "{tmp}/out.mp4", "--frames", "0:10"], "frame 0 is not in walk.amc"),
        (["--video", "{tmp}/out.mp4", "--fps", "240"], "more than the 120 frames per second"),
        (["--video", "{tmp}/out.mp4", "--fps", "0"], "a positive number of frames per second"),
        (["--video", "{tmp}/out.gif", "--fps", "30"], "whole number of hundredths"),
        (["--video", "{tmp}/out.mp4", "--frames", "1:9:2", "--fps", "5"], "not both"),
        (["--video", "{tmp}/out.mp4", "--overlay", "clock"], "unknown overlay 'clock'"),
        (["--video", "{tmp}/out.mp4", "--target-to", "1,2,3"], "1 --target-to for 0 --chain"),
        (["--video", "{tmp}/out.mp4", "--frame", "3"], "a video takes --frames FIRST:LAST"),
        (["--video", "{tmp}/out.mp4", "--screenshot", "{tmp}/a.png"], "not both"),
    ],
)
def test_bad_export_is_one_line_exit_2_before_rendering(
    tmp_path, capsys, monkeypatch, args, message
):
    def no_rendering(*_args, **_kwargs):
        raise AssertionError("rendering started")

    monkeypatch.setattr(export_module, "OffscreenView", no_rendering)
    words = [a.format(tmp=tmp_path) for a in args]
    try:
        code = main(["--headless", *words, *FILES])
    except SystemExit as stop:  # the parser's errors
        code = stop.code
    assert code == 2
    error = capsys.readouterr().err
    assert message in error and len(error.splitlines()) == 1, error
    assert list(tmp_path.iterdir()) == []


def test_video_needs_headless(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--video", "out.mp4", *FILES])
    assert stop.value.code == 2
    assert "--video needs --headless" in capsys.readouterr().err


# -- the job: cancel, failure, dragged targets ----------------------------------


def job_state():
    state = initial_state([Path(f) for f in FILES])
    state.playback.playing = False
    return state


@pytest.mark.parametrize("name", ["out.mp4", "out.gif", "out_%04d.png"])
def test_a_cancelled_export_leaves_nothing(tmp_path, name):
    state = job_state()
    settings = settings_for(state, tmp_path / name, SIZE, FrameRange(1, 60))
    view = OffscreenView(SIZE, samples=0)
    try:
        job = Export(state, settings, view)
        for _ in range(5):
            job.step()
        assert job.progress.done == 5 and job.progress.frame == 1 + job.indices[4]
        assert job.progress.seconds_left is not None and not job.finished
        job.cancel()
    finally:
        view.release()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["out.mp4", "out.gif", "out_%04d.png"])
def test_a_failed_export_leaves_nothing(tmp_path, monkeypatch, name):
    state = job_state()
    settings = settings_for(state, tmp_path / name, SIZE, FrameRange(1, 30))
    calls = []
    render = OffscreenView.render

    def failing(self, shown):
        calls.append(1)
        if len(calls) > 3:
            raise OSError("disk full")
        return render(self, shown)

    monkeypatch.setattr(OffscreenView, "render", failing)
    with pytest.raises(OSError, match="disk full"):
        run_export(state, settings, samples=0)
    assert list(tmp_path.iterdir()) == []


def test_a_target_is_dragged_to_its_end_over_the_export(tmp_path):
    state = job_state()
    add_target(state, "lhumerus:lhand@world")
    start = state.ik.targets[0].position.copy()
    end = start + np.array([3.0, 4.0, 2.0])
    settings = settings_for(
        state, tmp_path / "drag.gif", SIZE, FrameRange(1, 40), None, None, (end,)
    )
    view = OffscreenView(SIZE, samples=0)
    try:
        job = Export(state, settings, view)
        positions = []
        while not job.finished:
            job.step()
            positions.append(job.state.ik.targets[0].position.copy())
        job.finish()
    finally:
        view.release()
    np.testing.assert_allclose(positions[0], start)
    np.testing.assert_allclose(positions[-1], end)
    np.testing.assert_allclose(state.ik.targets[0].position, start, err_msg="the viewer's own")
    assert job.state.ik.targets[0].error() < 0.01
    assert (tmp_path / "drag.gif").exists()


def test_target_to_takes_negative_coordinates_and_a_gif_rate_of_thirds(tmp_path):
    out = tmp_path / "drag.gif"
    args = ["--headless", "--video", str(out), "--size", "64x48", "--frames", "1:40"]
    args += ["--fps", "33.3", "--chain", "rclavicle:rhand", "--target-to", "-10", "24", "7"]
    assert main([*args, *FILES]) == 0
    gif = Image.open(out)
    assert gif.n_frames == 11 and gif.info["duration"] == 30


def test_panel_messages_use_the_panel_words():
    from viewer.export.job import in_panel_words

    assert (
        in_panel_words("--frames: the range holds no frame") == "Frames: the range holds no frame"
    )
    assert in_panel_words("--size 321x240: H.264 video needs an even width and height").startswith(
        "Size 321x240"
    )
    assert "--" not in in_panel_words("give either a --frames step or --fps, not both")


# -- streaming, and finishing off the window's thread ----------------------------


def live_images() -> int:
    """How many Pillow images exist now."""
    gc.collect()
    return sum(isinstance(thing, Image.Image) for thing in gc.get_objects())


def moving_block(number: int) -> np.ndarray:
    """Frame ``number`` of a test animation: a block moving over a strip of its 8 colours."""
    colours = np.array([[255 * (k & 1), 255 * (k >> 1 & 1), 255 * (k >> 2 & 1)] for k in range(8)])
    image = np.zeros((48, 64, 3), dtype=np.uint8)
    image[40:] = np.repeat(colours, 8, axis=0)[None]
    image[number % 30 : number % 30 + 10, number % 50 : number % 50 + 14] = colours[number % 8]
    return image


def test_the_gif_writer_streams_frames_and_holds_one_whatever_the_length(tmp_path):
    writer = GifWriter(tmp_path / "block.gif", (64, 48), 25.0)
    held, sizes = [], []
    for number in range(60):
        writer.write(moving_block(number), number)
        held.append(live_images())
        sizes.append(sum(path.stat().st_size for path in tmp_path.iterdir()))
    assert max(held) - held[0] <= 2, "images kept: memory would grow with the frame count"
    assert writer.finish() and [p.name for p in tmp_path.iterdir()] == ["block.gif"]
    assert sizes[-1] > (tmp_path / "block.gif").stat().st_size / 2, "encoded as frames come"
    gif = Image.open(tmp_path / "block.gif")
    assert gif.n_frames == 60 and gif.info["loop"] == 0
    for number in (0, 1, 29, 30, 59):
        gif.seek(number)
        assert gif.info["duration"] == 40
        np.testing.assert_array_equal(np.asarray(gif.convert("RGB")), moving_block(number))


class WindowContext:
    """A standalone GL context standing in for the window's: with a ``screen`` to go back to."""

    def __init__(self, ctx):
        self._ctx = ctx
        self.screen = ctx.simple_framebuffer((16, 16))

    def __getattr__(self, name):
        return getattr(self._ctx, name)


@pytest.fixture
def held_finish(monkeypatch):
    """Every GIF writer's ``finish`` waits for ``release`` and notes its thread in ``threads``."""
    release, threads = threading.Event(), []
    finish = GifWriter.finish

    def held(self, cancelled=None):
        threads.append(threading.current_thread())
        release.wait(timeout=10)  # a safety only: the test releases it
        return finish(self, cancelled)

    monkeypatch.setattr(GifWriter, "finish", held)
    return release, threads


def window_export(tmp_path):
    """A runner on a stand-in window context and a state asking for a short GIF export."""
    view = OffscreenView((16, 16), samples=0)
    state = job_state()
    controls = state.export
    controls.path, controls.frames = str(tmp_path / "out.gif"), [1, 20]
    controls.size = [64, 48]
    runner = ExportRunner(WindowContext(view.ctx))
    runner.advance(state, start=True)  # the panel's Export, as the window carries it out
    return view, state, runner


def advance_until(runner, state, done, most=2000) -> int:
    """Window frames until ``done()`` (at most ``most``): each is one ``advance``."""
    for count in range(most):
        if done():
            return count
        runner.advance(state)
        time.sleep(0.001)  # the window's frame; the worker thread runs meanwhile
    raise AssertionError(f"not done after {most} window frames")


def test_the_window_finishes_an_export_on_a_worker_thread_and_keeps_drawing(tmp_path, held_finish):
    release, threads = held_finish
    view, state, runner = window_export(tmp_path)
    try:
        advance_until(runner, state, lambda: bool(threads))
        assert threads[0] is not threading.main_thread(), "finish ran on the window's thread"
        for _ in range(5):  # the window keeps drawing while the file is finished
            runner.advance(state)
        assert runner.running and state.export.progress.finishing
        assert state.messages["files"].text == "finishing out.gif..."
        assert not (tmp_path / "out.gif").exists(), "nothing is in place before the end"
        release.set()
        more = advance_until(runner, state, lambda: not runner.running)
    finally:
        release.set()
        runner.close()
        view.release()
    assert more >= 1 and state.export.progress is None
    message = state.messages["files"].text
    assert message.startswith("saved") and "(4 frames, 25 fps)" in message  # 1 to 20 at 25 fps
    assert [p.name for p in tmp_path.iterdir()] == ["out.gif"]
    assert Image.open(tmp_path / "out.gif").n_frames == 4


def test_cancel_while_finishing_writes_nothing(tmp_path, held_finish):
    release, threads = held_finish
    view, state, runner = window_export(tmp_path)
    try:
        advance_until(runner, state, lambda: bool(threads))
        runner.advance(state, cancel=True)
        release.set()
        advance_until(runner, state, lambda: not runner.running)
    finally:
        release.set()
        runner.close()
        view.release()
    assert "export cancelled" in state.messages["files"].text
    assert list(tmp_path.iterdir()) == [], "no file, and no temporary file"


def test_the_panel_exports_gltf_at_once_without_rendering(tmp_path):
    state = job_state()
    controls = state.export
    controls.path, controls.frames = str(tmp_path / "walk.glb"), [1, 20]
    runner = ExportRunner(None)  # no GL context: nothing is rendered
    runner.advance(state, start=True)
    assert not runner.running
    message = state.messages["files"].text
    assert message.startswith("exported frames 1-20 to") and "glTF" in message
    (motion,) = read_gltf(tmp_path / "walk.glb")[1].values()
    assert motion.num_frames == 20
    assert [p.name for p in tmp_path.iterdir()] == ["walk.glb"]
