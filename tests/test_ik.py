"""Inverse kinematics: Jacobian, solvers, limits, failure policy, several targets."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinematics import Posture, forward_kinematics, read_amc, read_asf
from kinematics.chain import Chain
from kinematics.ik import restart_angles, roberts_spacing, solve_ik
from kinematics.jacobian import chain_jacobian

SOLVERS = ("pinv", "dls", "transpose", "ccd", "sdls")

# Bones with 3, 2 (listed rz rx) and 1 dofs, non-identity and non-XYZ axis frames,
# a zero-length bone and a bone with no dof, plus a leg for a second chain.
SYNTHETIC_ASF = """\
:version 1.10
:name synthetic
:units
  mass 1.0
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name spine
    direction 0 1 0
    length 2
    axis 10 -20 30 XYZ
    dof rx ry rz
    limits (-60 60)
           (-60 60)
           (-60 60)
  end
  begin
    id 2
    name arm
    direction 1 0 0
    length 1.5
    axis 0 25 0 ZYX
    dof rz rx
    limits (-90 90)
           (-45 120)
  end
  begin
    id 3
    name joint
    direction 1 0 0
    length 0
    axis 0 0 0 XYZ
    dof ry
    limits (-180 180)
  end
  begin
    id 4
    name forearm
    direction 1 0 0
    length 1.2
    axis 0 0 -15 XYZ
    dof rz
    limits (-10 150)
  end
  begin
    id 5
    name stub
    direction 0 0 1
    length 0.3
    axis 5 5 5 XYZ
  end
  begin
    id 6
    name hand
    direction 1 0 0
    length 0.5
    axis 30 0 0 XYZ
    dof rx ry
    limits (-80 80)
           (-30 30)
  end
  begin
    id 7
    name leg
    direction 0 -1 0
    length 2
    axis 0 0 10 XYZ
    dof rx rz
    limits (-120 30)
           (-40 40)
  end
  begin
    id 8
    name shin
    direction 0 -1 0
    length 2
    axis 0 0 10 XYZ
    dof rx
    limits (0 150)
  end
:hierarchy
  begin
    root spine leg
    spine arm
    arm joint
    joint forearm
    forearm stub
    stub hand
    leg shin
  end
"""

SYNTHETIC_CHAINS = [
    ("spine", "hand"),
    ("arm", "forearm"),
    ("joint", "stub"),
    ("root", "hand"),
    ("leg", "shin"),
    ("hand", "hand"),
]
SAMPLE_CHAINS = [
    ("lowerback", "rfingers"),
    ("lclavicle", "lhand"),
    ("rfemur", "rfoot"),
    ("lhumerus", "lwrist"),
]


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    path = tmp_path_factory.mktemp("asf") / "synthetic.asf"
    path.write_text(SYNTHETIC_ASF)
    skeleton = read_asf(path)
    posture = Posture.rest(skeleton)
    posture.angles[skeleton.dof_mask] = 10.0
    posture.angles[skeleton.bone_index("shin"), 0] = 20.0
    return skeleton, posture


@pytest.fixture(scope="module")
def sample(mocap):
    """The course framework's skeleton and its IK posture (skips without the sample data)."""
    skeleton = read_asf(mocap / "skeleton.asf")
    return skeleton, read_amc(mocap / "ik_pose.amc", skeleton).posture(0)


def effector_end(skeleton, posture, chain) -> np.ndarray:
    return forward_kinematics(skeleton, posture).end[chain.effector_index]


def random_posture(skeleton, posture, chain, rng, spread=30.0) -> Posture:
    """The posture with the chain's dofs turned by up to ``spread`` degrees, within limits."""
    moved = posture.copy()
    lower = np.degrees(skeleton.limits[chain.dof_bone, chain.dof_axis, 0])
    upper = np.degrees(skeleton.limits[chain.dof_bone, chain.dof_axis, 1])
    values = moved.angles[chain.dof_bone, chain.dof_axis] + rng.uniform(
        -spread, spread, chain.num_dofs
    )
    moved.angles[chain.dof_bone, chain.dof_axis] = np.clip(values, lower, upper)
    return moved


