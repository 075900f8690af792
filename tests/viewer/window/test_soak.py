"""The viewer's soak driver (benchmarks/soak_viewer.py) runs a few cycles cleanly.

``make soak`` runs it for minutes and judges memory; here one cycle on each
of its scene sets (ASF/AMC with joint limits, another ASF/AMC, BVH) keeps the
driver itself from rotting: every step must go through without an exception
or a failed check (the memory figures are not judged in seconds).

The driver runs in a process of its own, as the window scripts do: once a
process has made an EGL context current (the offscreen render tests), X
refuses it a GLX window context.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

from xwindow import REPO, environment

DRIVER = """
import json, soak_viewer
report = soak_viewer.soak(cycles=3, warmup_cycles=1)
print(json.dumps({"cycles": report.cycles, "frames": report.frames,
                  "rss": [report.rss_start, report.rss_end], "failures": report.failures}))
"""


def test_a_round_of_soak_cycles_draws_frames_without_failures(display):
    env = environment(display)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO / "benchmarks"), env["PYTHONPATH"]])
    result = subprocess.run(
        [sys.executable, "-c", DRIVER],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.splitlines()[-1])
    assert report["failures"] == {}
    assert report["cycles"] == 3
    assert report["frames"] > 3 * 5  # every step draws frames
    assert min(report["rss"]) > 0
