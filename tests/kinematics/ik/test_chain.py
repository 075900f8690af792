"""Kinematic chains: bones, dofs and limits on the path from a base to an effector."""

from __future__ import annotations

import pytest

from kinematics.ik.chain import Chain

# --- chains -------------------------------------------------------------------------------


def test_chain_lists_bones_and_dofs(synthetic):
    skeleton, _ = synthetic
    chain = Chain(skeleton, "spine", "hand")
    assert [skeleton.bone_names[b] for b in chain.bones] == [
        "spine",
        "arm",
        "joint",
        "forearm",
        "stub",
        "hand",
    ]
    assert chain.dof_names == [
        "spine.rx",
        "spine.ry",
        "spine.rz",
        "arm.rz",
        "arm.rx",
        "joint.ry",
        "forearm.rz",
        "hand.rx",
        "hand.ry",
    ]
    assert Chain.parse(skeleton, "spine:hand").dof_names == chain.dof_names


@pytest.mark.parametrize(
    "base, effector, message",
    [
        ("nope", "hand", "unknown base"),
        ("spine", "nope", "unknown effector"),
        ("leg", "hand", "not an ancestor"),
    ],
)
def test_chain_rejects_bad_names(synthetic, base, effector, message):
    with pytest.raises(ValueError, match=message):
        Chain(synthetic[0], base, effector)


def test_chain_parse_needs_colon(synthetic):
    with pytest.raises(ValueError, match="BASE:EFFECTOR"):
        Chain.parse(synthetic[0], "spine-hand")
