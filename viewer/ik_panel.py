"""The inverse kinematics panel and the unsaved-changes prompt: plain functions of the state.

The panel adds and removes chains, shows each target's status and position,
edits the solver parameters live, plots the last solve's convergence, and
bakes and saves the motion. Rectangles of the widgets a script may want to
click are reported in ``Requests.widgets`` (the trace records them).
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot

from .ik_session import FAILURE_POLICIES, LIMIT_MODES, PRESETS, SOLVERS, IKTarget
from .motion_edit import bake_selected, save_path
from .panels import ERROR_COLOR, MUTED_COLOR, Requests
from .state import ViewerState

IK_PANEL_WIDTH = 380
PLOT_HEIGHT = 130
MAX_RESTARTS = 20
OK_COLOR = imgui.ImVec4(0.5, 0.9, 0.5, 1.0)
MIN_PLOTTED_ERROR = 1e-9  # the log axis cannot show 0
UNSAVED_TITLE = "Unsaved changes"


def remember(requests: Requests, name: str) -> None:
    """Record the last widget's rectangle ``[x, y, width, height]`` under ``name``."""
    low, high = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    requests.widgets[name] = [low.x, low.y, high.x - low.x, high.y - low.y]


def draw_ik_panel(state: ViewerState, requests: Requests) -> None:
    """The "Inverse kinematics" window at the top right (collapsed at first without chains)."""
    if state.scene is None:
        return
    scale = imgui.get_style().font_scale_dpi
    width = IK_PANEL_WIDTH * scale
    display = imgui.get_io().display_size
    imgui.set_next_window_pos(
        imgui.ImVec2(display.x - 10, 10), imgui.Cond_.first_use_ever, imgui.ImVec2(1.0, 0.0)
    )
    imgui.set_next_window_size_constraints(
        imgui.ImVec2(width, 0), imgui.ImVec2(width, max(display.y - 20, 100))
    )
    imgui.set_next_window_collapsed(not state.ik.targets, imgui.Cond_.first_use_ever)
    expanded, _ = imgui.begin("Inverse kinematics", None, imgui.WindowFlags_.always_auto_resize)
    left = imgui.get_window_pos().x
    if expanded and left > display.x * 3 / 4 - width:
        requests.covered_right = display.x - left
    if expanded:
        state.ik.enabled = imgui.checkbox("IK enabled", state.ik.enabled)[1]
        remember(requests, "enabled")
        imgui.same_line()
        state.ik.show_gizmo = imgui.checkbox("Gizmo on selected", state.ik.show_gizmo)[1]
        remember(requests, "gizmo")
        chains_section(state, requests)
        solver_section(state, requests)
        convergence_plot(state)
        bake_section(state, requests)
    imgui.end()


def chains_section(state: ViewerState, requests: Requests) -> None:
    """Add chains (a preset or any base/effector pair), list targets with status and position."""
    if not imgui.collapsing_header("Chains and targets", imgui.TreeNodeFlags_.default_open):
        return
    ik, skeleton = state.ik, state.scene.skeleton
    names = list(PRESETS)
    labels = [f"{name}  ({PRESETS[name]})" for name in names]
    imgui.set_next_item_width(-80)
    ik.preset = imgui.combo("##preset", ik.preset, labels)[1]
    imgui.same_line()
    if imgui.button("Add##preset"):
        add_chain(state, PRESETS[names[ik.preset]])
    remember(requests, "add_preset")
    bones = list(skeleton.bone_names)
    imgui.set_next_item_width(120 * imgui.get_style().font_scale_dpi)
    ik.custom[0] = imgui.combo("##base", ik.custom[0], bones)[1]
    imgui.same_line()
    imgui.text("to")
    imgui.same_line()
    imgui.set_next_item_width(120 * imgui.get_style().font_scale_dpi)
    ik.custom[1] = imgui.combo("##effector", ik.custom[1], bones)[1]
    imgui.same_line()
    if imgui.button("Add##custom"):
        add_chain(state, f"{bones[ik.custom[0]]}:{bones[ik.custom[1]]}")
    if not ik.targets:
        imgui.text_colored(MUTED_COLOR, "No chains: add one, then drag its sphere.")
    for index, target in enumerate(list(ik.targets)):
        imgui.push_id(index)
        target_row(state, index, target, requests)
        imgui.pop_id()
    if ik.targets and imgui.button("Reset posture"):
        ik.reset_posture(skeleton, state.posture())
    remember(requests, "reset_posture")


