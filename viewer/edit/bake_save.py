"""Baking IK into the selected motion and saving motions as AMC, BVH or glTF.

The format is the save path's extension: ``.amc`` (from a BVH or glTF
skeleton also the ``.asf`` beside it, as ``kinematics convert`` writes it),
``.bvh``, or ``.glb`` / ``.gltf`` (metres, y up: :func:`kinematics.write_gltf`).
By default a motion is saved in its own format next to its file,
``walk.amc`` as ``walk-ik.amc``, ``run.bvh`` as ``run-ik.bvh`` and
``jump.glb`` as ``jump-ik.glb``.
"""

from __future__ import annotations

from pathlib import Path

from kinematics.edit.sidecar import sidecar_path, write_sidecar
from kinematics.formats.dispatch import MOTION_SUFFIXES, write_motion

from ..model.scene import LoadedMotion
from ..model.state import ViewerState
from .motion_document import commit_motion


def bake_selected(state: ViewerState) -> None:
    """Write the IK-adjusted postures into the selected motion's bake range.

    The motion is replaced by a baked copy and marked unsaved, as the
    undoable step "Bake frames A-B" ("Bake frame A" for one); the status line tells how many frames
    were baked and how many failed.
    """
    loaded, ik = state.motion(), state.ik
    if state.scene is None or loaded is None or not (ik.targets or ik.posing.pins):
        state.report(
            "nothing to bake: open a motion and add an IK chain or pin a bone",
            error=True,
            place="bake",
        )
        return
    offset = loaded.motion.first_frame
    first, last = (number - offset for number in state.ik_controls.bake_range)
    try:
        baked = ik.bake(state.scene.skeleton, loaded.motion, first, last, state.playback.frame)
    except ValueError as error:  # the solver refuses its input (priorities need pinv or dls)
        state.report(f"could not bake: {error}", error=True, place="bake")
        return
    numbers = baked.frames + offset
    span = (
        f"frame {numbers[0]}" if numbers[0] == numbers[-1] else f"frames {numbers[0]}-{numbers[-1]}"
    )
    commit_motion(state, loaded, f"Bake {span}", baked.motion)
    note = f", {baked.failed} not reached and left as they were" if baked.failed else ""
    state.report(
        f"baked IK into frames {numbers[0]}-{numbers[-1]} of {loaded.name}{note}", place="bake"
    )


def default_save_name(motion_name: str) -> str:
    """``walk.amc`` -> ``walk-ik.amc``, ``run.bvh`` -> ``run-ik.bvh``: the file for a baked motion.

    A name without the extension of a motion file gets ``-ik.amc``.
    """
    path = Path(motion_name)
    suffix = path.suffix if path.suffix.lower() in MOTION_SUFFIXES else ""
    return f"{motion_name[: len(motion_name) - len(suffix)]}-ik{suffix or '.amc'}"


def save_path(state: ViewerState, loaded: LoadedMotion) -> Path:
    """Where ``loaded`` is saved: the panel's path for the selected motion, else the default."""
    typed = state.ik_controls.save_path.strip()
    if loaded is state.motion() and typed:
        return Path(typed).expanduser().absolute()
    folder = loaded.path.parent if loaded.path is not None else Path.cwd()
    return folder / default_save_name(loaded.name)


def save_motion(state: ViewerState, loaded: LoadedMotion) -> bool:
    """Save ``loaded`` (atomically) to :func:`save_path`, AMC, BVH or glTF by its extension.

    Its keys and locks, and the session's pins, go to the sidecar beside it
    (``walk-ik.amc.edits.json``, :mod:`kinematics.edit.sidecar`), so that
    reopening it restores them; a motion without edits or pins removes a
    stale sidecar there. The message next to the save
    button names the files written, or why
    nothing was (an extension of none of them, a folder that cannot be
    written, a skeleton that BVH cannot hold).

    Returns
    -------
    saved : bool
    """
    path = save_path(state, loaded)
    if path.suffix.lower() not in MOTION_SUFFIXES:
        state.report(
            f"cannot save {path}: the motion is saved as AMC (.amc), BVH (.bvh) or glTF "
            "(.glb, .gltf); end the file name with one of them",
            error=True,
            place="bake",
        )
        return False
    scene = state.scene
    try:
        asf = write_motion(path, scene.skeleton, loaded.motion, asf_beside=scene.source != "asf")
        beside = sidecar_path(path)
        pins = {held.bone: held for held in state.ik.posing.pins}
        if len(loaded.edits.keys) or loaded.edits.locks or pins:
            write_sidecar(beside, loaded.edits, scene.skeleton, loaded.motion, pins)
        else:
            beside.unlink(missing_ok=True)
            beside = None
    except (OSError, ValueError) as error:
        state.report(f"could not save {path}: {error}", error=True, place="bake")
        return False
    loaded.modified = False
    loaded.history.mark_saved()
    state.report(
        f"saved {path}"
        + (f" and its skeleton {asf}" if asf else "")
        + (f" and its edits {beside.name}" if beside else ""),
        place="bake",
    )
    return True


def save_selected(state: ViewerState) -> bool:
    """ "Save": save the selected motion if IK was baked into it (or bones are pinned, for
    the sidecar), else say to bake first.

    Returns
    -------
    saved : bool
    """
    loaded = state.motion()
    if loaded is None:
        return False
    if not loaded.modified and not state.ik.posing.pins:
        state.report(
            f"nothing to save: {loaded.name} has no changes (bake IK, key a pose or lock the feet)",
            error=True,
            place="bake",
        )
        return False
    return save_motion(state, loaded)


def output_folder(state: ViewerState) -> Path:
    """Where files go by default: the folder of the selected motion, else the current one."""
    loaded = state.motion()
    return loaded.path.parent if loaded is not None and loaded.path is not None else Path.cwd()


def save_unsaved(state: ViewerState) -> bool:
    """Save every motion with unsaved changes; ``False`` if any failed."""
    if state.scene is None:
        return True
    return all(save_motion(state, m) for m in state.scene.motions if m.modified)
