"""The ImGuizmo translate gizmo on the selected IK target, for moves along one axis or plane.

ImGuizmo reads and writes column-major 4x4 float arrays (OpenGL's layout); the
camera's matrices are row-major numpy arrays, so they are transposed here.
The gizmo is drawn into ImGui's background draw list, under the panels, and
only reacts where no panel is under the cursor.
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, imguizmo

from .state import ViewerState

gizmo = imguizmo.im_guizmo


def column_major(matrix: np.ndarray) -> imguizmo.im_guizmo.Matrix16:
    """A row-major (4, 4) matrix as ImGuizmo's column-major ``Matrix16``."""
    return gizmo.Matrix16(np.asarray(matrix, dtype=float).T.ravel().tolist())


def target_gizmo(state: ViewerState, size: tuple[float, float]) -> bool:
    """Draw the translate gizmo on the selected target and move the target with it.

    Call once per frame after ``imgui.new_frame()`` and ``gizmo.begin_frame()``,
    before the mouse is given to target dragging and the camera. The gizmo
    stays inert while the cursor is on a target sphere or a sphere is being
    dragged, so a press on the sphere always grabs the sphere.

    Parameters
    ----------
    state : ViewerState
        The selected target's position is updated (file units).
    size : tuple of float
        Window width and height in screen points.

    Returns
    -------
    busy : bool
        Whether the gizmo has the mouse (hovered or in use): then neither
        target dragging nor the camera may take it.
    """
    ik, controls = state.ik, state.ik_controls
    if state.scene is None or not ik.active() or not controls.show_gizmo or min(size) <= 0:
        return False
    target = ik.targets[min(controls.selected_target, len(ik.targets) - 1)]
    scene = state.scene
    model = np.eye(4)
    model[:3, 3] = scene.to_display(target.position)
    matrix = column_major(model)
    camera = state.camera
    gizmo.set_drawlist(imgui.get_background_draw_list())
    gizmo.set_rect(0.0, 0.0, float(size[0]), float(size[1]))
    enabled = controls.hovered is None and controls.dragging is None
    gizmo.enable(enabled)
    moved = gizmo.manipulate(
        column_major(camera.view_matrix()),
        column_major(camera.projection_matrix(size[0] / size[1])),
        gizmo.OPERATION.translate,
        gizmo.MODE.world,
        matrix,
    )
    if moved:
        target.position = scene.from_display(np.array(matrix.values[12:15], dtype=float))
    return enabled and (gizmo.is_using() or gizmo.is_over())
