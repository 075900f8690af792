"""Baking IK into the selected motion and saving motions as AMC."""

from __future__ import annotations

from pathlib import Path

from kinematics import write_amc

from .ik_session import default_save_name
from .scene import LoadedMotion
from .state import ViewerState


def bake_selected(state: ViewerState) -> None:
    """Write the IK-adjusted postures into the selected motion's bake range.

    The motion is replaced by a baked copy and marked unsaved; the status
    line tells how many frames were baked and how many failed.
    """
    loaded, ik = state.motion(), state.ik
    if state.scene is None or loaded is None or not ik.targets:
        state.report("nothing to bake: open a motion and add an IK chain", error=True)
        return
    first, last = state.ik_controls.bake_range
    baked = ik.bake(state.scene.skeleton, loaded.motion, first, last)
    loaded.motion = baked.motion
    loaded.modified = True
    note = f", {baked.failed} not reached and left as they were" if baked.failed else ""
    frames = baked.frames
    state.report(f"baked IK into frames {frames[0] + 1}-{frames[-1] + 1} of {loaded.name}{note}")


def save_path(state: ViewerState, loaded: LoadedMotion) -> Path:
    """Where ``loaded`` is saved: the panel's path for the selected motion, else the default."""
    typed = state.ik_controls.save_path.strip()
    if loaded is state.motion() and typed:
        return Path(typed).expanduser()
    return Path.cwd() / default_save_name(loaded.name)


def save_motion(state: ViewerState, loaded: LoadedMotion) -> bool:
    """Save ``loaded`` as AMC (atomically) to :func:`save_path`; report on the status line.

    Returns
    -------
    saved : bool
    """
    path = save_path(state, loaded)
    try:
        write_amc(path, loaded.motion, state.scene.skeleton)
    except OSError as error:
        state.report(f"could not save {path}: {error}", error=True)
        return False
    loaded.modified = False
    state.report(f"saved {path}")
    return True


def save_unsaved(state: ViewerState) -> bool:
    """Save every motion with unsaved changes; ``False`` if any failed."""
    if state.scene is None:
        return True
    return all(save_motion(state, m) for m in state.scene.motions if m.modified)
