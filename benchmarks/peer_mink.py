"""The peer of ``bench_fullbody.py``: the same full-body problems solved with mink.

mink (Zakka, "Mink: Python inverse kinematics based on MuJoCo") stacks
weighted tasks and joint limits into one quadratic program per step, on
MuJoCo's kinematics. This script runs in its own environment, never the
project's (``bench_fullbody.py --install-peer`` makes it: ``pip install mink
mujoco daqp``); it imports nothing of the project, only numpy, mujoco and
mink, and reads and writes JSON:

    PEER_PYTHON benchmarks/peer_mink.py PROBLEMS.json RESULTS.json

The skeleton (the problems file gives every bone's parent, rest direction,
length, local frame C, rotational dofs and limits, mass and centre of mass)
becomes an MJCF model: a body per bone, at rest aligned with the world, at
its start point; a free joint at the root; for each ASF bone one hinge per
rotational dof about the axis ``C e_axis`` with the ASF limits as its range,
listed last-applied first, so that MuJoCo's body rotation is the project's
``G_b = G_p C M C^-1`` (``M`` composed in the ASF ``dof`` order) and the
hinge angles are the AMC values in radians; a site at each bone's end
(the effectors); each body's mass at the bone's centre of mass (a tiny one
for the bones that carry none). Each problem is then solved from its start
posture, timed from setting up the configuration and tasks to the last step:

- a hand: ``FrameTask`` on its end site, position only (cost 1,
  Levenberg-Marquardt damping 1); a crouch: ``FrameTask`` on the root body's
  position (cost 1, damping 1);
- each foot: ``FrameTask`` on its end site, position and orientation, cost
  ``FOOT_COST`` (orientation per radian times the leg's length, as the
  project weighs an orientation);
- with ``balance``: a ``ComTask`` holding the centre of mass's horizontal
  coordinates where they start (cost ``COM_COST``);
- ``ConfigurationLimit`` (the hinge ranges); ``solve_ik`` with the daqp QP
  solver and damping ``DAMPING``, integrated step by step until the hand (or
  root) and the feet are within ``epsilon`` and ``angle_tolerance`` (as the
  project's converged), or no joint moves more than ``STALL`` radians in a
  step, or ``max_iterations``.

The results give, per problem and mode (``"mink"``, ``"mink + CoM"``), the
final hinge angles back as ASF dof values (radians, by axis), the root's
position and world rotation, the iterations, the seconds of each repeat,
and MuJoCo's own effector points at the start and end, so that the
benchmark can check the model against the project's forward kinematics.
"""

from __future__ import annotations

import json
import sys
import time
from importlib.metadata import version

import mink
import mujoco
import numpy as np

FOOT_COST = 100.0
COM_COST = 10.0
HAND_DAMPING = 1.0
DAMPING = 1e-4
STALL = 1e-7
SOLVER = "daqp"
DT = 1.0  # the steps are displacements: every task and limit scales with dt alike
TINY_MASS = 1e-7  # bodies that carry none (MuJoCo wants a mass on a moving body)
MODES = {"mink": False, "mink + CoM": True}


def vector(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


def model_xml(skeleton: dict) -> str:
    """The MJCF text of the skeleton (see the module docstring)."""
    bones = skeleton["bones"]
    children: dict[int, list[int]] = {}
    for index, bone in enumerate(bones):
        children.setdefault(bone["parent"], []).append(index)

    def body(index: int, depth: int) -> list[str]:
        bone = bones[index]
        pad = "  " * depth
        parent = bone["parent"]
        offset = (
            np.zeros(3)
            if parent < 0
            else np.array(bones[parent]["direction"]) * bones[parent]["length"]
        )
        tip = np.array(bone["direction"]) * bone["length"]
        lines = [f'{pad}<body name="{bone["name"]}" pos="{vector(offset)}">']
        if parent < 0:
            lines.append(f'{pad}  <freejoint name="{bone["name"]}"/>')
        else:
            frame = np.array(bone["axis"])
            for axis in reversed(bone["rotation_dofs"]):  # outermost (last applied) first
                limits = bone["limits"][axis]  # [low, high] in radians, or null: none
                bounds = "" if limits is None else f' limited="true" range="{vector(limits)}"'
                lines.append(
                    f'{pad}  <joint name="{bone["name"]}.r{"xyz"[axis]}" type="hinge" '
                    f'axis="{vector(frame[:, axis])}"{bounds}/>'
                )
        mass = max(float(bone["mass"]), TINY_MASS)
        center = tip * bone["center"]
        inertia = vector([mass * 1e-3] * 3)
        lines.append(
            f'{pad}  <inertial pos="{vector(center)}" mass="{mass:.17g}" diaginertia="{inertia}"/>'
        )
        lines.append(f'{pad}  <site name="{bone["name"]}_end" pos="{vector(tip)}"/>')
        for child in children.get(index, []):
            lines += body(child, depth + 1)
        lines.append(f"{pad}</body>")
        return lines

    lines = ['<mujoco model="skeleton">', '  <compiler angle="radian"/>', "  <worldbody>"]
    lines += body(children[-1][0], 2)
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


class Model:
    """The compiled model and where each ASF dof lives in its configuration vector."""

    def __init__(self, skeleton: dict):
        self.skeleton = skeleton
        self.model = mujoco.MjModel.from_xml_string(model_xml(skeleton))
        self.hinges = []  # (bone, axis, qpos address)
        for index, bone in enumerate(skeleton["bones"]):
            if bone["parent"] < 0:
                self.root = index
                continue
            for axis in bone["rotation_dofs"]:
                joint = self.model.joint(f"{bone['name']}.r{'xyz'[axis]}")
                self.hinges.append((index, axis, int(self.model.jnt_qposadr[joint.id])))

    def configuration_vector(self, start: dict) -> np.ndarray:
        """q of a start posture: the root's position and rotation, the dof angles (radians)."""
        q = np.zeros(self.model.nq)
        q[:3] = start["root_position"]
        mujoco.mju_mat2Quat(q[3:7], np.asarray(start["root_rotation"], dtype=float).ravel())
        angles = np.asarray(start["angles"])
        for bone, axis, address in self.hinges:
            q[address] = angles[bone, axis]
        return q

    def posture(self, q: np.ndarray) -> dict:
        """The inverse of :meth:`configuration_vector`."""
        angles = np.zeros((len(self.skeleton["bones"]), 3))
        for bone, axis, address in self.hinges:
            angles[bone, axis] = q[address]
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, q[3:7] / np.linalg.norm(q[3:7]))
        return {
            "angles": angles.tolist(),
            "root_position": q[:3].tolist(),
            "root_rotation": rotation.reshape(3, 3).tolist(),
        }


