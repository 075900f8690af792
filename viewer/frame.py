"""The per-frame steps shared by the window and the headless renderer.

posture of the shown frame -> forward kinematics -> instance buffers.
"""

from __future__ import annotations

import numpy as np

from .renderer import Renderer
from .state import ViewerState


def current_pose(state: ViewerState) -> tuple[np.ndarray, np.ndarray] | None:
    """Bone start and end points of the frame shown now.

    Returns
    -------
    pose : tuple of ndarray, shape (B, 3) each, or None
        Start and end points in metres; ``None`` when no skeleton is loaded.
    """
    posture = state.posture()
    if posture is None:
        return None
    return state.scene.display_pose(posture)


def upload_pose(
    renderer: Renderer, state: ViewerState, pose: tuple[np.ndarray, np.ndarray] | None
) -> None:
    """Write ``pose`` (from :func:`current_pose`) into the renderer's instance buffers."""
    if pose is None:
        empty = np.zeros((0, 3))
        renderer.update_pose(empty, empty, np.zeros(0), np.zeros(0), 0.0)
        return
    start, end = pose
    scene = state.scene
    renderer.update_pose(start, end, scene.bone_radius, scene.joint_radius, state.floor_height())


def frame_camera(state: ViewerState) -> None:
    """Aim the camera at the shown frame's character from the default angles."""
    pose = current_pose(state)
    if pose is not None:
        state.camera.reset(pose[1])
