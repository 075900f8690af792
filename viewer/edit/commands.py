"""The undoable commands on the viewer's session: opening files, retargeting, adding and removing
chains, changing targets, pinning bones. No GL.

Each is one step of the viewer's undo history (:mod:`viewer.edit.undo`),
named as the Edit section lists it ("Open walk.amc", "Add chain
lhumerus:lhand"). The edits of a motion (keys, foot locks, bakes) are
:mod:`viewer.edit.motion_document`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from kinematics.edit.retarget import retarget_motion
from kinematics.edit.retarget_plan import RetargetPlan
from kinematics.formats.dispatch import AMC_SUFFIX, ASF_SUFFIX, read_motion_files
from kinematics.formats.errors import FormatError, failure_text

from ..model.ik_session import IKTarget
from ..model.scene import Scene, figure_beside
from ..model.state import ViewerState
from .motion_document import restore_sidecar, sidecar_pins
from .undo import capture, record, same_session


def switch_scene(state: ViewerState, scene: Scene, message: str) -> None:
    """Switch to a newly loaded scene, selecting its last motion (not an undoable step).

    IK targets are kept while the skeleton stays, and moved onto it when
    only its joint limits changed (a limits file); another skeleton drops them.
    A newly read motion with a sidecar beside it (:mod:`kinematics.edit.sidecar`)
    gets its keys and locks back, and the pins kept there are those of the
    session when it is the motion selected (the last opened).
    """
    kept = {id(loaded.history) for loaded in state.scene.motions} if state.scene else set()
    new = [loaded for loaded in scene.motions if id(loaded.history) not in kept]
    errors = [
        error for loaded in new if (error := restore_sidecar(loaded, scene.skeleton)) is not None
    ]
    pins = sidecar_pins(new[-1], scene.skeleton) if new and new[-1] is scene.motions[-1] else []
    old = None if state.scene is None else state.scene.skeleton
    if old is not None and scene.skeleton is not old and scene.limited_from is old:
        state.ik.rebind(scene.skeleton)
    elif old is None or scene.skeleton is not old:
        state.ik.clear()
        state.ik_controls.targets_changed(0)
        state.ik_controls.custom = None
    state.scene = scene
    state.ik.up = scene.up
    state.select(max(len(scene.motions) - 1, 0))
    state.report(message)
    if pins:
        state.ik.posing.pins = pins
        state.report(f"pinned {', '.join(held.bone for held in pins)} as saved", place="pins")
    if errors:
        state.report("; ".join(errors), error=True, place="edit")


def open_scene(state: ViewerState, scene: Scene, message: str, name: str) -> None:
    """Show ``scene``, just loaded from files, as the undoable step ``name`` ("Open walk.amc").

    Undone, the scene shown before comes back as it was: the motion list
    without the motions opened (a motion opened beside the others), or the
    skeleton and motions it replaced (another skeleton), with their keys,
    locks and histories, the IK chains and targets, and the selected motion.
    """
    before = capture(state, opened=True)
    switch_scene(state, scene, message)
    record(state, name, before)


def retarget_onto(state: ViewerState, path: str | Path) -> bool:
    """Play the selected motion on the skeleton of ``path`` beside the character, as a step.

    The motion as it is shown (with its keys) is retargeted
    (:func:`kinematics.retarget`, bones paired by their names, feet locked)
    onto the skeleton of ``path`` (an ASF, or any file holding a skeleton;
    its motion is ignored), and the result drawn beside the character,
    playing with that motion: the undoable step "Retarget onto NAME". A file
    that cannot be read or a skeleton that cannot be paired is reported
    under the files, and nothing changes.

    Returns
    -------
    done : bool
    """
    loaded, path = state.motion(), Path(path)
    if loaded is None:
        state.report("open a motion before retargeting it", error=True)
        return False
    try:
        if path.suffix.lower() == AMC_SUFFIX:
            raise FormatError(path, None, "an AMC holds a motion: choose a skeleton (ASF, BVH)")
        skeleton, _ = read_motion_files(path, None)
        motion = retarget_motion(RetargetPlan(state.scene.skeleton, skeleton), loaded.motion)
    except (FormatError, OSError) as error:
        state.report(failure_text(error, [path]), error=True)
        return False
    except ValueError as error:  # the skeletons cannot be paired
        state.report(f"cannot retarget onto {path.name}: {error}", error=True)
        return False
    except Exception as error:  # a defect: the session and its edits stay, as for an open
        state.report(failure_text(error, [path]), error=True)
        return False
    name = f"{loaded.name} on {path.name}"
    source = "asf" if path.suffix.lower() == ASF_SUFFIX else "bvh"
    other = Scene.from_skeleton(skeleton, path.name, source=source, motion=motion)
    before = capture(state, opened=True)
    state.scene = state.scene.with_beside(
        figure_beside(state.scene, loaded, name, other.with_motion(name, motion))
    )
    record(state, f"Retarget onto {path.name}", before)
    state.report(f"retargeted {loaded.name} onto {path.name}, shown beside it")
    return True


def change_targets(state: ViewerState, name: str, change: Callable[[], object]) -> None:
    """Do ``change`` to the IK targets or pins as the undoable step ``name`` (none if nothing
    changed)."""
    before = capture(state)
    change()
    if not same_session(before, state.ik):
        record(state, name, before)


def add_target(state: ViewerState, text: str) -> IKTarget:
    """Add the chain ``BASE:EFFECTOR`` with its target on its effector, and select it.

    An undoable step, "Add chain BASE:EFFECTOR".

    Raises
    ------
    ValueError
        For a bad chain, or when no skeleton is loaded.
    """
    if state.scene is None:
        raise ValueError("open a skeleton before adding a chain")
    before = capture(state)
    target = state.ik.add(state.scene.skeleton, text, state.posture())
    state.ik_controls.selected_target = len(state.ik.targets) - 1
    record(state, f"Add chain {target.name}", before)
    return target


def remove_target(state: ViewerState, index: int) -> None:
    """Drop target ``index``, keeping the selection on a target that exists.

    An undoable step, "Remove chain BASE:EFFECTOR": undone, the chain
    comes back with its target as it was.
    """
    before, name = capture(state), state.ik.targets[index].name
    state.ik.remove(index)
    state.ik_controls.targets_changed(len(state.ik.targets))
    record(state, f"Remove chain {name}", before)


def add_chain(state: ViewerState, text: str) -> None:
    """Add a chain with its target on its effector, or say next to the chain rows why not."""
    try:
        target = add_target(state, text)
    except ValueError as error:
        state.report(str(error), error=True, place="chains")
        return
    state.report(f"added chain {target.name} ({target.reference})", place="chains")


def reset_posture(state: ViewerState) -> None:
    """ "Reset posture": the IK posture back to the shown frame's, as a step."""
    change_targets(
        state,
        "Reset posture",
        lambda: state.ik.reset_posture(state.scene.skeleton, state.posture()),
    )


