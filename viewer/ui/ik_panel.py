"""The inverse kinematics panel, the unsaved-changes and recovery prompts: plain functions of the
state.

The panel adds and removes chains, shows each target's status, priority and
position, holds the posing switches and pins (:mod:`viewer.ui.posing_panel`),
edits the solver's options live, bakes and saves the motion, and plots the
last solve's convergence. Rectangles of the widgets a script may want to
click are reported in ``Requests.widgets`` (the trace records them).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from imgui_bundle import imgui, implot

from kinematics.ik.options import FAILURE_POLICIES, LIMIT_MODES, SOLVER_NAMES
from kinematics.ik.reference import REFERENCES

from ..edit.bake_save import save_path
from ..edit.undo import begin_gesture, finish_gesture
from ..model.ik_session import ORIENTATIONS, IKTarget
from ..model.presets import default_custom_chain, presets
from ..model.state import ViewerState
from .panels import (
    ERROR_COLOR,
    MUTED_COLOR,
    begin_docked,
    button_width,
    label_room,
    show_message,
)
from .posing_panel import posing_section
from .requests import Requests

PLOT_HEIGHT = 130
REFERENCE_WIDTH = 100  # the world/character combo of a target row, screen points
PRIORITY_WIDTH = 80  # the priority field of a target row, screen points
MAX_RESTARTS = 20  # the slider's range; the library accepts more
OK_COLOR = imgui.ImVec4(0.5, 0.9, 0.5, 1.0)
MIN_PLOTTED_ERROR = 1e-9  # the log axis cannot show 0
UNSAVED_TITLE = "Unsaved changes"
RECOVERY_TITLE = "Recover edits"


def draw_ik_panel(state: ViewerState, requests: Requests) -> None:
    """The "Inverse kinematics" panel docked at the right edge."""
    if state.scene is None:
        return
    panels = state.panels
    panels.right_open = begin_docked("Inverse kinematics", "right", panels.right_open, requests)
    if not panels.right_open:
        return
    widget, controls = requests.widget, state.ik_controls
    changed, enabled = widget("enabled", imgui.checkbox("IK enabled", state.ik.enabled))
    if changed and enabled:
        state.resolve("ik")
    state.ik.enabled = enabled
    imgui.same_line()
    shown = imgui.checkbox("Gizmo on selected", controls.show_gizmo)
    controls.show_gizmo = widget("gizmo", shown)[1]
    show_message(state, "ik")
    chains_section(state, requests)
    posing_section(state, requests)
    solver_section(state, requests)
    bake_section(state, requests)
    convergence_plot(state)  # last: a readout, the actions above it stay in view
    imgui.end()


def chains_section(state: ViewerState, requests: Requests) -> None:
    """Add chains (a preset or any base/effector pair), list targets with status and position."""
    if not imgui.collapsing_header("Chains and targets", imgui.TreeNodeFlags_.default_open):
        return
    ik, controls, skeleton = state.ik, state.ik_controls, state.scene.skeleton
    chains = presets(skeleton)
    names = list(chains)
    if names:
        labels = [f"{name}  ({chains[name].partition('@')[0]})" for name in names]
        controls.preset = min(controls.preset, len(names) - 1)
        imgui.set_next_item_width(-button_width("Add") - imgui.get_style().item_spacing.x)
        chosen = imgui.combo("##preset", controls.preset, labels)
        controls.preset = requests.widget("preset", chosen)[1]
        imgui.same_line()
        if requests.widget("add_preset", imgui.button("Add##preset")):
            requests.add_chain = chains[names[controls.preset]]
    custom_chain_row(state, requests)
    show_message(state, "chains")
    if not ik.targets:
        imgui.text_colored(MUTED_COLOR, "No chains: drag any joint, or add a chain.")
    for index, target in enumerate(list(ik.targets)):
        imgui.push_id(index)
        target_row(state, index, target, requests)
        imgui.pop_id()
    if ik.targets and requests.widget("reset_posture", imgui.button("Reset posture")):
        requests.reset_posture = True


def custom_chain_row(state: ViewerState, requests: Requests) -> None:
    """Any base bone and, to choose from, only the bones below it as effectors; "Add"."""
    controls, skeleton = state.ik_controls, state.scene.skeleton
    bases = skeleton.chain_bases
    if controls.custom is None or controls.custom[0] not in bases:
        controls.custom = default_custom_chain(skeleton)
    effectors = skeleton.descendants(controls.custom[0])
    spacing = imgui.get_style().item_spacing.x
    room = imgui.get_content_region_avail().x - imgui.calc_text_size("to").x
    width = (room - button_width("Add") - 3 * spacing) / 2
    names = skeleton.bone_names
    imgui.set_next_item_width(width)
    chosen = imgui.combo("##base", bases.index(controls.custom[0]), [names[b] for b in bases])
    if requests.widget("custom_base", chosen)[0]:
        controls.custom[0] = bases[chosen[1]]
        effectors = skeleton.descendants(controls.custom[0])
    if controls.custom[1] not in effectors:
        controls.custom[1] = skeleton.limb_end(controls.custom[0])
    imgui.same_line()
    imgui.text("to")
    imgui.same_line()
    imgui.set_next_item_width(width)
    picked = imgui.combo(
        "##effector", effectors.index(controls.custom[1]), [names[b] for b in effectors]
    )
    if requests.widget("custom_effector", picked)[0]:
        controls.custom[1] = effectors[picked[1]]
    imgui.same_line()
    if requests.widget("add_custom", imgui.button("Add##custom")):
        requests.add_chain = f"{names[controls.custom[0]]}:{names[controls.custom[1]]}"


def target_row(state: ViewerState, index: int, target: IKTarget, requests: Requests) -> None:
    """One target: colour, chain (selectable), remove, status, x/y/z and "to effector"."""
    ik, controls = state.ik, state.ik_controls
    color = imgui.ImVec4(*(float(c) for c in np.sqrt(target.color)), 1.0)
    imgui.separator()
    imgui.color_button("##color", color, imgui.ColorEditFlags_.no_tooltip)
    imgui.same_line()
    chosen = index == controls.selected_target
    room = imgui.get_content_region_avail().x - button_width("Remove") - REFERENCE_WIDTH
    if imgui.selectable(target.name, chosen, 0, imgui.ImVec2(room, 0))[0]:
        controls.selected_target = index
    imgui.same_line()
    imgui.set_next_item_width(REFERENCE_WIDTH - imgui.get_style().item_spacing.x * 2)
    picked = choice(requests, f"reference_{index}", target.reference, REFERENCES)
    if picked is not None:
        requests.reference = (index, picked)
    imgui.same_line()
    if imgui.small_button("Remove"):
        requests.remove_target = index
    imgui.text("orientation")
    imgui.same_line()
    imgui.set_next_item_width(REFERENCE_WIDTH - imgui.get_style().item_spacing.x * 2)
    picked = choice(requests, f"orientation_{index}", target.orientation, ORIENTATIONS)
    if picked is not None:
        requests.orientation = (index, picked)
    imgui.same_line()
    imgui.text("priority")
    imgui.same_line()
    imgui.set_next_item_width(PRIORITY_WIDTH * imgui.get_style().font_scale_dpi)
    level = ik.posing.target_priority(target.priority)
    changed, typed = requests.widget(f"priority_{index}", imgui.input_int("##priority", level))
    if changed and typed >= 0 and typed != level:
        requests.priority = (index, typed)
    if imgui.is_item_hovered():
        imgui.set_tooltip("0 first; each later level is solved without moving the earlier ones")
    if target.orientation != "free":
        imgui.text_colored(MUTED_COLOR, "W move, E rotate")
    error = target.error()
    if error is None:
        imgui.text_colored(MUTED_COLOR, "not solved yet")
    else:
        angle = target.orientation_error()
        reached = error < ik.options.epsilon and (
            angle is None or angle <= ik.options.angle_tolerance
        )
        result = target.result
        turned = "" if angle is None else f", {angle:.2g} deg"
        imgui.push_style_color(imgui.Col_.text, OK_COLOR if reached else ERROR_COLOR)
        imgui.text_wrapped(
            f"{'converged' if reached else 'unreachable'}: {result.iterations} it, "
            f"error {error:.3g}{turned}, {result.seconds * 1000:.2f} ms"
        )
        imgui.pop_style_color()
    imgui.set_next_item_width(-1)
    dragged = imgui.drag_float3("##target", target.position.tolist(), 0.05)
    changed, position = requests.widget(f"target_{index}", dragged)
    history, field = state.history, f"field_{index}"
    if changed and np.isfinite(position).all():
        begin_gesture(state, field, f"Move target {target.chain.effector}")
        target.position = np.array(position, dtype=float)
    if history.dragging(field) and imgui.is_item_deactivated():
        finish_gesture(state, field)  # typed or dragged: one step once let go
    if requests.widget(f"to_effector_{index}", imgui.small_button("Target to effector")):
        requests.to_effector = index


def choice(requests: Requests, name: str, current: str, choices) -> str | None:
    """A combo of ``choices`` showing ``current``; the one picked, if another, else None.

    The combo and each of its entries are recorded in ``requests`` as
    ``name`` and ``name_CHOICE``, so that a script can click them.
    """
    picked = None
    opened = imgui.begin_combo(f"##{name}", current)
    requests.widget(name)
    if opened:
        for option in choices:
            chosen = imgui.selectable(option, option == current)[0]
            requests.widget(f"{name}_{option}")
            if chosen and option != current:
                picked = option
        imgui.end_combo()
    return picked


def solver_section(state: ViewerState, requests: Requests) -> None:
    """Solver, step, epsilon, max iterations, damping, limits, failure policy and restarts.

    Only the widgets that changed replace their option (ImGui's float sliders
    would otherwise round every value to single precision).
    """
    if not imgui.collapsing_header("Solver", imgui.TreeNodeFlags_.default_open):
        return
    # Clamped also when a value is typed (ctrl+click), so the solver never sees one out of range.
    widget, options = requests.widget, state.ik.options
    log = imgui.SliderFlags_.logarithmic | imgui.SliderFlags_.always_clamp
    clamp = imgui.SliderFlags_.always_clamp
    modes, policies = list(LIMIT_MODES), list(FAILURE_POLICIES)
    edits = {}
    imgui.push_item_width(-label_room("Max iterations"))

    def edit(name: str, drawn, choices=None) -> None:
        changed, value = widget(name, drawn)
        if changed and choices is None and not np.isfinite(value):
            return  # "nan" typed after a Ctrl+click: always_clamp lets it through
        if changed:
            edits[name] = value if choices is None else choices[value]

    edit(
        "solver",
        imgui.combo("Solver", SOLVER_NAMES.index(options.solver), SOLVER_NAMES),
        SOLVER_NAMES,
    )
    edit("step", imgui.slider_float("Step", options.step, 0.001, 1.0, "%.3f", log))
    edit("epsilon", imgui.slider_float("Epsilon", options.epsilon, 1e-5, 1.0, "%.5f", log))
    edit(
        "max_iterations",
        imgui.slider_int("Max iterations", options.max_iterations, 1, 10000, "%d", log),
    )
    imgui.begin_disabled(options.solver != "dls")
    edit("damping", imgui.slider_float("Damping", options.damping, 0.001, 10.0, "%.3f", log))
    imgui.end_disabled()
    labels = list(LIMIT_MODES.values())
    edit("limits", imgui.combo("Joint limits", modes.index(options.limits), labels), modes)
    policy = policies.index(options.on_failure)
    edit("on_failure", imgui.combo("On failure", policy, policies), policies)
    edit("restarts", imgui.slider_int("Restarts", options.restarts, 0, MAX_RESTARTS, "%d", clamp))
    if imgui.is_item_hovered():
        imgui.set_tooltip("New starts when a descent stalls short of the target; 0: one descent")
    angle = imgui.slider_float("Angle tol.", options.angle_tolerance, 0.01, 10.0, "%.2f deg", log)
    edit("angle_tolerance", angle)
    if imgui.is_item_hovered():
        imgui.set_tooltip("Convergence angle of oriented targets, degrees")
    imgui.pop_item_width()
    edited = replace(options, **edits)
    if edited != options:
        state.ik.options = edited
        state.ik.restart()


def convergence_plot(state: ViewerState) -> None:
    """Error per iteration of the last solve that iterated, log scale, with epsilon."""
    if not imgui.collapsing_header("Convergence", imgui.TreeNodeFlags_.default_open):
        return
    last = state.ik.last
    if state.ik.solving:
        imgui.text_colored(MUTED_COLOR, f"solving... {state.ik.pending.iterations} it so far")
    if last is None:
        imgui.text_colored(MUTED_COLOR, "No solve yet.")
        return
    chains = len(state.ik.last_chains)
    imgui.text_wrapped(
        f"last solve ({chains} chain{'s' if chains != 1 else ''}): "
        f"{'converged' if last.converged else 'not converged'}, {last.iterations} it, "
        f"{last.restarts} restart{'s' if last.restarts != 1 else ''}, error {last.error:.3g}"
    )
    if implot.begin_plot("##convergence", imgui.ImVec2(-1, PLOT_HEIGHT)):
        auto = implot.AxisFlags_.auto_fit
        implot.setup_axes("iteration", "error", auto, auto)
        implot.setup_axis_scale(implot.ImAxis_.y1, implot.Scale_.log10)
        errors = np.maximum(np.asarray(last.errors, dtype=np.float64), MIN_PLOTTED_ERROR)
        iterations = np.arange(len(errors), dtype=np.float64)
        implot.plot_line("error", iterations, errors)
        epsilon = np.full(2, state.ik.options.epsilon)
        implot.plot_line("epsilon", np.array([0.0, max(len(errors) - 1, 1.0)]), epsilon)
        implot.end_plot()


def bake_section(state: ViewerState, requests: Requests) -> None:
    """Frame range, bake, save path and "Save" (AMC or BVH by the path's extension)."""
    if not imgui.collapsing_header("Bake and save", imgui.TreeNodeFlags_.default_open):
        return
    controls, loaded = state.ik_controls, state.motion()
    if loaded is None:
        imgui.text_colored(MUTED_COLOR, "Open a motion to bake IK into it.")
        return
    first, last = state.first_frame(), state.last_frame()
    controls.bake_range = [min(max(number, first), last) for number in controls.bake_range]
    imgui.set_next_item_width(160 * imgui.get_style().font_scale_dpi)
    chosen = imgui.drag_int2("Frames", controls.bake_range, 1.0, first, last)
    controls.bake_range = requests.widget("bake_range", chosen)[1]
    imgui.same_line()
    if imgui.small_button("All"):
        controls.bake_range = [first, last]
    imgui.same_line()
    if imgui.small_button("This"):
        controls.bake_range = [state.frame_number()] * 2
    imgui.begin_disabled(not (state.ik.targets or state.ik.posing.pins))
    requests.bake = imgui.button("Bake IK into frames")
    imgui.end_disabled()
    requests.widget("bake")
    imgui.set_next_item_width(-1)
    hint = str(save_path(state, loaded))
    typed = imgui.input_text_with_hint("##save_path", hint, controls.save_path)
    controls.save_path = requests.widget("save_path", typed)[1]
    requests.save_motion = requests.widget("save", imgui.button("Save"))
    if imgui.is_item_hovered():
        imgui.set_tooltip("AMC or BVH, by the file name's extension (.amc, .bvh)")
    if loaded.modified:
        imgui.same_line()
        imgui.text_colored(ERROR_COLOR, "unsaved changes")
    show_message(state, "bake")


def unsaved_prompt(state: ViewerState, requests: Requests) -> None:
    """The modal question when quitting or opening files would drop baked changes."""
    if state.prompt is None:
        return
    if not imgui.is_popup_open(UNSAVED_TITLE):
        imgui.open_popup(UNSAVED_TITLE)
    opened, _ = imgui.begin_popup_modal(UNSAVED_TITLE, None, imgui.WindowFlags_.always_auto_resize)
    if not opened:
        return
    doing = "quitting" if state.prompt.action == "quit" else "opening other files"
    imgui.text(f"Baked changes in {', '.join(state.unsaved())} are not saved.")
    imgui.text(f"Save them before {doing}?")
    for answer in ("Save", "Discard", "Cancel"):
        if requests.widget(f"prompt_{answer.lower()}", imgui.button(answer, imgui.ImVec2(90, 0))):
            requests.answer = answer.lower()
            imgui.close_current_popup()
        imgui.same_line()
    imgui.new_line()
    imgui.end_popup()


def recovery_prompt(state: ViewerState, requests: Requests) -> None:
    """The modal offer, at start, of the edits a killed viewer left in its autosave."""
    offer = state.autosave.offer
    if offer is None or state.prompt is not None:
        return
    if not imgui.is_popup_open(RECOVERY_TITLE):
        imgui.open_popup(RECOVERY_TITLE)
    flags = imgui.WindowFlags_.always_auto_resize
    opened, _ = imgui.begin_popup_modal(RECOVERY_TITLE, None, flags)
    if not opened:
        return
    imgui.text_unformatted(offer.text)
    for answer, name in (("Recover", "recover"), ("Discard", "discard_recovery")):
        if requests.widget(name, imgui.button(answer, imgui.ImVec2(90, 0))):
            requests.recovery = answer.lower()
            imgui.close_current_popup()
        imgui.same_line()
    imgui.new_line()
    imgui.end_popup()
