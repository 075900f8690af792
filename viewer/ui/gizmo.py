"""The ImGuizmo translate gizmo on the selected IK target, for moves along one axis or plane.

ImGuizmo reads and writes column-major 4x4 float arrays (OpenGL's layout); the
camera's matrices are row-major numpy arrays, so they are transposed here.
The gizmo is drawn into ImGui's background draw list, under the panels, and
only reacts where no panel is under the cursor.
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, imguizmo

from ..edit.undo import begin_gesture, finish_gesture
from ..model.figure import up_rotation
from ..model.state import ViewerState

gizmo = imguizmo.im_guizmo
TRIAD_LENGTH = 0.12  # metres
TRIAD_COLORS = (0xFF4040E0, 0xFF40C040, 0xFFE06040)  # ImGui's ABGR: red, green, blue


def column_major(matrix: np.ndarray) -> imguizmo.im_guizmo.Matrix16:
    """A row-major (4, 4) matrix as ImGuizmo's column-major ``Matrix16``."""
    return gizmo.Matrix16(np.asarray(matrix, dtype=float).T.ravel().tolist())


def orthonormal(rotation: np.ndarray) -> np.ndarray:
    """The rotation matrix nearest ``rotation`` (3, 3): the gizmo's float32 drift removed."""
    left, _, right = np.linalg.svd(rotation)
    nearest = left @ right
    return nearest if np.linalg.det(nearest) > 0 else left @ np.diag([1.0, 1.0, -1.0]) @ right


def draw_triads(state: ViewerState, size: tuple[float, float]) -> None:
    """A small axis triad (x red, y green, z blue) at each oriented target, under the panels."""
    scene = state.scene
    if scene is None or not state.ik.active() or min(size) <= 0:
        return
    draw = imgui.get_background_draw_list()
    up = up_rotation(scene.up)
    for target in state.ik.targets:
        if target.rotation is None:
            continue
        centre = scene.to_display(target.position)
        axes = centre + TRIAD_LENGTH * (up @ target.rotation).T
        points = state.camera.project(np.vstack([centre, axes]), size)
        for end, color in zip(points[1:], TRIAD_COLORS, strict=True):
            draw.add_line(imgui.ImVec2(*points[0]), imgui.ImVec2(*end), color, 2.0)


def target_gizmo(state: ViewerState, size: tuple[float, float]) -> bool:
    """Draw the gizmo on the selected target and move or turn the target with it.

    In ``"rotate"`` mode (key E; W goes back to ``"translate"``) the gizmo
    turns the target's orientation, which becomes ``"set"``. A move or turn
    from press to release is one undoable step ("Move target lhand",
    "Rotate target lhand").

    Call once per frame after ``imgui.new_frame()`` and ``gizmo.begin_frame()``,
    before the mouse is given to target dragging and the camera. The gizmo
    stays inert while the cursor is on a target sphere or a sphere or joint
    is being dragged, so a press on the sphere always grabs the sphere.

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
    shown = ik.active() and bool(ik.targets) and controls.show_gizmo
    if state.scene is None or not shown or min(size) <= 0:
        controls.gizmo_busy = False
        return False
    target = ik.targets[min(controls.selected_target, len(ik.targets) - 1)]
    scene = state.scene
    up = up_rotation(scene.up)
    rotating = controls.gizmo_mode == "rotate"
    model = np.eye(4)
    model[:3, 3] = scene.to_display(target.position)
    if target.rotation is not None:
        model[:3, :3] = up @ target.rotation
    matrix = column_major(model)
    camera = state.camera
    gizmo.set_drawlist(imgui.get_background_draw_list())
    gizmo.set_rect(0.0, 0.0, float(size[0]), float(size[1]))
    enabled = controls.hovered is None and controls.dragging is None and ik.posing.drag is None
    gizmo.enable(enabled)
    moved = gizmo.manipulate(
        column_major(camera.view_matrix()),
        column_major(camera.projection_matrix(size[0] / size[1])),
        gizmo.OPERATION.rotate if rotating else gizmo.OPERATION.translate,
        gizmo.MODE.local if rotating else gizmo.MODE.world,
        matrix,
    )
    history = state.history
    if moved:
        if not history.dragging("gizmo"):  # one undoable step from press to release
            verb = "Rotate" if rotating else "Move"
            begin_gesture(state, "gizmo", f"{verb} target {target.chain.effector}")
        placed = np.array(matrix.values, dtype=float).reshape(4, 4).T
        if rotating:
            target.orientation = "set"
            target.rotation = orthonormal(up.T @ placed[:3, :3])
        else:
            target.position = scene.from_display(placed[:3, 3])
    using = gizmo.is_using()
    if not using and history.dragging("gizmo"):
        finish_gesture(state, "gizmo")
    controls.gizmo_busy = enabled and (using or gizmo.is_over())
    return controls.gizmo_busy
