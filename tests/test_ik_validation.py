"""Every bad argument of solve_ik is a ValueError naming it."""

from __future__ import annotations

import numpy as np
import pytest

from kinematics import solve_ik
from kinematics.chain import Chain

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
