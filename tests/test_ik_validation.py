"""Every bad argument of solve_ik is a ValueError naming it."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from kinematics import IKOptions, solve_ik
from kinematics.chain import Chain
from kinematics.ik_options import LIMIT_MODES

# --- validation ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "options, message",
    [
        ({"step": 0}, "step"),
        ({"step": -0.1}, "step"),
        ({"step": float("nan")}, "step"),
        ({"step": "0.1"}, "step"),
        ({"epsilon": 0.0}, "epsilon"),
        ({"epsilon": -1e-3}, "epsilon"),
        ({"epsilon": float("inf")}, "epsilon"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_iterations": 1.5}, "max_iterations"),
        ({"max_iterations": True}, "max_iterations"),
        ({"damping": 0.0}, "damping"),
        ({"restarts": -1}, "restarts"),
        ({"restarts": 2.0}, "restarts"),
        ({"restarts": True}, "restarts"),
        ({"solver": "newton"}, "solver"),
        ({"limits": "both"}, "limits"),
        ({"on_failure": "retry"}, "on_failure"),
    ],
)
def test_bad_parameters_raise_value_error(synthetic, options, message):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    with pytest.raises(ValueError, match=message):
        solve_ik(skeleton, posture, [(chain, [1.0, 2.0, 0.0])], **options)


@pytest.mark.parametrize(
    "target", [[np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0], [1.0, 2.0], [[1.0, 2.0, 3.0]], "abc"]
)
def test_bad_targets_raise_value_error(synthetic, target):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    with pytest.raises(ValueError, match="target"):
        solve_ik(skeleton, posture, [(chain, target)])


def test_bad_target_lists_raise_value_error(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    with pytest.raises(ValueError, match="at least one"):
        solve_ik(skeleton, posture, [])
    with pytest.raises(ValueError, match="pair"):
        solve_ik(skeleton, posture, [("spine:hand", [0, 0, 0])])
    broken = posture.copy()
    broken.angles[1, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        solve_ik(skeleton, broken, [(chain, [0, 0, 0])])


def test_chain_of_another_skeleton_raises_value_error(synthetic, sample):
    skeleton, posture = synthetic
    other = Chain(sample[0], "lowerback", "rfingers")
    with pytest.raises(ValueError, match="another skeleton"):
        solve_ik(skeleton, posture, [(other, [0, 0, 0])])


# --- the options, defined once ---------------------------------------------------------------


def test_solve_ik_defaults_are_the_options_defaults():
    signature = inspect.signature(solve_ik)
    defaults = {name: signature.parameters[name].default for name in IKOptions().arguments()}
    assert defaults == IKOptions().arguments()
    assert IKOptions() == IKOptions(**defaults)


def test_options_check_their_values_and_take_booleans_for_limits():
    assert IKOptions(limits=True).limits == "on" and IKOptions(limits=False).limits == "off"
    assert IKOptions(step=1).step == 1.0 and isinstance(IKOptions(step=1).step, float)
    with pytest.raises(ValueError, match="max_iterations must be an integer <= 1000000"):
        IKOptions(max_iterations=2**62)
    with pytest.raises(ValueError, match="solver must be one of pinv, dls"):
        IKOptions(solver="newton")
    with pytest.raises(dataclasses.FrozenInstanceError):
        IKOptions().step = 0.5


def test_huge_max_iterations_is_refused_before_allocating(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    with pytest.raises(ValueError, match="max_iterations"):
        solve_ik(skeleton, posture, [(chain, [1.0, 2.0, 0.0])], max_iterations=2**62)


def test_both_programs_offer_the_same_solver_options():
    from kinematics.cli import build_parser as cli_parser
    from viewer.app import build_parser as viewer_parser

    ik = cli_parser()._subparsers._group_actions[0].choices["ik"]

    def solver_actions(parser):
        names = set(IKOptions().arguments())
        return {
            action.dest: (action.default, action.choices, action.help)
            for action in parser._actions
            if action.dest in names
        }

    assert solver_actions(ik) == solver_actions(viewer_parser())
    assert set(solver_actions(ik)) == set(IKOptions().arguments())
    assert solver_actions(ik)["limits"][1] == tuple(LIMIT_MODES)


def test_viewer_takes_damping_and_limits(assets):
    from viewer.app import add_chains, build_parser, initial_state

    args = build_parser().parse_args(["--damping", "0.5", "--limits", "clamp", "--solver", "dls"])
    state = initial_state([assets / "skeleton.asf", assets / "rest.amc"])
    add_chains(state, args)
    assert state.ik.options == IKOptions(solver="dls", damping=0.5, limits="clamp")
    bad = build_parser().parse_args(["--step", "0"])
    with pytest.raises(ValueError, match="^--step must be finite and > 0"):
        add_chains(state, bad)
