"""The per-frame steps shared by the window and the headless renderer.

posture of the shown frame -> IK if targets are active -> forward kinematics
-> instance buffers (bones, joints, target and effector markers).
"""

from __future__ import annotations

import numpy as np

from .figure import BONE_COLOR
from .renderer import Renderer
from .state import ViewerState

TARGET_RADIUS = 0.04  # metres
PICK_RADIUS = 0.06  # metres: a little more than the sphere, easier to grab
EFFECTOR_RADIUS = 0.026  # metres
HIGHLIGHT = 0.35  # how far a hovered or dragged target's colour goes towards white
HIGHLIGHT_GROWTH = 1.3
CHAIN_TINT = 0.45  # how far a chain's bones take their target's colour


def update_ik(state: ViewerState) -> None:
    """Solve the active targets on the shown frame, from the previous solution.

    Should the solver refuse its input, IK is switched off and the status
    line says why, instead of the frame loop failing.
    """
    if state.scene is None or not state.ik.active():
        return
    try:
        state.ik.solve(state.scene.skeleton, state.posture())
    except ValueError as error:
        state.ik.enabled = False
        state.report(f"IK switched off: {error}", error=True)


def current_pose(state: ViewerState) -> tuple[np.ndarray, np.ndarray] | None:
    """Bone start and end points of what is shown now (with IK applied when active).

    Returns
    -------
    pose : tuple of ndarray, shape (B, 3) each, or None
        Start and end points in metres; ``None`` when no skeleton is loaded.
    """
    posture = state.shown_posture()
    if posture is None:
        return None
    return state.scene.display_pose(posture)


def target_points(state: ViewerState) -> np.ndarray:
    """Display positions of the IK targets, shape (T, 3), metres."""
    if state.scene is None or not state.ik.targets:
        return np.zeros((0, 3))
    return np.array([t.position for t in state.ik.targets]) * state.scene.scale


def markers(
    state: ViewerState, pose: tuple[np.ndarray, np.ndarray] | None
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
    ik = state.ik
    if pose is None or not ik.active():
        return np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))
    centres, radii, colors = [], [], []
    for index, (target, point) in enumerate(zip(ik.targets, target_points(state), strict=True)):
        lit = index in (ik.hovered, ik.dragging)
        centres += [point, pose[1][target.chain.effector_index]]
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


def upload_pose(
    renderer: Renderer, state: ViewerState, pose: tuple[np.ndarray, np.ndarray] | None
) -> None:
    """Write ``pose`` (from :func:`current_pose`) and the IK markers into the renderer."""
    renderer.update_markers(*markers(state, pose))
    if pose is None:
        empty = np.zeros((0, 3))
        renderer.update_pose(empty, empty, np.zeros(0), np.zeros(0), 0.0)
        return
    start, end = pose
    scene = state.scene
    renderer.update_pose(
        start,
        end,
        scene.bone_radius,
        scene.joint_radius,
        state.floor_height(),
        bone_colors(state),
    )


def frame_camera(state: ViewerState) -> None:
    """Aim the camera at the shown frame's character from the default angles."""
    pose = current_pose(state)
    if pose is not None:
        state.camera.reset(pose[1])
