"""What the mouse and the IK panel hold between frames: selection, hover, drag and widget fields.

Plain data, no GL and no ImGui; the targets themselves live in
:class:`viewer.model.ik_session.IKSession`.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class IKControls:
    """The interaction state of the IK targets and the IK panel.

    Attributes
    ----------
    selected_target : int
        Index of the target the panel and the gizmo act on.
    hovered : int or None
        Target under the mouse cursor.
    dragging : int or None
        Target being dragged with the mouse.
    hovered_joint : int or None
        Bone whose end (the joint) is under the mouse cursor, when no target is;
        the joint dragged while one is (:attr:`viewer.model.posing.Posing.drag`).
    pin_choice : int or None
        Bone shown in the panel's pin combo: the last joint pressed (``None``
        until one is, or the panel picks one).
    gizmo_mode : {"translate", "rotate"}
        What the gizmo does to the selected target (keys W and E).
    gizmo_busy : bool
        Whether the gizmo had the mouse (hovered or in use) in the last frame.
    show_gizmo : bool
        Show the translate gizmo on the selected target.
    preset : int
        Index into the skeleton's presets (:func:`viewer.model.presets.presets`) shown in the combo.
    custom : list of int
        Base and effector bone indices shown in the panel's custom combos
        (``None`` until the panel picks its default pair for the skeleton).
    bake_range : list of int
        First and last frame to bake, the file's frame numbers, inclusive.
    save_path : str
        Where "Save" writes (AMC or BVH by the extension); empty for the default name.
    """

    selected_target: int = 0
    hovered: int | None = None
    dragging: int | None = None
    hovered_joint: int | None = None
    pin_choice: int | None = None
    gizmo_mode: str = "translate"
    gizmo_busy: bool = False
    show_gizmo: bool = True
    preset: int = 0
    custom: list[int] | None = None
    bake_range: list[int] = field(default_factory=lambda: [1, 1])
    save_path: str = ""

    def targets_changed(self, count: int) -> None:
        """Keep the selection within ``count`` targets and drop any hover or drag."""
        self.selected_target = min(self.selected_target, max(count - 1, 0))
        self.hovered = self.dragging = self.hovered_joint = None
