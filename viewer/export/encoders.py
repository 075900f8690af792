"""Writers of exported frames: H.264 MP4, animated GIF, numbered PNG files.

Each writer takes RGB images one by one, passing each on to its encoder as
it comes (none keeps the frames), and puts nothing at the output path until
:meth:`finish`: frames go to a temporary file (or folder) beside it, renamed
over the path at the end, so a cancelled or failed export (:meth:`abort`, or
``finish(cancelled)``) leaves no partial file behind. ``finish`` may run on
another thread than ``write`` (the window finishes on a worker thread).
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np
from PIL import GifImagePlugin, Image

FORMATS = {
    "mp4": "H.264 video",
    "gif": "animated GIF",
    "png": "numbered PNG files",
    "glb": "glTF 2.0: the motion on its skeleton, with a skinned capsule mesh",
}
"""Export formats by name, as the Files panel lists them."""
PNG_PATTERN = re.compile(r"%0?\d*d")
"""The frame number field of an image-sequence name (``OUT_%04d.png``)."""
MP4_OPTIONS = ["-crf", "18", "-preset", "veryfast", "-movflags", "+faststart", "-f", "mp4"]
"""ffmpeg output options: near-transparent quality, fast enough to keep up with the renderer."""
GIF_COLORS = 128
"""Palette size of a GIF: the scene's few hues with smooth shading, small files."""


def export_format(path: str | Path) -> str:
    """The format (a key of :data:`FORMATS`) an output name asks for.

    ``NAME.mp4`` is H.264 video, ``NAME.gif`` an animated GIF, a ``.png``
    name with one ``%d`` field (``NAME_%04d.png``) a sequence of PNG files,
    and ``NAME.glb`` or ``NAME.gltf`` the motion itself as glTF (``"glb"``).

    Raises
    ------
    ValueError
        For any other name, listing the names that work.
    """
    name = Path(path).name
    suffix = Path(name).suffix.lower()
    fields = len(PNG_PATTERN.findall(name))
    if suffix in (".mp4", ".gif") and "%" not in name:
        return suffix[1:]
    if suffix in (".glb", ".gltf"):
        return "glb"
    if suffix == ".png" and fields == 1 and name.count("%") == 1:
        return "png"
    if suffix == ".png":
        return _refuse(path, "an image sequence needs one frame number field, as in OUT_%04d.png")
    return _refuse(path, "the names that work are OUT.mp4, OUT.gif, OUT_%04d.png and OUT.glb")


def _refuse(path: str | Path, reason: str):
    raise ValueError(f"cannot export to {path}: {reason}")


def gif_frame_rates(most: float) -> list[float]:
    """The GIF frame rates up to ``most`` fps, fastest first.

    A GIF frame lasts a whole number of hundredths of a second, and browsers
    slow down frames shorter than 2 hundredths: 50, 33.3, 25, 20, ... fps.
    """
    return [100 / hundredths for hundredths in range(2, 101) if 100 / hundredths <= most]


def check_gif_rate(fps: float) -> None:
    """``ValueError`` unless a GIF can play at ``fps`` frames per second."""
    hundredths = 100 / fps
    if fps > 50 * (1 + 1e-9) or abs(hundredths - round(hundredths)) > 0.01:
        shown = ", ".join(f"{rate:.4g}" for rate in gif_frame_rates(50)[:6])
        raise ValueError(
            f"--fps {fps:g}: a GIF frame lasts a whole number of hundredths of a second, "
            f"so a GIF plays at {shown}, ... fps"
        )


class Mp4Writer:
    """H.264 in MP4, yuv420p, through the ffmpeg binary that imageio-ffmpeg ships.

    Parameters
    ----------
    path : Path
        The video to write; replaced only by :meth:`finish`.
    size : tuple of int
        Width and height in pixels, both even.
    fps : float
        Frames per second of the video.
    """

    def __init__(self, path: Path, size: tuple[int, int], fps: float):
        import imageio_ffmpeg

        if size[0] % 2 or size[1] % 2:
            raise ValueError(f"H.264 needs an even width and height, got {size[0]}x{size[1]}")
        self.path, self.size = path, size
        self.temporary = _temporary_file(path, ".mp4")
        self._frames = imageio_ffmpeg.write_frames(
            str(self.temporary),
            size,
            fps=Fraction(fps).limit_denominator(1001),
            codec="libx264",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=1,
            ffmpeg_log_level="error",
            output_params=MP4_OPTIONS,
        )
        self._frames.send(None)

    def write(self, image: np.ndarray, number: int) -> None:
        """Add ``image``, RGB (H, W, 3) uint8, as the next frame (``number`` is unused)."""
        self._frames.send(np.ascontiguousarray(image))

    def finish(self, cancelled=None) -> bool:
        """Wait for ffmpeg to finish the file and move it to :attr:`path`.

        Parameters
        ----------
        cancelled : callable, optional
            Asked before the file is put in place; when it returns True the
            temporary file is removed instead (as :meth:`abort`).

        Returns
        -------
        written : bool
            Whether the file is in place.
        """
        try:
            self._frames.close()
            if cancelled is not None and cancelled():
                self.abort()
                return False
            os.replace(self.temporary, self.path)
        except (OSError, RuntimeError) as error:
            self.abort()
            raise OSError(f"cannot write {self.path}: {error}") from None
        return True

    def abort(self) -> None:
        """Stop ffmpeg and remove the temporary file."""
        try:
            self._frames.close()
        except (OSError, RuntimeError):
            pass  # ffmpeg already failed; the file goes anyway
        self.temporary.unlink(missing_ok=True)


