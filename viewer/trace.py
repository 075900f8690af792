"""``--trace FILE``: one JSON object per rendered frame, one per line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TextIO

from .state import ViewerState


def frame_record(state: ViewerState) -> dict:
    """What the trace records about the frame just rendered.

    Returns
    -------
    record : dict
        ``rendered`` (count of frames drawn), ``frame`` (motion frame, 0-based),
        ``time`` (s), ``fps``, ``frame_ms``, ``playing``, ``speed``, ``loop``,
        ``motion`` (name or None), ``message`` and ``camera`` (``target`` in
        metres, ``yaw`` and ``pitch`` in radians, ``distance`` in metres).
    """
    loaded = state.motion()
    camera = state.camera
    return {
        "rendered": state.rendered_frames,
        "frame": state.playback.frame,
        "time": state.time(),
        "fps": round(state.stats.fps, 2),
        "frame_ms": round(state.stats.frame_ms, 3),
        "playing": state.playback.playing,
        "speed": state.playback.speed,
        "loop": state.playback.loop,
        "motion": loaded.name if loaded else None,
        "message": state.message,
        "camera": {
            "target": [round(float(v), 4) for v in camera.target],
            "yaw": round(float(camera.yaw), 4),
            "pitch": round(float(camera.pitch), 4),
            "distance": round(float(camera.distance), 4),
        },
    }


class TraceWriter:
    """Appends :func:`frame_record` lines to a file, flushed every frame.

    Parameters
    ----------
    path : Path
        The trace file (overwritten).
    """

    def __init__(self, path: Path):
        self._file: TextIO = open(path, "w", encoding="utf-8")  # noqa: SIM115

    def write(self, record: dict) -> None:
        """Write one record as a JSON line and flush it."""
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()