def finite_difference_jacobian(skeleton, posture, chain, h=1e-6) -> np.ndarray:
    columns = []
    for bone, axis in zip(chain.dof_bone, chain.dof_axis, strict=True):
        plus, minus = posture.copy(), posture.copy()
        plus.angles[bone, axis] += np.degrees(h)
        minus.angles[bone, axis] -= np.degrees(h)
        columns.append(
            (effector_end(skeleton, plus, chain) - effector_end(skeleton, minus, chain)) / (2 * h)
        )
    return np.array(columns).T.reshape(3, -1)


def assert_within_limits(skeleton, posture, chain) -> None:
    angles = posture.radians()[chain.dof_bone, chain.dof_axis]
    limits = skeleton.limits[chain.dof_bone, chain.dof_axis]
    assert np.all(angles >= limits[:, 0] - 1e-12) and np.all(angles <= limits[:, 1] + 1e-12)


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


# --- Jacobian -----------------------------------------------------------------------------


@pytest.mark.parametrize("base, effector", SYNTHETIC_CHAINS)
def test_jacobian_matches_finite_differences_synthetic(synthetic, base, effector):
    skeleton, posture = synthetic
    chain = Chain(skeleton, base, effector)
    rng = np.random.default_rng(7)
    for _ in range(5):
        moved = posture.copy()
        moved.angles = moved.angles + rng.uniform(-90, 90, moved.angles.shape) * skeleton.dof_mask
        exact = chain_jacobian(skeleton, moved, chain)
        assert exact.shape == (3, chain.num_dofs)
        np.testing.assert_allclose(
            exact, finite_difference_jacobian(skeleton, moved, chain), atol=1e-7
        )


@pytest.mark.parametrize("base, effector", SAMPLE_CHAINS + [("root", "lfoot")])
def test_jacobian_matches_finite_differences_sample(sample, base, effector):
    skeleton, posture = sample
    chain = Chain(skeleton, base, effector)
    rng = np.random.default_rng(11)
    for _ in range(5):
        moved = posture.copy()
        moved.angles = moved.angles + rng.uniform(-60, 60, moved.angles.shape) * skeleton.dof_mask
        np.testing.assert_allclose(
            chain_jacobian(skeleton, moved, chain),
            finite_difference_jacobian(skeleton, moved, chain),
            atol=1e-6,
        )


