"""Property-based fuzzing of the IK solvers on random chains, postures, targets and options.

For every solver, on the synthetic skeleton and the course framework's
sample skeleton: random chains (one to three, any bone below any ancestor),
random start postures (any angle, inside or outside the limits, degrees or
radians, float or integer arrays), random targets (reachable ones, the
effector's own point, and far ones) and random options within their ranges
(step, epsilon, a small ``max_iterations``, every limit mode, restarts,
``on_failure``). Every solve returns finite angles and errors; the reported
effectors are those of the returned posture; a converged or kept result lies
within its limits exactly, in the posture's own unit, unless limits are off;
the input is never modified; a reverted solve returns the input exactly.
Examples are derandomized, so a failure replays; the default run takes a few
seconds.

Longer run: ``make fuzz``, or set ``KINEMATICS_FUZZ_EXAMPLES`` (examples per
skeleton and solver; default 40).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from ik_helpers import assert_within_limits_exactly, limits_as_written

from kinematics import Posture, forward_kinematics, solve_ik
from kinematics.ik.chain import Chain
from kinematics.ik.options import FAILURE_POLICIES, LIMIT_MODES, SOLVER_NAMES

EXAMPLES = int(os.environ.get("KINEMATICS_FUZZ_EXAMPLES", "40"))

PROPERTY = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

ANGLE = st.floats(-400.0, 400.0, allow_nan=False)
DTYPES = (np.float64, np.float32, np.int64)


@st.composite
def chains(draw, skeleton) -> Chain:
    """Any bone as effector, any of its ancestors (or itself) as base."""
    effector = draw(st.integers(0, skeleton.num_bones - 1))
    path = skeleton.ancestors(effector)
    base = path[draw(st.integers(0, len(path) - 1))]
    return Chain(skeleton, skeleton.bone_names[base], skeleton.bone_names[effector])


@st.composite
def start_postures(draw, skeleton, posture) -> Posture:
    """``posture`` with every rotational dof at a random angle, in a random unit and type."""
    start = posture.copy()
    start.angles[skeleton.dof_mask] = draw(
        st.lists(ANGLE, min_size=skeleton.num_rotation_dofs, max_size=skeleton.num_rotation_dofs)
    )
    start.translation[0] += draw(st.tuples(*[st.floats(-5.0, 5.0)] * 3))
    if not draw(st.booleans()):
        start.angles, start.degrees = np.radians(start.angles), False
    dtype = draw(st.sampled_from(DTYPES))
    start.angles = start.angles.astype(dtype)
    start.translation = start.translation.astype(dtype)
    start.stretch = start.stretch.astype(dtype)
    return start


@st.composite
def targets(draw, skeleton, start, chain) -> np.ndarray:
    """A point for the chain's effector: reachable within limits, its own point, or anywhere."""
    kind = draw(st.sampled_from(["reachable", "on target", "far"]))
    if kind == "on target":
        return forward_kinematics(skeleton, start).end[chain.effector_index]
    if kind == "far":
        size = skeleton.length.sum()
        offset = draw(st.tuples(*[st.floats(-3.0 * size, 3.0 * size)] * 3))
        return start.translation[0] + np.array(offset)
    goal = start.copy()
    goal.angles = goal.angles.astype(np.float64)
    limits = limits_as_written(skeleton, goal, chain)
    low, high = np.maximum(limits[:, 0], -360.0), np.minimum(limits[:, 1], 360.0)
    if not goal.degrees:
        low, high = np.maximum(low, -2 * np.pi), np.minimum(high, 2 * np.pi)
    fractions = draw(st.lists(st.floats(0.0, 1.0), min_size=len(low), max_size=len(low)))
    goal.angles[chain.dof_bone, chain.dof_axis] = low + np.array(fractions) * (high - low)
    return forward_kinematics(skeleton, goal).end[chain.effector_index]


OPTIONS = st.fixed_dictionaries(
    {
        "step": st.floats(0.01, 1.5),
        "epsilon": st.floats(1e-5, 0.2),
        "max_iterations": st.integers(1, 40),
        "limits": st.sampled_from([*LIMIT_MODES, True, False]),
        "on_failure": st.sampled_from(tuple(FAILURE_POLICIES)),
        "damping": st.floats(0.01, 2.0),
        "restarts": st.integers(0, 3),
    }
)


@st.composite
def problems(draw, skeleton, posture):
    """(start posture, [(chain, target), ...], options) of one random solve."""
    start = draw(start_postures(skeleton, posture))
    picked = draw(st.lists(chains(skeleton), min_size=1, max_size=3))
    pairs = [(chain, draw(targets(skeleton, start, chain))) for chain in picked]
    return start, pairs, draw(OPTIONS)


def _arrays(posture: Posture) -> tuple:
    return tuple(a.copy() for a in (posture.angles, posture.translation, posture.stretch))


@pytest.mark.parametrize("solver", SOLVER_NAMES)
@pytest.mark.parametrize("model", ["synthetic", "sample"])
def test_every_solver_on_random_problems(request, model, solver):
    skeleton, posture = request.getfixturevalue(model)

    @PROPERTY
    @given(problem=problems(skeleton, posture))
    def check(problem):
        start, pairs, options = problem
        before = _arrays(start)
        result = solve_ik(skeleton, start, pairs, solver=solver, **options)
        kept = result.converged or options["on_failure"] == "keep"
        event("converged" if result.converged else "kept" if kept else "reverted")

        for given_array, copied in zip(_arrays(start), before, strict=True):
            assert given_array.dtype == copied.dtype  # the input is never modified
            np.testing.assert_array_equal(given_array, copied)
        assert result.posture.angles.dtype == np.float64
        assert result.posture.degrees == start.degrees
        assert np.isfinite(result.posture.angles).all()
        assert np.isfinite(result.errors).all() and np.isfinite(result.error)
        assert len(result.errors) == result.iterations + 1 <= options["max_iterations"] + 1
        assert result.converged == (result.errors[-1] < options["epsilon"])
        ends = forward_kinematics(skeleton, result.posture).end
        points = np.array([ends[chain.effector_index] for chain, _ in pairs])
        np.testing.assert_allclose(result.effectors, points, rtol=0, atol=1e-9)
        if kept:
            if options["limits"] not in ("off", False):
                for chain, _ in pairs:
                    assert_within_limits_exactly(skeleton, result.posture, chain)
        else:  # reverted: the input exactly
            for solved, given_array in zip(_arrays(result.posture), before, strict=True):
                np.testing.assert_array_equal(solved, given_array)

    check()