def add_chain(state: ViewerState, text: str) -> None:
    """Add a chain with its target on its effector, or report why it cannot be."""
    try:
        target = state.ik.add(state.scene.skeleton, text, state.posture())
    except ValueError as error:
        state.report(str(error), error=True)
        return
    state.report(f"added chain {target.name}")


def target_row(state: ViewerState, index: int, target: IKTarget, requests: Requests) -> None:
    """One target: colour, chain (selectable), remove, status, x/y/z and "to effector"."""
    ik = state.ik
    color = imgui.ImVec4(*(float(c) for c in np.sqrt(target.color)), 1.0)
    imgui.separator()
    imgui.color_button("##color", color, imgui.ColorEditFlags_.no_tooltip)
    imgui.same_line()
    if imgui.selectable(target.name, index == ik.selected, 0, imgui.ImVec2(220, 0))[0]:
        ik.selected = index
    imgui.same_line()
    if imgui.small_button("Remove"):
        ik.remove(index)
        return
    error = target.error()
    if error is None:
        imgui.text_colored(MUTED_COLOR, "not solved yet")
    else:
        reached = error < ik.parameters.epsilon
        result = target.result
        imgui.text_colored(
            OK_COLOR if reached else ERROR_COLOR,
            f"{'converged' if reached else 'unreachable'}: {result.iterations} it, "
            f"error {error:.2g}, {result.seconds * 1000:.2f} ms",
        )
    imgui.set_next_item_width(-1)
    changed, position = imgui.drag_float3("##target", target.position.tolist(), 0.05)
    remember(requests, f"target_{index}")
    if changed and np.isfinite(position).all():
        target.position = np.array(position, dtype=float)
    if imgui.small_button("Target to effector"):
        ik.target_to_effector(index)
    remember(requests, f"to_effector_{index}")


def solver_section(state: ViewerState, requests: Requests) -> None:
    """Solver, step, epsilon, max iterations, damping, limits, failure policy and restarts."""
    if not imgui.collapsing_header("Solver", imgui.TreeNodeFlags_.default_open):
        return
    # Clamped also when a value is typed (ctrl+click), so the solver never sees one out of range.
    params = state.ik.parameters
    log = imgui.SliderFlags_.logarithmic | imgui.SliderFlags_.always_clamp
    before = params.solve_arguments()
    params.solver = SOLVERS[imgui.combo("Solver", SOLVERS.index(params.solver), SOLVERS)[1]]
    remember(requests, "solver")
    changed, value = imgui.slider_float("Step", params.step, 0.001, 1.0, "%.3f", log)
    params.step = value if changed else params.step
    remember(requests, "step")
    changed, value = imgui.slider_float("Epsilon", params.epsilon, 1e-5, 1.0, "%.5f", log)
    params.epsilon = value if changed else params.epsilon
    remember(requests, "epsilon")
    changed, value = imgui.slider_int("Max iterations", params.max_iterations, 1, 10000, "%d", log)
    params.max_iterations = value if changed else params.max_iterations
    remember(requests, "max_iterations")
    imgui.begin_disabled(params.solver != "dls")
    changed, value = imgui.slider_float("Damping", params.damping, 0.001, 10.0, "%.3f", log)
    params.damping = value if changed else params.damping
    imgui.end_disabled()
    remember(requests, "damping")
    modes = list(LIMIT_MODES)
    params.limits = modes[imgui.combo("Joint limits", modes.index(params.limits), modes)[1]]
    remember(requests, "limits")
    policies = list(FAILURE_POLICIES)
    choice = imgui.combo("On failure", policies.index(params.on_failure), policies)[1]
    params.on_failure = policies[choice]
    remember(requests, "on_failure")
    flags = imgui.SliderFlags_.always_clamp
    changed, value = imgui.slider_int("Restarts", params.restarts, 0, MAX_RESTARTS, "%d", flags)
    params.restarts = value if changed else params.restarts
    remember(requests, "restarts")
    if imgui.is_item_hovered():
        imgui.set_tooltip("New starts when a descent stalls short of the target; 0: one descent")
    if params.solve_arguments() != before:
        state.ik.restart()