def points(configuration, names: list[str]) -> dict:
    """MuJoCo's end points of the bones ``names``, by name."""
    return {name: configuration.data.site(f"{name}_end").xpos.tolist() for name in names}


def frame_target(rotation, position):
    return mink.SE3.from_rotation_and_translation(
        mink.SO3.from_matrix(np.asarray(rotation, dtype=float)), np.asarray(position, dtype=float)
    )


def solve(model: Model, problem: dict, options: dict, balance: bool) -> tuple[object, int]:
    """One solve of ``problem``: the final configuration and the steps taken."""
    configuration = mink.Configuration(model.model, model.configuration_vector(problem["start"]))
    data = configuration.data
    tasks, checks = [], []
    for foot in problem["feet"]:
        task = mink.FrameTask(
            f"{foot['bone']}_end",
            "site",
            position_cost=FOOT_COST,
            orientation_cost=FOOT_COST * problem["leg_length"],
        )
        task.set_target(frame_target(foot["rotation"], foot["position"]))
        tasks.append(task)
        site = data.site(f"{foot['bone']}_end")
        checks.append((site, np.asarray(foot["position"]), np.asarray(foot["rotation"])))
    if problem["hand"] is not None:
        hand = problem["hand"]
        name, kind = f"{hand['bone']}_end", "site"
        goal, point = np.asarray(hand["position"]), data.site(name)
    else:
        name, kind = model.skeleton["bones"][model.root]["name"], "body"
        goal, point = np.asarray(problem["root_target"]), data.body(name)
    reach = mink.FrameTask(
        name, kind, position_cost=1.0, orientation_cost=0.0, lm_damping=HAND_DAMPING
    )
    reach.set_target(frame_target(np.eye(3), goal))
    tasks.append(reach)
    if balance:
        horizontal = np.ones(3)
        horizontal[options["up"]] = 0.0
        com = mink.ComTask(cost=COM_COST * horizontal)
        com.set_target_from_configuration(configuration)
        tasks.append(com)
    limits = [mink.ConfigurationLimit(model.model)]
    epsilon, tolerance = options["epsilon"], np.radians(options["angle_tolerance"])
    steps = 0
    while steps < options["max_iterations"]:
        velocity = mink.solve_ik(configuration, tasks, DT, SOLVER, damping=DAMPING, limits=limits)
        configuration.integrate_inplace(velocity, DT)
        steps += 1
        if np.abs(velocity).max() * DT < STALL or (
            np.linalg.norm(point.xpos - goal) < epsilon and held(checks, epsilon, tolerance)
        ):
            break
    return configuration, steps


def held(checks, epsilon: float, tolerance: float) -> bool:
    """Whether every foot site is within ``epsilon`` of its point and ``tolerance`` radians."""
    for site, position, rotation in checks:
        turn = site.xmat.reshape(3, 3) @ rotation.T
        angle = np.arccos(np.clip((np.trace(turn) - 1) / 2, -1.0, 1.0))
        if np.linalg.norm(site.xpos - position) >= epsilon or angle >= tolerance:
            return False
    return True


def main(problems_path: str, results_path: str) -> None:
    with open(problems_path, encoding="utf-8") as file:
        given = json.load(file)
    model = Model(given["skeleton"])
    options = given["options"]
    results = []
    for problem in given["problems"]:
        effectors = [foot["bone"] for foot in problem["feet"]]
        if problem["hand"] is not None:
            effectors.append(problem["hand"]["bone"])
        start = mink.Configuration(model.model, model.configuration_vector(problem["start"]))
        entry = {"name": problem["name"], "start_points": points(start, effectors)}
        for mode, balance in MODES.items():
            seconds = []
            for _ in range(options["repeats"]):
                started = time.perf_counter()
                configuration, steps = solve(model, problem, options, balance)
                seconds.append(time.perf_counter() - started)
            entry[mode] = {
                "seconds": seconds,
                "iterations": steps,
                "posture": model.posture(configuration.q),
                "points": points(configuration, effectors),
            }
        results.append(entry)
    versions = {name: version(name) for name in ("mink", "mujoco", "daqp")}
    with open(results_path, "w", encoding="utf-8") as file:
        json.dump({"versions": versions, "results": results}, file)


if __name__ == "__main__":
    main(*sys.argv[1:3])