def test_jacobian_radians_posture_matches_degrees(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    in_radians = Posture(
        np.radians(posture.angles), posture.translation, posture.stretch, degrees=False
    )
    np.testing.assert_allclose(
        chain_jacobian(skeleton, in_radians, chain), chain_jacobian(skeleton, posture, chain)
    )


def test_jacobian_columns_of_no_dof_and_zero_length_bones(synthetic):
    skeleton, posture = synthetic
    assert chain_jacobian(skeleton, posture, Chain(skeleton, "stub", "stub")).shape == (3, 0)
    # The zero-length bone's dof turns what lies below it, so its column is not zero.
    column = chain_jacobian(skeleton, posture, Chain(skeleton, "joint", "forearm"))[:, 0]
    assert np.linalg.norm(column) > 0.1


# --- solvers --------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp", False])
def test_solvers_converge_on_reachable_targets(synthetic, solver, limits):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    rng = np.random.default_rng(3)
    for _ in range(5):
        target = effector_end(skeleton, random_posture(skeleton, posture, chain, rng, 20.0), chain)
        result = solve_ik(skeleton, posture, [(chain, target)], solver=solver, limits=limits)
        assert result.converged, (solver, limits, result.error)
        assert result.error < 1e-3
        assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < 1e-3
        np.testing.assert_allclose(
            result.effectors[0], effector_end(skeleton, result.posture, chain)
        )
        assert result.errors.shape == (result.iterations + 1,)
        assert result.errors[-1] == result.error


@pytest.mark.parametrize("solver", SOLVERS)
def test_solvers_converge_on_sample_chain(sample, solver):
    skeleton, posture = sample
    chain = Chain(skeleton, "lowerback", "rfingers")
    target = effector_end(skeleton, posture, chain) + np.array([1.0, -1.0, 1.0])
    result = solve_ik(skeleton, posture, [(chain, target)], solver=solver)
    assert result.converged and result.error < 1e-3


def test_already_on_target_takes_no_iteration(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    result = solve_ik(skeleton, posture, [(chain, effector_end(skeleton, posture, chain))])
    assert result.converged and result.iterations == 0 and result.error == 0.0
    np.testing.assert_array_equal(result.posture.angles, posture.angles)


def test_input_posture_is_not_modified(synthetic):
    skeleton, posture = synthetic
    before = posture.copy()
    chain = Chain(skeleton, "spine", "hand")
    for on_failure in ("revert", "keep"):
        for target in ([2.0, 2.0, 0.5], [50.0, 0.0, 0.0]):
            result = solve_ik(skeleton, posture, [(chain, target)], on_failure=on_failure)
            assert result.posture is not posture
            np.testing.assert_array_equal(posture.angles, before.angles)
            np.testing.assert_array_equal(posture.translation, before.translation)


def test_radians_posture_gives_the_same_solution(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    in_radians = Posture(
        np.radians(posture.angles), posture.translation.copy(), posture.stretch.copy(), False
    )
    target = [1.5, 2.5, 0.5]
    degrees = solve_ik(skeleton, posture, [(chain, target)])
    radians = solve_ik(skeleton, in_radians, [(chain, target)])
    assert degrees.iterations == radians.iterations
    np.testing.assert_allclose(
        np.radians(degrees.posture.angles), radians.posture.angles, atol=1e-12
    )


def test_only_chain_dofs_move(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "arm", "hand")
    result = solve_ik(skeleton, posture, [(chain, [1.0, 2.5, 1.0])], on_failure="keep")
    moved = np.argwhere(result.posture.angles != posture.angles)
    allowed = set(zip(chain.dof_bone.tolist(), chain.dof_axis.tolist(), strict=True))
    assert moved.size and all((b, a) in allowed for b, a in moved.tolist())


def test_sdls_bounds_each_step_by_gamma_max(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    far = [0.0, -30.0, 0.0]
    result = solve_ik(
        skeleton,
        posture,
        [(chain, far)],
        solver="sdls",
        step=1.0,
        max_iterations=1,
        limits=False,
        on_failure="keep",
    )
    change = np.radians(result.posture.angles - posture.angles)
    assert 0.0 < np.abs(change).max() <= np.pi / 4 + 1e-12


# --- joint limits ---------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp"])
def test_limits_never_violated(synthetic, solver, limits):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    rng = np.random.default_rng(5)
    for _ in range(8):
        target = rng.uniform(-5, 5, 3)
        result = solve_ik(
            skeleton, posture, [(chain, target)], solver=solver, limits=limits, on_failure="keep"
        )
        assert_within_limits(skeleton, result.posture, chain)


def test_start_outside_limits_is_clamped(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "arm", "forearm")
    outside = posture.copy()
    outside.angles[skeleton.bone_index("forearm"), 2] = 170.0  # limit 150
    result = solve_ik(skeleton, outside, [(chain, [0.5, 2.5, 0.5])], on_failure="keep")
    assert_within_limits(skeleton, result.posture, chain)


def test_limits_off_may_leave_the_range(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "forearm", "forearm")
    # Only the forearm turns; a target behind it needs rz far beyond its 150 degree limit.
    start = forward_kinematics(skeleton, posture).start[skeleton.bone_index("forearm")]
    end = effector_end(skeleton, posture, chain)
    behind = start - (end - start)
    free = solve_ik(
        skeleton, posture, [(chain, behind)], limits=False, solver="ccd", on_failure="keep"
    )
    bounded = solve_ik(skeleton, posture, [(chain, behind)], solver="ccd", on_failure="keep")
    assert_within_limits(skeleton, bounded.posture, chain)
    assert free.error < bounded.error


# --- failure policy --------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
def test_revert_returns_the_input_posture(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    far = [30.0, 10.0, -5.0]
    result = solve_ik(skeleton, posture, [(chain, far)], solver=solver, max_iterations=200)
    assert not result.converged and result.iterations == 200
    np.testing.assert_array_equal(result.posture.angles, posture.angles)
    np.testing.assert_allclose(result.effectors[0], effector_end(skeleton, posture, chain))
    assert result.errors.min() <= result.error < result.errors[0]


@pytest.mark.parametrize("solver", SOLVERS)
def test_keep_returns_the_closest_pose_deterministically(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    far = [30.0, 10.0, -5.0]
    first = solve_ik(
        skeleton, posture, [(chain, far)], solver=solver, on_failure="keep", max_iterations=300
    )
    second = solve_ik(
        skeleton, posture, [(chain, far)], solver=solver, on_failure="keep", max_iterations=300
    )
    assert not first.converged
    np.testing.assert_array_equal(first.posture.angles, second.posture.angles)
    reached = np.linalg.norm(effector_end(skeleton, first.posture, chain) - far)
    assert reached == pytest.approx(first.error) and first.error <= first.errors.min() + 1e-6
    # Fed back (as the viewer does every frame), the error never grows and the posture settles.
    previous = first
    for _ in range(4):
        again = solve_ik(
            skeleton,
            previous.posture,
            [(chain, far)],
            solver=solver,
            on_failure="keep",
            max_iterations=300,
        )
        assert again.error <= previous.error + 1e-12
        if np.allclose(again.posture.angles, previous.posture.angles, atol=1e-3):
            break
        previous = again
    else:
        pytest.fail(f"{solver}: the kept posture still moves after four calls")


# --- restarts ---------------------------------------------------------------------------------


def test_restart_angles_lie_within_the_limits_and_halfway_to_the_centre():
    start = np.array([0.2, -1.0, 3.0, 0.0])
    lower = np.array([-1.0, -1.0, -np.inf, 0.0])
    upper = np.array([1.0, 0.0, np.inf, 0.0])
    theta = np.empty(4)
    restart_angles(start, lower, upper, roberts_spacing(4), 1, theta)
    np.testing.assert_allclose(theta, [0.1, -0.75, 3.0, 0.0])  # unlimited: start +- pi
    seen = []
    for attempt in range(2, 40):
        restart_angles(start, lower, upper, roberts_spacing(4), attempt, theta)
        assert np.all(theta >= np.maximum(lower, start - np.pi))
        assert np.all(theta <= np.minimum(upper, start + np.pi))
        seen.append(theta.copy())
    # The points spread: every limited range is visited on both sides of its centre.
    seen = np.array(seen)
    assert np.all(seen[:, :3].min(axis=0) < [0.1, -0.75, 3.0])
    assert np.all(seen[:, :3].max(axis=0) > [0.1, -0.75, 3.0])


def test_roberts_spacing_solves_its_equation():
    for count in (1, 2, 5, 19):
        spacing = roberts_spacing(count)
        phi = 1.0 / spacing[0]
        assert phi ** (count + 1) == pytest.approx(phi + 1.0)
        np.testing.assert_allclose(spacing, phi ** -np.arange(1.0, count + 1))
    assert roberts_spacing(1)[0] == pytest.approx(2.0 / (1.0 + 5.0**0.5))  # the golden ratio
    assert roberts_spacing(0).shape == (0,)


@pytest.mark.parametrize("solver", SOLVERS)
def test_unreachable_target_uses_every_restart_within_the_budget(synthetic, solver):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    for restarts in (0, 1, 4):
        result = solve_ik(
            skeleton,
            posture,
            [(chain, [30.0, 10.0, -5.0])],
            solver=solver,
            max_iterations=200,
            restarts=restarts,
        )
        assert not result.converged and result.restarts == restarts
        assert result.iterations == 200 and result.errors.shape == (201,)
        np.testing.assert_array_equal(result.posture.angles, posture.angles)  # reverted


def test_restarts_do_not_touch_a_converging_descent(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    target = effector_end(
        skeleton, random_posture(skeleton, posture, chain, np.random.default_rng(7)), chain
    )
    plain = solve_ik(skeleton, posture, [(chain, target)], restarts=0)
    restarting = solve_ik(skeleton, posture, [(chain, target)])
    assert plain.converged and restarting.converged and restarting.restarts == 0
    np.testing.assert_array_equal(plain.errors, restarting.errors)
    np.testing.assert_array_equal(plain.posture.angles, restarting.posture.angles)


# --- degenerate cases ------------------------------------------------------------------------


def straight_posture(skeleton) -> Posture:
    """All dofs zero: the synthetic arm lies along one line."""
    return Posture.rest(skeleton)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", [True, "clamp", False])
def test_singular_cases_never_give_nan(synthetic, solver, limits):
    skeleton, _ = synthetic
    posture = straight_posture(skeleton)
    pose = forward_kinematics(skeleton, posture)
    arm = Chain(skeleton, "arm", "forearm")
    start, end = pose.start[skeleton.bone_index("arm")], pose.end[arm.effector_index]
    line = (end - start) / np.linalg.norm(end - start)
    cases = [
        (arm, end + 3.0 * line),  # fully stretched, target beyond reach on the line
        (arm, start + 0.5 * line),  # target on the chain's line, inside
        (arm, start),  # target at the base
        (Chain(skeleton, "joint", "joint"), end + 1.0),  # zero-length bone
        (Chain(skeleton, "stub", "stub"), [0.0, 5.0, 0.0]),  # no dof at all
    ]
    for chain, target in cases:
        for on_failure in ("revert", "keep"):
            result = solve_ik(
                skeleton,
                posture,
                [(chain, target)],
                solver=solver,
                limits=limits,
                on_failure=on_failure,
                max_iterations=100,
            )
            assert np.isfinite(result.posture.angles).all()
            assert np.isfinite(result.errors).all() and np.isfinite(result.effectors).all()


def test_no_dof_chain_on_target_converges(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "stub", "stub")
    result = solve_ik(skeleton, posture, [(chain, effector_end(skeleton, posture, chain))])
    assert result.converged and result.iterations == 0


@settings(max_examples=40, deadline=None)
@given(
    angles=st.lists(st.floats(-180, 180), min_size=15, max_size=15),
    target=st.tuples(*[st.floats(-20, 20)] * 3),
    solver=st.sampled_from(SOLVERS),
    limits=st.sampled_from([True, "clamp", False]),
)
def test_property_finite_and_within_limits(synthetic, angles, target, solver, limits):
    skeleton, posture = synthetic
    start = posture.copy()
    start.angles[skeleton.dof_mask] = angles
    chain = Chain(skeleton, "root", "hand")
    result = solve_ik(
        skeleton,
        start,
        [(chain, target)],
        solver=solver,
        limits=limits,
        on_failure="keep",
        max_iterations=50,
    )
    assert np.isfinite(result.posture.angles).all() and np.isfinite(result.error)
    assert result.error <= result.errors[0]
    if limits:
        assert_within_limits(skeleton, result.posture, chain)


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
        ({"limits": "on"}, "limits"),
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


# --- several targets -------------------------------------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
def test_hand_moves_while_both_feet_stay_pinned(sample, solver):
    skeleton, posture = sample
    hand = Chain(skeleton, "lowerback", "rfingers")
    feet = [Chain(skeleton, "rfemur", "rfoot"), Chain(skeleton, "lfemur", "lfoot")]
    pinned = [effector_end(skeleton, posture, foot) for foot in feet]
    target = effector_end(skeleton, posture, hand) + np.array([1.0, -1.5, 1.0])
    pairs = [(hand, target)] + list(zip(feet, pinned, strict=True))
    result = solve_ik(skeleton, posture, pairs, solver=solver)
    assert result.converged
    assert np.linalg.norm(effector_end(skeleton, result.posture, hand) - target) < 1e-3
    for foot, point in zip(feet, pinned, strict=True):
        assert np.linalg.norm(effector_end(skeleton, result.posture, foot) - point) < 1e-3


@pytest.mark.parametrize(
    "solver, epsilon", [("pinv", 1e-3), ("dls", 1e-3), ("transpose", 1e-3), ("ccd", 2e-2)]
)
def test_chains_sharing_bones(synthetic, solver, epsilon):
    skeleton, posture = synthetic
    # root:hand and leg:shin share the root; spine:forearm shares spine..forearm with root:hand.
    hand, leg, elbow = (
        Chain(skeleton, "root", "hand"),
        Chain(skeleton, "leg", "shin"),
        Chain(skeleton, "spine", "forearm"),
    )
    rng = np.random.default_rng(9)
    goal = posture.copy()
    for chain in (hand, leg):
        goal = random_posture(skeleton, goal, chain, rng, 15.0)
    pairs = [(chain, effector_end(skeleton, goal, chain)) for chain in (hand, leg, elbow)]
    # Coupled targets are slow for the first-order methods (CCD most of all): allow more iterations.
    result = solve_ik(
        skeleton, posture, pairs, solver=solver, epsilon=epsilon, max_iterations=10000, damping=0.3
    )
    assert result.converged, result.error
    assert result.effectors.shape == (3, 3)
    for chain, target in pairs:
        assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < epsilon


def test_shared_bones_move_other_effectors_exactly(sample):
    skeleton, posture = sample
    # thorax:lhand hangs below lowerback:rfingers's bones; the stacked Jacobian sees that.
    right, left = Chain(skeleton, "lowerback", "rfingers"), Chain(skeleton, "thorax", "lhand")
    left_point = effector_end(skeleton, posture, left)
    target = effector_end(skeleton, posture, right) + np.array([-1.0, 1.0, 1.5])
    result = solve_ik(skeleton, posture, [(right, target), (left, left_point)], solver="dls")
    assert result.converged
    assert np.linalg.norm(effector_end(skeleton, result.posture, left) - left_point) < 1e-3


# --- the correctness targets ---------------------------------------------------------


def correctness_targets(skeleton, posture, per_chain=25, seed=2024):
    rng = np.random.default_rng(seed)
    for base, effector in SAMPLE_CHAINS:
        chain = Chain(skeleton, base, effector)
        for _ in range(per_chain):
            yield (
                chain,
                effector_end(skeleton, random_posture(skeleton, posture, chain, rng), chain),
            )


@pytest.mark.parametrize("solver", ["dls", "pinv"])
def test_correctness_targets_reached_with_clamp_and_resolve(sample, solver):
    skeleton, posture = sample
    failed = []
    for chain, target in correctness_targets(skeleton, posture):
        result = solve_ik(skeleton, posture, [(chain, target)], solver=solver)
        if result.converged:
            assert_within_limits(skeleton, result.posture, chain)
            assert np.linalg.norm(effector_end(skeleton, result.posture, chain) - target) < 1e-3
        else:
            failed.append((str(chain), round(result.error, 3)))
    assert failed == []


def test_without_restarts_pinv_settles_in_a_constrained_local_minimum(sample):
    """The seed's single descent: target 83 (lhumerus:lwrist) drives lhumerus ry and rz
    onto their +90 degree limits, where the gradient points out of the range."""
    skeleton, posture = sample
    failed = []
    for number, (chain, target) in enumerate(correctness_targets(skeleton, posture)):
        result = solve_ik(skeleton, posture, [(chain, target)], restarts=0, on_failure="keep")
        if not result.converged:
            failed.append(number)
            lhumerus = skeleton.bone_index("lhumerus")
            np.testing.assert_allclose(result.posture.angles[lhumerus, 1:], [90.0, 90.0])
    assert failed == [83]
    with_restarts = solve_ik(skeleton, posture, [list(correctness_targets(skeleton, posture))[83]])
    assert with_restarts.converged and with_restarts.restarts >= 1


def test_plain_clamp_sticks_on_some_correctness_targets(sample):
    skeleton, posture = sample
    stuck = {
        (solver, restarts): sum(
            not solve_ik(
                skeleton,
                posture,
                [(chain, target)],
                solver=solver,
                limits="clamp",
                restarts=restarts,
            ).converged
            for chain, target in correctness_targets(skeleton, posture)
        )
        for solver in ("pinv", "dls")
        for restarts in (0, 4)
    }
    print(f"plain clamp: targets stuck out of 100, by (solver, restarts): {stuck}")
    # The seed's method (plain clamp, one descent) sticks on some; restarts free them.
    assert stuck[("pinv", 0)] == 4 and stuck[("dls", 0)] == 4
    assert stuck[("pinv", 4)] == 0 and stuck[("dls", 4)] == 0
