"""The viewer's GUI monkey (benchmarks/monkey_viewer.py) runs and finds nothing in 20 seconds.

``make monkey`` runs it for minutes on two seeds; here one short seed keeps
the driver itself from rotting: it must start the viewer, act, read the
trace and the viewer's memory, and report no finding.

The driver runs in a process of its own (with its own Xvfb), as the soak
driver does: the ``display`` fixture only marks the test as a window test
and skips it without Xvfb.
"""

from __future__ import annotations

import json
import subprocess
import sys

from xwindow import REPO, environment

SECONDS = 20


def test_a_short_monkey_run_acts_and_reports_no_findings(display, tmp_path):
    report = tmp_path / "monkey.json"
    result = subprocess.run(
        [
            sys.executable,
            str(REPO / "benchmarks" / "monkey_viewer.py"),
            "--seed",
            "1",
            "--minutes",
            str(SECONDS / 60),
            "--report",
            str(report),
        ],
        cwd=REPO,
        env=environment(display),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    figures = json.loads(report.read_text())
    assert figures["findings"] == []
    assert sum(figures["actions"].values()) > 20
    assert figures["frames"] > 20
    assert 0 < figures["rss_start"] <= figures["rss_peak"]
