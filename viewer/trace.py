"""``--trace FILE``: one JSON object per rendered frame, one per line.

The objects are strict JSON: a value that is not a finite number is written
as ``null``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import TextIO

import numpy as np

from kinematics import Posture, forward_kinematics

from .model.balance import balance_shape, body_center
from .model.ik_session import IKTarget, chain_angles
from .model.state import ViewerState
from .render.picking import target_points

DIGITS = 5


def frame_record(
    state: ViewerState,
    size: tuple[float, float] | None = None,
    widgets: dict[str, list[float]] | None = None,
) -> dict:
    """What the trace records about the frame just rendered.

    Parameters
    ----------
    state : ViewerState
    size : tuple of float, optional
        Window width and height in screen points, for ``target_screen``.
    widgets : dict, optional
        Rectangles ``[x, y, width, height]`` (window points, origin top left)
        of panel widgets by name, as the panels report them.

    Returns
    -------
    record : dict
        ``rendered`` (count of frames drawn), ``clock`` (the system's
        monotonic clock when the record was made, seconds), ``frame`` (the
        motion file's frame number),
        ``time`` (s), ``fps`` and ``frame_ms`` (smoothed), ``last_ms`` (this
        frame's time since the previous one; 0 after a wait), ``work_ms``
        (this frame's own work before the swap), ``waits`` (times
        the window waited for input instead of drawing) and ``waited``
        (seconds waited before this frame), ``playing``, ``speed``, ``loop``,
        ``motion`` (name or None), ``beside`` (the names of the figures drawn
        beside the character, retargets of the motion shown), ``message``
        (the latest), ``messages`` (by place, see
        :data:`viewer.model.state.PLACES`), ``camera`` (``target`` in metres,
        ``yaw`` and ``pitch`` in radians, ``distance`` in metres,
        ``center_shift``), ``up`` (the files' vertical axis, ``"y"`` or ``"z"``),
        ``dragging`` (bool), ``hovered``, ``selected`` and ``dragged``
        (target indices or None), ``ik`` (``enabled``, the solver parameters
        passed to the latest solve and the last iterating solve's ``errors``), ``targets``
        (see :func:`target_record`), ``posing`` (see :func:`posing_record`),
        ``unsaved`` (motion names), ``prompt``
        (the pending unsaved-changes question, ``"quit"`` or ``"open"``; else
        the text of the recovery prompt shown at start; else None), ``panels`` (which are
        open, and the in-window browser's folder or None), ``edit`` (see
        :func:`edit_record`) and ``widgets``.
    """
    loaded = state.motion()
    camera = state.camera
    ik, controls = state.ik, state.ik_controls
    screen = np.zeros((len(ik.targets), 2))
    if size is not None and size[0] > 0 and size[1] > 0 and ik.targets:
        screen = camera.project(target_points(ik.targets, state.scene), size)
    posture = state.shown_posture()
    last = ik.last
    return {
        "rendered": state.rendered_frames,
        "clock": round(time.monotonic(), 6),
        "frame": state.frame_number(),
        "time": state.time(),
        "fps": round(state.stats.fps, 2),
        "frame_ms": round(state.stats.frame_ms, 3),
        "last_ms": round(state.stats.last_ms, 3),
        "work_ms": round(state.stats.work_ms, 3),
        "waits": state.stats.waits,
        "waited": round(state.stats.waited, 4),
        "playing": state.playback.playing,
        "speed": state.playback.speed,
        "loop": state.playback.loop,
        "motion": loaded.name if loaded else None,
        "beside": [] if state.scene is None else [f.name for f in state.scene.beside_of(loaded)],
        "message": state.message,
        "messages": {place: shown.text for place, shown in state.messages.items()},
        "camera": {
            "target": [round(float(v), 4) for v in camera.target],
            "yaw": round(float(camera.yaw), 4),
            "pitch": round(float(camera.pitch), 4),
            "distance": round(float(camera.distance), 4),
            "center_shift": round(float(camera.center_shift), 6),
        },
        "up": None if state.scene is None else state.scene.up,
        "dragging": controls.dragging is not None,
        "dragged": controls.dragging,
        "gizmo": {"mode": controls.gizmo_mode, "busy": controls.gizmo_busy},
        "hovered": controls.hovered,
        "selected": controls.selected_target,
        "ik": {
            "enabled": ik.enabled,
            "solving": ik.solving,
            **(ik.used or ik.options).arguments(),
            "errors": [] if last is None else [round(float(e), DIGITS) for e in last.errors],
        },
        "targets": [
            target_record(
                target,
                pixels,
                posture,
                ik.options.epsilon,
                ik.posing.target_priority(target.priority),
            )
            for target, pixels in zip(ik.targets, screen, strict=True)
        ],
        "posing": posing_record(state, size),
        "unsaved": state.unsaved(),
        "edit": edit_record(state),
        "prompt": prompt_text(state),
        "panels": {
            "left_open": state.panels.left_open,
            "right_open": state.panels.right_open,
            "help_open": state.panels.help_open,
            "browser": None if state.browser is None else str(state.browser.folder),
        },
        "widgets": widgets or {},
    }


def prompt_text(state: ViewerState) -> str | None:
    """The question shown: the unsaved-changes prompt's action, the recovery prompt's text."""
    if state.prompt is not None:
        return state.prompt.action
    offer = state.autosave.offer
    return None if offer is None else offer.text


def edit_record(state: ViewerState) -> dict:
    """The selected motion's edits in the trace.

    ``undo`` and ``redo`` (names of the steps of every edit, of any motion,
    chain or target, the next one last), ``keys`` (the
    file's frame numbers), ``selected_key`` (number or None), ``locks``
    (count), ``contacts`` (detected contact intervals shown, or None), and
    ``busy`` (the feet being locked: frames done and of all, or None).
    """
    loaded, controls = state.motion(), state.edit
    job = controls.lock
    busy = None if job is None else [job.done, job.total]
    if loaded is None:
        return {
            "undo": state.history.undo_names,
            "redo": state.history.redo_names,
            "keys": [],
            "selected_key": None,
            "locks": 0,
            "contacts": None,
            "busy": busy,
        }
    first = loaded.motion.first_frame
    contacts = controls.shown_contacts(loaded)
    return {
        "undo": state.history.undo_names,
        "redo": state.history.redo_names,
        "keys": [first + frame for frame in loaded.edits.keys.frames],
        "selected_key": None if controls.selected_key is None else first + controls.selected_key,
        "locks": len(loaded.edits.locks),
        "contacts": None
        if contacts is None
        else sum(len(runs) for runs in contacts.intervals.values()),
        "busy": busy,
    }


def target_record(
    target: IKTarget, screen: np.ndarray, posture: Posture | None, epsilon: float, priority: int
) -> dict:
    """One target in the trace.

    Parameters
    ----------
    target : IKTarget
    screen : ndarray, shape (2,)
        The target's window position, points.
    posture : Posture or None
        The shown posture.
    epsilon : float
        Convergence distance, file units.
    priority : int
        The target's level of priority in the solves.

    Returns
    -------
    record : dict
        ``chain`` (``BASE:EFFECTOR``), ``priority``, ``target`` and ``effector`` (file
        units; effector None before the first solve), ``target_screen``
        (window points, origin top left), ``converged`` (this effector within
        epsilon), ``solve_converged`` (the whole solve), ``reference`` (``world``
        or ``character``), ``orientation`` (``free``, ``hold`` or ``set``),
        ``rotation`` (3x3 or None), ``orientation_error`` (degrees or None), ``iterations``,
        ``restarts``, ``error`` (this effector's distance, file units), ``seconds`` and
        ``angles`` (the chain's dof values in the shown posture).
    """
    result, effector = target.result, target.effector()
    error = target.error()
    return {
        "chain": target.name,
        "priority": priority,
        "reference": target.reference,
        "orientation": target.orientation,
        "rotation": None if target.rotation is None else np.round(target.rotation, DIGITS).tolist(),
        "orientation_error": target.orientation_error(),
        "target": [round(float(v), DIGITS) for v in target.position],
        "target_screen": [round(float(v), 2) for v in screen],
        "effector": None if effector is None else [round(float(v), DIGITS) for v in effector],
        "converged": None if error is None else bool(error < epsilon),
        "solve_converged": None if result is None else bool(result.converged),
        "iterations": None if result is None else result.iterations,
        "restarts": None if result is None else result.restarts,
        "error": None if error is None else float(error),
        "seconds": None if result is None else result.seconds,
        "angles": [] if posture is None else chain_angles(target, posture),
    }


def posing_record(state: ViewerState, size: tuple[float, float] | None) -> dict | None:
    """The posing in the trace (None without a skeleton).

    Returns
    -------
    record : dict
        ``pin_feet``, ``balance``, ``translate_root`` (the switches),
        ``hovered`` (the bone of the joint under the cursor), ``dragged``
        (the bone of the joint dragged) and ``goal`` (where it is dragged,
        file units), or None; ``posed`` (the chains posed by drags);
        ``pins``: for each pin held now (the pins, then the feet of a drag,
        ``"feet": true``), ``bone``, ``position`` (file units), ``screen``
        (window points), and its drift in the shown posture, ``distance``
        (file units) and ``angle`` (degrees); ``center_of_mass`` (file
        units) of the shown posture; ``balance_shape``: ``screen`` and
        ``ground_screen`` (the centre of mass and its ground projection,
        window points), ``support_screen`` (the support polygon's corners)
        and ``inside``, while "Balance" is on, else None; ``joints_screen``
        (window points of each joint by bone name).
    """
    scene = state.scene
    posture = state.shown_posture()
    if scene is None or posture is None:
        return None
    skeleton, posing, controls = scene.skeleton, state.ik.posing, state.ik_controls
    pose = forward_kinematics(skeleton, posture)
    sized = size is not None and min(size) > 0
    held = posing.holding()
    places = [scene.to_display(h.position) for h in held]
    screens = state.camera.project(np.array(places), size) if held and sized else np.zeros((0, 2))
    pins = []
    for index, pinned in enumerate(held):
        distance, angle = pinned.drift(pose)
        pins.append(
            {
                "bone": pinned.bone,
                "feet": index >= len(posing.pins),
                "position": rounded(pinned.position),
                "screen": [round(float(v), 2) for v in screens[index]] if sized else None,
                "distance": distance,
                "angle": angle,
            }
        )
    balance = None
    if posing.balance and sized:
        shape = balance_shape(scene, posture, posing.support_feet(skeleton), state.floor_height())
        projected = state.camera.project(np.vstack([shape.center, shape.ground]), size)
        support = state.camera.project(shape.support, size) if len(shape.support) else []
        balance = {
            "screen": [round(float(v), 2) for v in projected[0]],
            "ground_screen": [round(float(v), 2) for v in projected[1]],
            "support_screen": [[round(float(v), 2) for v in corner] for corner in support],
            "inside": shape.inside,
        }
    joints = skeleton.visible_bones
    at = state.camera.project(scene.to_display(pose.end[joints]), size) if sized else []
    drag = posing.drag
    return {
        "pin_feet": posing.pin_feet,
        "balance": posing.balance,
        "balance_shape": balance,
        "translate_root": posing.translate_root,
        "hovered": None
        if controls.hovered_joint is None
        else skeleton.bone_names[controls.hovered_joint],
        "dragged": None if drag is None else drag.bone,
        "goal": None if drag is None else rounded(drag.position),
        "posed": [str(chain) for chain in posing.posed],
        "pins": pins,
        "center_of_mass": rounded(body_center(skeleton, pose)),
        "joints_screen": {
            skeleton.bone_names[bone]: [round(float(v), 1) for v in point]
            for bone, point in zip(joints, at, strict=False)
        },
    }


def rounded(values) -> list[float]:
    """Numbers rounded to :data:`DIGITS` decimals, as a list."""
    return [round(float(v), DIGITS) for v in np.asarray(values).reshape(-1)]


def finite(value):
    """``value`` with every float that is not finite replaced by None, in nested lists and dicts."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: finite(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(item) for item in value]
    return value


class TraceWriter:
    """Appends :func:`frame_record` lines to a file, flushed every frame.

    Parameters
    ----------
    path : Path
        The trace file (overwritten).
    """

    def __init__(self, path: Path):
        self._file: TextIO = open(path, "w", encoding="utf-8")  # noqa: SIM115

    def write(self, record: dict) -> None:
        """Write one record as a JSON line and flush it (non-finite floats as null)."""
        try:
            line = json.dumps(record, allow_nan=False)
        except ValueError:  # a NaN or infinity somewhere: the slower walk replaces them
            line = json.dumps(finite(record), allow_nan=False)
        self._file.write(line + "\n")
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()