def set_reference(state: ViewerState, index: int, reference: str) -> None:
    """Keep target ``index`` in the world or with the character (``reference``), as a step."""
    target = state.ik.targets[index]
    place = "in the world" if reference == "world" else "with the character"
    change_targets(
        state, f"Keep {target.chain.effector} {place}", lambda: target.set_reference(reference)
    )


def set_orientation(state: ViewerState, index: int, orientation: str) -> None:
    """Give target ``index`` the orientation ``orientation``, as a step."""
    target = state.ik.targets[index]
    change_targets(
        state,
        f"Orientation of {target.chain.effector} {orientation}",
        lambda: target.set_orientation(orientation, state.scene.skeleton, state.shown_posture()),
    )


def set_priority(state: ViewerState, index: int, priority: int) -> None:
    """Give target ``index`` the priority ``priority`` (>= 0), as a step."""
    target = state.ik.targets[index]
    change_targets(
        state,
        f"Priority of {target.chain.effector} {priority}",
        lambda: setattr(target, "priority", priority),
    )


def target_to_effector(state: ViewerState, index: int) -> None:
    """ "Target to effector": move target ``index`` onto its effector, as a step."""
    target = state.ik.targets[index]
    change_targets(
        state,
        f"Target {target.chain.effector} to effector",
        lambda: state.ik.target_to_effector(index),
    )


def toggle_pin(state: ViewerState, bone: str) -> None:
    """Pin ``bone`` where it is shown, or unpin it: the step "Pin BONE" or "Unpin BONE".

    The message next to the posing switches says which, or why not (an unknown bone).
    """
    posing = state.ik.posing
    verb = "Unpin" if posing.pinned(bone) is not None else "Pin"
    try:
        change_targets(
            state,
            f"{verb} {bone}",
            lambda: posing.toggle_pin(state.scene.skeleton, state.shown_posture(), bone),
        )
    except ValueError as error:
        state.report(str(error), error=True, place="pins")
        return
    state.report(f"{verb.lower()}ned {bone}", place="pins")


def remove_pin(state: ViewerState, index: int) -> None:
    """Unpin pin ``index`` (its "Remove" button), as the step "Unpin BONE"."""
    posing = state.ik.posing
    bone = posing.pins[index].bone
    change_targets(state, f"Unpin {bone}", lambda: posing.pins.pop(index))
    state.report(f"unpinned {bone}", place="pins")
