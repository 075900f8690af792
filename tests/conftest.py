"""Shared fixtures: the real CMU sample files, the project's own assets, test skeletons, Xvfb."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from xwindow import xvfb

from kinematics import Posture, read_amc, read_asf

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "assets"
SAMPLE_DATA = Path(os.environ.get("KINEMATICS_SAMPLE_DATA", ROOT.parent / "shared" / "mocap"))
"""The real CMU files: ``../shared/mocap`` beside the checkout, or ``$KINEMATICS_SAMPLE_DATA``."""


def sample_file(name: str) -> Path:
    """The path of sample file ``name``; skips the test, saying why, when it is absent."""
    path = SAMPLE_DATA / name
    if not path.is_file():
        pytest.skip(
            f"sample data {path} not found (set KINEMATICS_SAMPLE_DATA to the folder holding "
            "01.asf, 01_01.amc, skeleton.asf, walk.amc, running.amc, ik_pose.amc)"
        )
    return path


@pytest.fixture(scope="session")
def mocap() -> Path:
    """Folder of the real CMU files; skips the test when it is absent."""
    return sample_file("01.asf").parent


@pytest.fixture(autouse=True)
def state_folder(tmp_path_factory, monkeypatch) -> Path:
    """The user's state folder (``XDG_STATE_HOME``), a new one per test: the viewers a test
    starts keep their autosaves there, never in the real home, and find none of another test's."""
    folder = tmp_path_factory.mktemp("state")
    monkeypatch.setenv("XDG_STATE_HOME", str(folder))
    return folder


@pytest.fixture(scope="session")
def display():
    """A private Xvfb server for the window tests; yields its DISPLAY string."""
    with xvfb() as name:
        yield name


def pytest_collection_modifyitems(items):
    """Marks every test that opens a real window (it asks for ``display``) with ``window``."""
    for item in items:
        if "display" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.window)


@pytest.fixture
def viewer_process():
    """Kills the viewer a test started if it is still running at the end."""
    started: list[subprocess.Popen] = []
    yield started
    for process in started:
        if process.poll() is None:
            process.kill()
            process.wait()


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


# Bones with 3, 2 (listed rz rx) and 1 dofs, non-identity and non-XYZ axis frames,
# a zero-length bone and a bone with no dof, plus a leg for a second chain.
SYNTHETIC_ASF = """\
:version 1.10
:name synthetic
:units
  mass 1.0
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name spine
    direction 0 1 0
    length 2
    axis 10 -20 30 XYZ
    dof rx ry rz
    limits (-60 60)
           (-60 60)
           (-60 60)
  end
  begin
    id 2
    name arm
    direction 1 0 0
    length 1.5
    axis 0 25 0 ZYX
    dof rz rx
    limits (-90 90)
           (-45 120)
  end
  begin
    id 3
    name joint
    direction 1 0 0
    length 0
    axis 0 0 0 XYZ
    dof ry
    limits (-180 180)
  end
  begin
    id 4
    name forearm
    direction 1 0 0
    length 1.2
    axis 0 0 -15 XYZ
    dof rz
    limits (-10 150)
  end
  begin
    id 5
    name stub
    direction 0 0 1
    length 0.3
    axis 5 5 5 XYZ
  end
  begin
    id 6
    name hand
    direction 1 0 0
    length 0.5
    axis 30 0 0 XYZ
    dof rx ry
    limits (-80 80)
           (-30 30)
  end
  begin
    id 7
    name leg
    direction 0 -1 0
    length 2
    axis 0 0 10 XYZ
    dof rx rz
    limits (-120 30)
           (-40 40)
  end
  begin
    id 8
    name shin
    direction 0 -1 0
    length 2
    axis 0 0 10 XYZ
    dof rx
    limits (0 150)
  end
:hierarchy
  begin
    root spine leg
    spine arm
    arm joint
    joint forearm
    forearm stub
    stub hand
    leg shin
  end
"""


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory):
    """The synthetic IK skeleton and a posture with every dof at 10 degrees (shin 20)."""
    path = tmp_path_factory.mktemp("asf") / "synthetic.asf"
    path.write_text(SYNTHETIC_ASF)
    skeleton = read_asf(path)
    posture = Posture.rest(skeleton)
    posture.angles[skeleton.dof_mask] = 10.0
    posture.angles[skeleton.bone_index("shin"), 0] = 20.0
    return skeleton, posture


@pytest.fixture(scope="session")
def sample(mocap):
    """The course framework's skeleton and its IK posture (skips without the sample data)."""
    skeleton = read_asf(mocap / "skeleton.asf")
    return skeleton, read_amc(mocap / "ik_pose.amc", skeleton).posture(0)


@pytest.fixture
def tiny_asf(tmp_path) -> Path:
    """Path of the hand-computable two-bone skeleton (root orientation and axis non-zero)."""
    path = tmp_path / "tiny.asf"
    path.write_text(TINY_ASF)
    return path