def convergence_plot(state: ViewerState) -> None:
    """Error per iteration of the last solve that iterated, log scale, with epsilon."""
    if not imgui.collapsing_header("Convergence", imgui.TreeNodeFlags_.default_open):
        return
    last = state.ik.last
    if last is None:
        imgui.text_colored(MUTED_COLOR, "No solve yet.")
        return
    imgui.text(
        f"last solve: {'converged' if last.converged else 'not converged'}, "
        f"{last.iterations} it, {last.restarts} restarts, error {last.error:.2g}"
    )
    if implot.begin_plot("##convergence", imgui.ImVec2(-1, PLOT_HEIGHT)):
        auto = implot.AxisFlags_.auto_fit
        implot.setup_axes("iteration", "error", auto, auto)
        implot.setup_axis_scale(implot.ImAxis_.y1, implot.Scale_.log10)
        errors = np.maximum(np.asarray(last.errors, dtype=np.float64), MIN_PLOTTED_ERROR)
        iterations = np.arange(len(errors), dtype=np.float64)
        implot.plot_line("error", iterations, errors)
        epsilon = np.full(2, state.ik.parameters.epsilon)
        implot.plot_line("epsilon", np.array([0.0, max(len(errors) - 1, 1.0)]), epsilon)
        implot.end_plot()


def bake_section(state: ViewerState, requests: Requests) -> None:
    """Frame range, bake, save path and "Save as AMC"."""
    if not imgui.collapsing_header("Bake and save", imgui.TreeNodeFlags_.default_open):
        return
    ik, loaded = state.ik, state.motion()
    if loaded is None:
        imgui.text_colored(MUTED_COLOR, "Open a motion to bake IK into it.")
        return
    last = loaded.motion.num_frames - 1
    imgui.set_next_item_width(160 * imgui.get_style().font_scale_dpi)
    ik.bake_range = imgui.drag_int2("Frames", ik.bake_range, 1.0, 0, last)[1]
    imgui.same_line()
    if imgui.small_button("All"):
        ik.bake_range = [0, last]
    imgui.same_line()
    if imgui.small_button("This"):
        ik.bake_range = [state.playback.frame] * 2
    imgui.begin_disabled(not ik.targets)
    if imgui.button("Bake IK into frames"):
        bake_selected(state)
    imgui.end_disabled()
    remember(requests, "bake")
    imgui.set_next_item_width(-1)
    hint = str(save_path(state, loaded))
    ik.save_path = imgui.input_text_with_hint("##save_path", hint, ik.save_path)[1]
    remember(requests, "save_path")
    if imgui.button("Save as AMC"):
        requests.save_motion = True
    remember(requests, "save")
    if loaded.modified:
        imgui.same_line()
        imgui.text_colored(ERROR_COLOR, "unsaved changes")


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
        if imgui.button(answer, imgui.ImVec2(90, 0)):
            requests.answer = answer.lower()
            imgui.close_current_popup()
        remember(requests, f"prompt_{answer.lower()}")
        imgui.same_line()
    imgui.new_line()
    imgui.end_popup()