class GifWriter:
    """An animated GIF, looping, with one palette made for the scene, written as frames come.

    The palette is an adaptive one (median cut) of the first frame, whose
    colours (sky, floor, bones, targets) the later frames share; frames are
    mapped to it without dithering, which keeps the file small. Each frame
    is encoded when it is written (only the rectangle that changed since the
    previous frame) into a temporary file beside :attr:`path`, so the writer
    holds one frame whatever the length of the export, and :meth:`finish`
    only ends the file and renames it.

    Parameters
    ----------
    path : Path
    size : tuple of int
        Width and height in pixels.
    fps : float
        Frames per second; one of :func:`gif_frame_rates`.
    """

    def __init__(self, path: Path, size: tuple[int, int], fps: float):
        check_gif_rate(fps)
        self.path, self.size = path, size
        self.duration_ms = 10 * round(100 / fps)
        self.temporary = _temporary_file(path, ".gif")
        self._stream = open(self.temporary, "wb")  # noqa: SIM115 (closed by finish or abort)
        self._palette: Image.Image | None = None
        self._previous: np.ndarray | None = None

    def write(self, image: np.ndarray, number: int) -> None:
        """Encode ``image``, RGB (H, W, 3) uint8, as the next frame (``number`` is unused)."""
        rgb = Image.fromarray(image)
        if self._palette is None:
            self._palette = rgb.quantize(GIF_COLORS, Image.Quantize.MEDIANCUT)
            header, _ = GifImagePlugin.getheader(self._palette.copy(), info={"loop": 0})
            self._stream.writelines(header)
        frame = rgb.quantize(palette=self._palette, dither=Image.Dither.NONE)
        indices = np.asarray(frame)
        box = changed_box(self._previous, indices)
        self._previous = indices
        part = frame if box == (0, 0, *frame.size) else frame.crop(box)
        self._stream.writelines(
            GifImagePlugin.getdata(part, offset=box[:2], duration=self.duration_ms)
        )
        self._stream.flush()  # the frame is on its way to the disk, not kept here

    def finish(self, cancelled=None) -> bool:
        """End the GIF and move it to :attr:`path`.

        Parameters
        ----------
        cancelled : callable, optional
            Asked before the file is put in place; when it returns True the
            temporary file is removed instead (as :meth:`abort`).

        Returns
        -------
        written : bool
            Whether the file is in place.
        """
        try:
            self._stream.write(b";")  # the GIF trailer
            self._stream.close()
            if cancelled is not None and cancelled():
                self.abort()
                return False
            os.replace(self.temporary, self.path)
        except OSError as error:
            self.abort()
            raise OSError(f"cannot write {self.path}: {error}") from None
        return True

    def abort(self) -> None:
        """Close and remove the temporary file."""
        self._stream.close()
        self.temporary.unlink(missing_ok=True)


def changed_box(previous: np.ndarray | None, image: np.ndarray) -> tuple[int, int, int, int]:
    """The rectangle of ``image`` that differs from ``previous``, as ``(left, top, right, bottom)``.

    Parameters
    ----------
    previous : ndarray, shape (H, W), or None
        The frame before (None: the whole of ``image`` is new).
    image : ndarray, shape (H, W)
        Pixels, e.g. palette indices.

    Returns
    -------
    box : tuple of int
        Pixel bounds, right and bottom excluded; the top-left pixel alone
        when nothing changed (a GIF frame holds at least one pixel).
    """
    height, width = image.shape[:2]
    if previous is None:
        return (0, 0, width, height)
    changed = previous != image
    rows, columns = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if len(rows) == 0:
        return (0, 0, 1, 1)
    return (int(columns[0]), int(rows[0]), int(columns[-1]) + 1, int(rows[-1]) + 1)


class PngSequenceWriter:
    """One PNG file per frame, named by the motion file's frame number.

    Files go to a temporary folder beside the first and are moved next to it
    by :meth:`finish`.

    Parameters
    ----------
    path : Path
        A name with one ``%d`` field, e.g. ``OUT_%04d.png``.
    size : tuple of int
        Width and height in pixels.
    fps : float
        Unused (image files have no rate).
    """

    def __init__(self, path: Path, size: tuple[int, int], fps: float):
        self.path, self.size = path, size
        self.folder = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
        self._written: list[str] = []

    def write(self, image: np.ndarray, number: int) -> None:
        """Save ``image``, RGB (H, W, 3) uint8, as the file of frame ``number``."""
        name = self.path.name % number
        Image.fromarray(image).save(self.folder / name, format="PNG")
        self._written.append(name)

    def finish(self, cancelled=None) -> bool:
        """Move every file into place.

        Parameters
        ----------
        cancelled : callable, optional
            Asked before the file is put in place; when it returns True the
            temporary folder is removed instead (as :meth:`abort`).

        Returns
        -------
        written : bool
            Whether the files are in place.
        """
        if cancelled is not None and cancelled():
            self.abort()
            return False
        for name in self._written:
            os.replace(self.folder / name, self.path.parent / name)
        shutil.rmtree(self.folder, ignore_errors=True)
        return True

    def abort(self) -> None:
        """Remove the temporary folder and the files in it."""
        shutil.rmtree(self.folder, ignore_errors=True)


WRITERS = {"mp4": Mp4Writer, "gif": GifWriter, "png": PngSequenceWriter}
"""The writer class of each format."""


def _temporary_file(path: Path, suffix: str) -> Path:
    """A new empty hidden file beside ``path`` (removed by the caller), with ``open``'s mode."""
    handle, name = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=f".tmp{suffix}", dir=path.parent
    )
    os.close(handle)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(name, 0o666 & ~mask)
    return Path(name)
