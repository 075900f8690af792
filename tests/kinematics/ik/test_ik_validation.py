"""Every bad argument of solve_ik is a ValueError naming it."""

from __future__ import annotations

import dataclasses
import inspect
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import SYNTHETIC_ASF
from ik_helpers import effector_end

from kinematics import (
    IKOptions,
    Motion,
    forward_kinematics,
    solve_frames,
    solve_ik,
    write_amc,
)
from kinematics.cli.ik import summary_json
from kinematics.cli.main import main
from kinematics.core.fk import forward_kinematics_arrays
from kinematics.core.validation import check_posture, skeleton_size
from kinematics.ik.chain import Chain
from kinematics.ik.checks import TARGET_RANGE
from kinematics.ik.jacobian import chain_jacobian
from kinematics.ik.options import LIMIT_MODES, MAX_ITERATIONS
from kinematics.ik.solve import IKResult

README = Path(__file__).resolve().parents[3] / "README.md"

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


# --- posture arrays, checked against the skeleton before any compiled kernel -----------------


@pytest.mark.parametrize("name", ["angles", "translation", "stretch"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_posture_values_are_refused(synthetic, name, value):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    broken = posture.copy()
    getattr(broken, name)[skeleton.bone_index("forearm")] = value
    with pytest.raises(ValueError, match=f"posture.{name} holds non-finite values"):
        solve_ik(skeleton, broken, [(chain, [1.0, 2.0, 0.0])])


def _resized(array, rows):
    """``array`` with ``rows`` rows along its bone axis (cut, or padded with zeros)."""
    if rows <= len(array):
        return array[:rows].copy()
    return np.concatenate([array, np.zeros((rows - len(array), *array.shape[1:]))])


@pytest.mark.parametrize("name", ["angles", "translation", "stretch"])
@pytest.mark.parametrize("rows", [0, 8, 10, 100])
def test_posture_arrays_of_the_wrong_shape_are_refused_everywhere(synthetic, name, rows):
    # The compiled kernels index these arrays by bone without bounds checks.
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    broken = posture.copy()
    setattr(broken, name, _resized(getattr(posture, name), rows))
    message = rf"posture\.{name} must have shape \(9,?.*\) for this skeleton of 9 bones; got"
    with pytest.raises(ValueError, match=message):
        solve_ik(skeleton, broken, [(chain, [1.0, 2.0, 0.0])])
    with pytest.raises(ValueError, match=message):
        forward_kinematics(skeleton, broken)
    with pytest.raises(ValueError, match=message):
        chain_jacobian(skeleton, broken, chain)
    motion = Motion.from_postures([posture, posture])
    setattr(motion, name, np.stack([_resized(getattr(posture, name), rows)] * 2))
    with pytest.raises(ValueError, match=rf"motion\.{name} must have shape \(2, 9"):
        forward_kinematics(skeleton, motion)
    with pytest.raises(ValueError, match=rf"motion\.{name} must have shape \(2, 9"):
        solve_frames(skeleton, motion, [(chain, [1.0, 2.0, 0.0])])


def test_motion_arrays_must_agree_on_the_frame_count(synthetic):
    skeleton, posture = synthetic
    motion = Motion.from_postures([posture] * 3)
    motion.stretch = motion.stretch[:2]
    with pytest.raises(ValueError, match=r"motion\.stretch must have shape \(3, 9\)"):
        forward_kinematics(skeleton, motion)
    pose = motion.posture(0)
    with pytest.raises(ValueError, match=r"^stretch must have shape \(2, 9\)"):
        forward_kinematics_arrays(
            skeleton, np.zeros((2, 9, 3)), np.zeros((2, 9, 3)), np.zeros((1, 9))
        )
    with pytest.raises(ValueError, match=r"^translation must have shape \(4, 2, 9, 3\)"):
        forward_kinematics_arrays(
            skeleton, np.zeros((4, 2, 9, 3)), pose.translation, np.zeros((4, 2, 9))
        )


@pytest.mark.parametrize("name", ["angles", "translation", "stretch"])
@pytest.mark.parametrize("dtype", [complex, object, str, bool])
def test_posture_arrays_of_other_types_are_refused(synthetic, name, dtype):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    broken = posture.copy()
    setattr(broken, name, getattr(posture, name).astype(dtype))
    message = rf"posture\.{name} must hold real numbers \(float or int\); got dtype"
    with pytest.raises(ValueError, match=message):
        solve_ik(skeleton, broken, [(chain, [1.0, 2.0, 0.0])])
    with pytest.raises(ValueError, match=message):
        forward_kinematics(skeleton, broken)


def test_posture_unit_must_be_a_boolean(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    broken = posture.copy()
    broken.degrees = "yes"
    with pytest.raises(ValueError, match="posture.degrees must be True or False"):
        solve_ik(skeleton, broken, [(chain, [1.0, 2.0, 0.0])])


@pytest.mark.parametrize("dtype", [np.int64, np.int32, np.uint8, np.float32, np.float16])
def test_other_real_types_are_solved_as_float64(synthetic, dtype):
    # Written back into an int array the solved angles were truncated, and the result
    # said converged although its effector was off target.
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    start = posture.copy()
    start.angles = start.angles.astype(dtype)
    start.translation = start.translation.astype(dtype)
    start.stretch = start.stretch.astype(dtype)
    target = effector_end(skeleton, start, chain) + [0.3, -0.2, 0.1]
    result = solve_ik(skeleton, start, [(chain, target)])
    assert result.converged
    assert result.posture.angles.dtype == np.float64
    assert result.posture.translation.dtype == result.posture.stretch.dtype == np.float64
    assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < 1e-3
    assert start.angles.dtype == dtype  # the input is not modified
    reverted = solve_ik(skeleton, start, [(chain, [30.0, 0.0, 0.0])], max_iterations=5)
    assert reverted.posture.angles.dtype == np.float64
    np.testing.assert_array_equal(reverted.posture.angles, start.angles)


# --- targets within a documented range -------------------------------------------------------


@pytest.mark.parametrize("distance", [1e154, 1e200, 1e308])
def test_targets_beyond_the_range_are_refused(synthetic, distance):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    message = r"target 1 for chain spine:hand is .* from the root, farther than 1e\+06 times"
    pinned = effector_end(skeleton, posture, chain)
    with pytest.raises(ValueError, match=message):
        solve_ik(skeleton, posture, [(chain, pinned), (chain, [distance, 0.0, -distance])])


def test_targets_within_the_range_give_finite_errors(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    size = skeleton_size(skeleton, check_posture(skeleton, posture))
    assert size == pytest.approx(skeleton.length.sum())  # no stretch; the root at the origin
    edge = posture.translation[0] + [0.0, 0.0, 0.999 * TARGET_RANGE * size]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow on the way
        result = solve_ik(skeleton, posture, [(chain, edge)], max_iterations=20)
    assert not result.converged and np.isfinite(result.errors).all()
    with pytest.raises(ValueError, match="farther than"):
        solve_ik(skeleton, posture, [(chain, 1.01 * edge)])


# --- the JSON the ik command prints ----------------------------------------------------------


def _strict_json(text: str):
    """``json.loads`` that refuses NaN and Infinity, as strict parsers do."""

    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def test_ik_prints_strict_json_and_refuses_far_targets(tmp_path, capsys, synthetic):
    skeleton, posture = synthetic
    asf, amc, out = tmp_path / "s.asf", tmp_path / "s.amc", tmp_path / "out.amc"
    asf.write_text(SYNTHETIC_ASF)
    write_amc(amc, posture, skeleton)
    argv = ["ik", str(asf), str(amc), "--chain", "spine:hand", "-o", str(out)]
    assert main(argv + ["--target", "30", "0", "0", "--max-iterations", "5"]) == 1
    summary = _strict_json(capsys.readouterr().out)
    assert summary["error"] > 0 and not summary["converged"]
    assert main(argv + ["--target", "1e200", "0", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "farther than 1e+06 times" in captured.err
    assert "Traceback" not in captured.err


def test_non_finite_numbers_are_printed_as_null(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    result = IKResult(
        posture,
        False,
        3,
        0,
        float("inf"),
        np.array([1.0, np.inf]),
        float("nan"),
        np.array([[np.inf, 0.0, 1.0]]),
        np.eye(3)[None],
        np.array([np.inf]),
        np.array([np.nan]),
        np.array([0]),
        np.array([np.inf]),
    )
    summary = _strict_json(summary_json(result, [chain], [[1.0, 2.0, 3.0]]))
    assert summary["error"] is None and summary["seconds"] is None
    assert summary["effectors"][0]["position"] == [None, 0.0, 1.0]
    assert summary["effectors"][0]["distance"] is None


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


def test_readme_states_the_bounds():
    text = " ".join(README.read_text().split())
    assert f"`max_iterations` above {MAX_ITERATIONS:,}" in text
    assert TARGET_RANGE == 1e6 and "farther than 1e6 times the skeleton's size" in text


def test_both_programs_offer_the_same_solver_options():
    from kinematics.cli.main import build_parser as cli_parser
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
