"""Shared fixtures: the real CMU sample files and the project's own assets."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "assets"
SAMPLE_DATA = Path(os.environ.get("KINEMATICS_SAMPLE_DATA", ROOT.parent / "shared" / "mocap"))


@pytest.fixture(scope="session")
def mocap() -> Path:
    """Folder of the real CMU files; skips the test when it is absent."""
    if not (SAMPLE_DATA / "01.asf").is_file():
        pytest.skip(
            f"sample data not found in {SAMPLE_DATA} (set KINEMATICS_SAMPLE_DATA to the "
            "folder holding 01.asf, 01_01.amc, skeleton.asf, walk.amc, ik_pose.amc)"
        )
    return SAMPLE_DATA


@pytest.fixture(scope="session")
def assets() -> Path:
    """The project's own default skeleton and motions."""
    return ASSETS


TINY_ASF = """\
# A two-bone skeleton whose poses are worked out by hand in test_fk.py.
:version 1.10
:name tiny
:units
  mass 1.0
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 90
:bonedata
  begin
    id 1
    name upper
    direction 1 0 0
    length 2
    axis 0 0 90 XYZ
    dof rx
    limits (-180 180)
  end
  begin
    id 2
    name lower
    direction 0 1 0
    length 1
    axis 0 0 0 XYZ
    dof rz
    limits (-inf inf)
  end
:hierarchy
  begin
    root upper
    upper lower
  end
"""


@pytest.fixture
def tiny_asf(tmp_path) -> Path:
    """Path of the hand-computable two-bone skeleton (root orientation and axis non-zero)."""
    path = tmp_path / "tiny.asf"
    path.write_text(TINY_ASF)
    return path
