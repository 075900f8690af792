"""The Curves section: one bone's dof angles over the whole motion (implot).

The original (before the keys) thin, the edited motion thick, the keys as
markers, detected contacts shaded, and the current frame as a line to drag.
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot

from ..model.state import ViewerState
from .requests import Requests

PLOT_HEIGHT = 170.0
"""Height of the plot, screen points at scale 1."""
AXES = "xyz"
CURSOR_COLOR = imgui.ImVec4(1.0, 0.25, 0.25, 1.0)


def first_curve_bone(state: ViewerState) -> int:
    """The bone plotted first: the selected target's effector, else the first below the root
    with rotational dofs."""
    targets, selected = state.ik.targets, state.ik_controls.selected_target
    if targets and selected is not None and 0 <= selected < len(targets):
        return targets[selected].chain.effector_index
    rotating = np.flatnonzero(state.scene.skeleton.dof_mask.any(axis=1)[1:])
    return int(rotating[0]) + 1 if len(rotating) else 0


def curves_section(state: ViewerState, requests: Requests) -> None:
    """The bone chooser and the plot of its rotational dofs against the file's frame numbers."""
    loaded, scene = state.motion(), state.scene
    if loaded is None or not requests.widget("curves_header", imgui.collapsing_header("Curves")):
        return
    skeleton, controls = scene.skeleton, state.edit
    names = list(skeleton.bone_names)
    if controls.curve_bone is None or controls.curve_bone >= len(names):
        controls.curve_bone = first_curve_bone(state)
    changed, bone = imgui.combo("Bone##curves", controls.curve_bone, names)
    requests.widget("curve_bone")
    if changed:
        controls.curve_bone = bone
    bone = controls.curve_bone
    axes = np.flatnonzero(skeleton.dof_mask[bone])
    if not len(axes):
        imgui.text(f"{names[bone]} has no rotational dofs")
        return
    first = loaded.motion.first_frame
    frames = first + np.arange(loaded.motion.num_frames, dtype=np.float64)
    edited = loaded.motion.angles[:, bone]
    original = loaded.base.angles[:, bone]
    scale = imgui.get_font_size() / 13.0
    if not implot.begin_plot("##curves", imgui.ImVec2(-1, PLOT_HEIGHT * scale)):
        return
    requests.widget("curves")
    auto = implot.AxisFlags_.auto_fit
    unit = "degrees" if loaded.motion.degrees else "radians"
    implot.setup_axes("frame", unit, auto, auto)
    values = np.concatenate([edited[:, axes].ravel(), original[:, axes].ravel()])
    low, high = float(values.min()), float(values.max())
    contacts = controls.shown_contacts(loaded)
    if contacts is not None and contacts.bones:
        touching = np.any([contacts.mask(b) for b in contacts.bones], axis=0)
        implot.plot_shaded(
            "contact",
            frames,
            np.where(touching, high, low),
            low,
            implot.Spec(fill_alpha=0.2),
        )
    for axis in axes:
        implot.plot_line(f"r{AXES[axis]} original", frames, original[:, axis].copy())
        implot.plot_line(
            f"r{AXES[axis]}", frames, edited[:, axis].copy(), implot.Spec(line_weight=2.5)
        )
    keys = np.array(loaded.edits.keys.frames, dtype=int)
    if len(keys):
        for axis in axes:
            implot.plot_scatter(
                f"keys r{AXES[axis]}",
                first + keys.astype(np.float64),
                edited[keys, axis].copy(),
                implot.Spec(marker=implot.Marker_.diamond, marker_size=5.0),
            )
    moved, number = implot.drag_line_x(0, float(state.frame_number()), CURSOR_COLOR, 2.0)[:2]
    if moved:
        state.seek_number(round(number))
    implot.end_plot()
