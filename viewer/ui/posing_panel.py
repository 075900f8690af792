"""The IK panel's "Posing" section: the posing switches and the pins, a plain function of the state.

"Pin feet", "Balance" and "Translate root" switch what a solve holds
(:class:`viewer.model.posing.Posing`); any bone can be pinned from the
combo, and each pin is listed with how far the shown posture has its bone
from it, and a button to remove it. Pinning and unpinning are asked for in
``Requests`` (undoable steps the window carries out).
"""

from __future__ import annotations

from imgui_bundle import imgui

from kinematics import forward_kinematics

from ..model.state import ViewerState
from .panels import button_width, show_message
from .requests import Requests

SWITCHES = (
    ("pin_feet", "Pin feet", "Both feet stay where they are while a joint is dragged"),
    (
        "balance",
        "Balance",
        "Keep the centre of mass over its place (drawn with the support "
        "of the pinned feet); the dragged joint comes after it",
    ),
    ("translate_root", "Translate root", "Chains from the root move the hips too"),
)
"""The posing switches: attribute of :class:`~viewer.model.posing.Posing`, label, tooltip."""
HINT = (
    "Drag any joint: the whole body follows, the feet and pins stay.\n"
    "P pins the joint under the mouse where it is, or unpins it."
)
"""The section's tooltip."""


def posing_section(state: ViewerState, requests: Requests) -> None:
    """The posing switches, a bone to pin or unpin, and the pins with their drift."""
    opened = imgui.collapsing_header("Posing and pins", imgui.TreeNodeFlags_.default_open)
    if imgui.is_item_hovered():
        imgui.set_tooltip(HINT)
    if not opened:
        return
    posing, controls, skeleton = state.ik.posing, state.ik_controls, state.scene.skeleton
    for index, (name, label, tip) in enumerate(SWITCHES):
        if index:
            imgui.same_line()
        changed, value = requests.widget(name, imgui.checkbox(label, getattr(posing, name)))
        if changed:
            setattr(posing, name, value)
        if imgui.is_item_hovered():
            imgui.set_tooltip(tip)
    bones = skeleton.visible_bones
    if controls.pin_choice not in bones:
        controls.pin_choice = bones[0]
    names = skeleton.bone_names
    bone = names[controls.pin_choice]
    verb = "Unpin" if posing.pinned(bone) is not None else "Pin"
    imgui.set_next_item_width(-button_width("Unpin") - imgui.get_style().item_spacing.x)
    picked = imgui.combo("##pin_bone", bones.index(controls.pin_choice), [names[b] for b in bones])
    if requests.widget("pin_bone", picked)[0]:
        controls.pin_choice = bones[picked[1]]
    imgui.same_line()
    if requests.widget("pin_button", imgui.button(f"{verb}##pin")):
        requests.toggle_pin = names[controls.pin_choice]
    show_message(state, "pins")
    if not posing.pins:
        return
    pose = forward_kinematics(skeleton, state.shown_posture())
    for index, held in enumerate(posing.pins):
        distance, angle = held.drift(pose)
        imgui.push_id(f"pin{index}")
        imgui.text(f"{held.bone}: {distance:.2g} units, {angle:.2g} deg from its pin")
        imgui.same_line()
        if requests.widget(f"remove_pin_{index}", imgui.small_button("Remove")):
            requests.remove_pin = index
        imgui.pop_id()
