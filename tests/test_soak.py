"""The viewer's soak driver (benchmarks/soak_viewer.py) runs a few cycles cleanly.

``make soak`` runs it for minutes and judges memory; here two cycles keep the
driver itself from rotting: every step must go through without an exception
or a failed check (the memory figures are not judged in seconds).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import soak_viewer  # noqa: E402


def test_two_soak_cycles_draw_frames_without_failures(display, monkeypatch):
    monkeypatch.setenv("DISPLAY", display)
    report = soak_viewer.soak(cycles=2, warmup_cycles=1)
    assert not report.failures, report.failures
    assert report.cycles == 2
    assert report.frames > 2 * len(soak_viewer.CHAINS)
    assert report.rss_start > 0 and report.rss_end > 0
