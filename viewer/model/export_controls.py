"""What the Files panel's "Export video..." form holds between frames, and the export's progress.

Plain data, no GL and no ImGui: the panel (:mod:`viewer.ui.export_panel`)
edits it, and the window's :class:`viewer.export.job.ExportRunner` starts,
steps and cancels the export it asks for (``Requests.export_start``, ``export_cancel``).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Progress:
    """How far an export has come.

    Attributes
    ----------
    done, total : int
        Frames written and frames to write.
    frame : int
        The motion file's number of the frame written last (the first before any).
    seconds_left : float or None
        Estimated from the time per frame so far (``None`` before the first frame).
    finishing : bool
        Every frame is written and the file is being finished (on a worker thread).
    """

    done: int
    total: int
    frame: int
    seconds_left: float | None = None
    finishing: bool = False

    @property
    def fraction(self) -> float:
        """``done / total``, 0 to 1."""
        return self.done / self.total if self.total else 0.0

    def describe(self) -> str:
        """``frame 137 (37 of 100), about 3 s left``."""
        left = "" if self.seconds_left is None else f", about {self.seconds_left:.0f} s left"
        return f"frame {self.frame} ({self.done} of {self.total}){left}"


@dataclass
class ExportControls:
    """The export form's fields and the running export's progress.

    Attributes
    ----------
    open : bool
        The form is shown.
    format : str
        ``mp4``, ``gif`` or ``png`` (:data:`viewer.export.encoders.FORMATS`).
    path : str
        The output file (for ``png`` a name with one ``%d`` field).
    frames : list of int
        First and last frame, the motion file's numbers, inclusive.
    size : list of int
        Width and height in pixels.
    fps : float
        Frames per second of the export; 0 for the default (the motion's,
        a GIF's at most 25).
    overlays : dict of str to bool
        Which overlays to draw (:data:`viewer.export.overlay.OVERLAYS`).
    progress : Progress or None
        How far the running export has come; ``None`` when none runs.
    """

    open: bool = False
    format: str = "mp4"
    path: str = ""
    frames: list[int] = field(default_factory=lambda: [1, 1])
    size: list[int] = field(default_factory=lambda: [1280, 720])
    fps: float = 0.0
    overlays: dict[str, bool] = field(
        default_factory=lambda: {"frame": False, "error": False, "plot": False}
    )
    progress: Progress | None = None
