"""What the benchmark scripts share: where the sample data is, and how a figure is timed."""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE_DATA = Path(os.environ.get("KINEMATICS_SAMPLE_DATA", ROOT.parent / "shared" / "mocap"))
"""The real CMU files: ``../shared/mocap`` beside the checkout, or ``$KINEMATICS_SAMPLE_DATA``."""


def median_seconds(function, repeats: int) -> float:
    """Median wall-clock seconds of ``function()`` over ``repeats`` runs."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return statistics.median(times)
