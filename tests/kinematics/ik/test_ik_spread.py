"""A solve run in parts (IKSolve.advance, as the viewer spreads one over frames) equals one call."""

from __future__ import annotations

import numpy as np
import pytest
from ik_helpers import SOLVERS, effector_end

from kinematics import IKOptions, IKSolve, solve_ik
from kinematics.ik.chain import Chain


def same(a, b) -> None:
    assert (a.converged, a.iterations, a.restarts, a.error) == (
        b.converged,
        b.iterations,
        b.restarts,
        b.error,
    )
    np.testing.assert_array_equal(a.posture.angles, b.posture.angles)
    np.testing.assert_array_equal(a.errors, b.errors)
    np.testing.assert_array_equal(a.effectors, b.effectors)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("on_failure", ["revert", "keep"])
def test_parts_of_any_size_give_the_same_result(sample, solver, on_failure):
    skeleton, posture = sample
    arm = Chain(skeleton, "lowerback", "rfingers")
    reachable = effector_end(skeleton, posture, arm) + [1.0, 0.5, -0.5]
    unreachable = effector_end(skeleton, posture, arm) + [0.0, 60.0, 0.0]
    for target in (reachable, unreachable):
        options = {"solver": solver, "on_failure": on_failure, "max_iterations": 300}
        direct = solve_ik(skeleton, posture, [(arm, target)], **options)
        for part in (1, 7, 64):
            solve = IKSolve(skeleton, posture, [(arm, target)], IKOptions(**options))
            parts = 0
            while not solve.advance(part):
                parts += 1
                assert solve.iterations == parts * part
            same(solve.result(), direct)
            assert solve.advance(5) and solve.iterations == direct.iterations


def test_several_targets_with_restarts_in_parts(sample):
    skeleton, posture = sample
    pairs = [
        (
            Chain(skeleton, "lhumerus", "lhand"),
            effector_end(skeleton, posture, Chain(skeleton, "lhumerus", "lhand")) + [0, 40, 0],
        ),
        (
            Chain(skeleton, "rfemur", "rfoot"),
            effector_end(skeleton, posture, Chain(skeleton, "rfemur", "rfoot")),
        ),
    ]
    direct = solve_ik(skeleton, posture, pairs)
    assert direct.restarts == 4 and not direct.converged
    solve = IKSolve(skeleton, posture, pairs)
    while not solve.advance(13):
        shown = solve.best_posture()
        assert np.isfinite(shown.angles).all()
    same(solve.result(), direct)


def test_the_best_posture_so_far_and_an_unfinished_result(synthetic):
    skeleton, posture = synthetic
    chain = Chain(skeleton, "spine", "hand")
    target = effector_end(skeleton, posture, chain) + [0.5, 0.2, 0.0]
    solve = IKSolve(skeleton, posture, [(chain, target)])
    np.testing.assert_array_equal(solve.best_posture().angles, posture.angles)
    with pytest.raises(ValueError, match="not finished"):
        solve.result()
    solve.advance(3)
    assert solve.iterations == 3 and not solve.finished
    error = np.linalg.norm(effector_end(skeleton, solve.best_posture(), chain) - target)
    assert error < np.linalg.norm(effector_end(skeleton, posture, chain) - target)
    result = solve.run()
    assert result.converged and solve.finished
