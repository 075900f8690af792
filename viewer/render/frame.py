"""The per-frame steps shared by the window and the headless renderer.

posture of the shown frame -> IK if targets are active -> forward kinematics
-> instance buffers (bones, joints, target and effector markers).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.figure import BONE_COLOR
from ..model.scene import BonePoints
from ..model.state import ViewerState
from .picking import target_points

if TYPE_CHECKING:
    from .renderer import Renderer

TARGET_RADIUS = 0.04  # metres
EFFECTOR_RADIUS = 0.026  # metres
HIGHLIGHT = 0.35  # how far a hovered or dragged target's colour goes towards white
HIGHLIGHT_GROWTH = 1.3
CHAIN_TINT = 0.45  # how far a chain's bones take their target's colour
SEGMENT_PARTS = ("start", "end", "radius", "joint_radius")
"""The arrays of :class:`viewer.model.scene.Segments` the renderer takes, in its order."""


def update_ik(state: ViewerState, budget: float | None = None) -> None:
    """Solve the active targets on the shown frame, from the previous solution.

    With a ``budget`` (seconds) a longer solve goes on in the next frames
    (:meth:`viewer.model.ik_session.IKSession.solve`). Should the solver refuse its
    input, IK is switched off and the message next to the IK switch says
    why, instead of the frame loop failing.
    """
    if state.scene is None or not state.ik.active():
        return
    try:
        state.ik.solve(state.scene.skeleton, state.posture(), budget, state.playback.playing)
    except ValueError as error:
        state.ik.enabled = False
        state.report(f"IK switched off: {error}", error=True, place="ik")


def current_points(state: ViewerState) -> BonePoints | None:
    """Bone start and end points of what is shown now (with IK applied when active).

    Returns
    -------
    points : BonePoints or None
        Metres; ``None`` when no skeleton is loaded.
    """
    posture = state.shown_posture()
    if posture is None:
        return None
    return state.scene.display_points(posture)


def markers(
    state: ViewerState, points: BonePoints | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spheres for the targets (hover and drag highlighted) and their effectors.

    Returns
    -------
    centre : ndarray, shape (N, 3)
        Metres.
    radius : ndarray, shape (N,)
        Metres.
    color : ndarray, shape (N, 3)
        Linear RGB.
    """
    ik, controls = state.ik, state.ik_controls
    if points is None or not ik.active() or not ik.targets:
        return np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
    centres, radii, colors = [], [], []
    places = target_points(ik.targets, state.scene)
    for index, (target, place) in enumerate(zip(ik.targets, places, strict=True)):
        lit = index in (controls.hovered, controls.dragging)
        centres += [place, points.end[target.chain.effector_index]]
        radii += [TARGET_RADIUS * (HIGHLIGHT_GROWTH if lit else 1.0), EFFECTOR_RADIUS]
        colors += [target.color + (1.0 - target.color) * (HIGHLIGHT if lit else 0.0)]
        colors += [1.0 - (1.0 - target.color) * 0.3]
    return np.array(centres), np.array(radii), np.array(colors)


def bone_colors(state: ViewerState) -> np.ndarray | None:
    """Per-bone colours with each active chain tinted in its target's colour, (B, 3)."""
    if state.scene is None or not state.ik.active():
        return None
    color = np.tile(BONE_COLOR, (state.scene.skeleton.num_bones, 1))
    for target in state.ik.targets:
        color[target.chain.bones] = BONE_COLOR + (target.color - BONE_COLOR) * CHAIN_TINT
    return color


def upload_points(renderer: Renderer, state: ViewerState, points: BonePoints | None) -> None:
    """Write ``points`` (from :func:`current_points`) and the IK markers into the renderer.

    The bones and, for joints placed by position channels, the links to them
    (:meth:`viewer.model.scene.Scene.segments`) are drawn; then those of the
    figures beside the character made from the motion shown (retargets), at
    the same frame, standing on its floor.
    """
    renderer.update_markers(*markers(state, points))
    if points is None:
        empty = np.zeros((0, 3))
        renderer.update_pose(empty, empty, np.zeros(0), np.zeros(0), 0.0)
        return
    floor = state.floor_height()
    drawn = [state.scene.segments(points)]
    for figure in state.scene.beside_of(state.motion()):
        drawn.append(figure.scene.segments(figure.points(state.playback.frame, floor)))
    color = bone_colors(state)
    if color is not None:
        color = np.concatenate(
            [color[drawn[0].bone], *(np.tile(BONE_COLOR, (len(d.bone), 1)) for d in drawn[1:])]
        )
    renderer.update_pose(
        *(np.concatenate([getattr(d, name) for d in drawn]) for name in SEGMENT_PARTS),
        floor,
        color,
    )


def frame_camera(state: ViewerState) -> None:
    """Aim the camera at the shown frame's character (and the figures beside it) from the
    default angles."""
    points = current_points(state)
    if points is not None:
        floor, frame = state.floor_height(), state.playback.frame
        beside = [f.points(frame, floor).end for f in state.scene.beside_of(state.motion())]
        state.camera.reset(np.concatenate([points.end, *beside]))
