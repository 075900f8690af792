"""The viewer's soak driver (benchmarks/soak_viewer.py) runs a few cycles cleanly.

``make soak`` runs it for minutes and judges memory; here one cycle on each
of its scene sets (ASF/AMC with joint limits, another ASF/AMC, BVH) keeps the
driver itself from rotting: every step must go through without an exception
or a failed check (the memory figures are not judged in seconds).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import soak_viewer  # noqa: E402


def test_a_round_of_soak_cycles_draws_frames_without_failures(display, monkeypatch):
    monkeypatch.setenv("DISPLAY", display)
    report = soak_viewer.soak(cycles=3, warmup_cycles=1)
    assert not report.failures, report.failures
    assert report.cycles == 3
    assert report.frames > 3 * len(soak_viewer.CHAINS)
    assert report.rss_start > 0 and report.rss_end > 0
