"""Retargeting: a motion played by another skeleton (other proportions, rest pose, names).

Each group of the map (:mod:`kinematics.edit.retarget_map`) pairs a chain
of source bones with a chain of target bones. Forward kinematics gives every
source bone's world rotation ``G_s`` (from its rest pose to the frame); the
target chain is turned by the same change, applied from the target's own
rest pose, so that each mapped segment points the source's way whatever the
two rest poses (a T-pose source on an A-pose target keeps its arms level)
and keeps its twist about the segment:

    H = G_s · A          A: the rest alignment, the smallest turn taking the target's rest
                            segment onto the source's (after the parent group's alignment)
    H_k = P · (P^-1 H)^(c_k)   a chain of m target bones shares out the change from its parent
                               P at the fractions c_k of its rest length (one onto one: H)
    H_k <- D · H_k      D: the smallest turn pointing the chain's segment the source's way

A segment runs from a chain's top joint to the end of its last bone, or,
for a last bone of no length (a BVH joint with several children), to the
start of the group below it that continues it (see
:mod:`kinematics.edit.retarget_plan`). The spine's groups are turned once
more together, so that the trunk, from the root to the neck, points the
source's way too. The root's alignment is the turn about the up axis
between the ways the two bodies face at rest (left from the hips and
shoulders), so a character facing another way at rest still keeps the
source's heading. Each target bone's dof values come from
its world rotation and its parent's as turned: ``M = C^-1 G_p^-1 H C``, as
Euler angles in the bone's order (the equivalent triple nearest the
source's own values where both bones turn alike, else unwrapped over the
frames); a bone of one dof gets the angle about its axis that points it
closest to the segment, a bone of two the angles of its dofs. Target bones
in no group keep their rest pose (no rotation, translations at rest).

The root moves as the source's root scaled by the ratio of the legs'
lengths (height above the rest pose's lowest point likewise, so feet stay
on the floor); files with y up and files with z up are turned into each
other (:func:`kinematics.up_axis`). With ``feet`` the source's foot contacts
(:func:`kinematics.detect_contacts`) are taken onto the mapped target feet
and locked there (:func:`kinematics.plan_locks`, :func:`kinematics.lock_feet`),
so the scaled character does not skate; with ``hands`` the wrists are kept
where the source's are relative to the root, scaled likewise, by IK on the
arms (:func:`kinematics.solve_frames`).
"""

from __future__ import annotations

import numpy as np

from ..core.fk import Pose, forward_kinematics
from ..core.motion import Motion
from ..core.rotations import euler_to_matrix, rotation_between, rotation_power
from ..core.skeleton import Skeleton
from ..ik.chain import Chain
from ..ik.frames import solve_frames
from .contacts import GROUND_PERCENTILE, Contacts, ContactSettings, detect_contacts, point_paths
from .feet import LOCK_OPTIONS, lock_feet, plan_locks
from .retarget_map import RetargetMap
from .retarget_plan import SIDES, Group, RetargetPlan


def retarget(
    source_skeleton: Skeleton,
    source_motion: Motion,
    target_skeleton: Skeleton,
    mapping: RetargetMap | None = None,
    feet: bool = True,
    hands: bool = False,
) -> Motion:
    """Play ``source_motion`` on ``target_skeleton``: the source's segment directions and heading.

    See the module docstring for the method: each mapped target segment
    points the way its source segment does (the change from the source's
    rest pose to the frame, applied from the target's rest pose), the root
    moves and rises as the source's, scaled by the ratio of leg lengths.

    Parameters
    ----------
    source_skeleton : Skeleton
    source_motion : Motion
        F frames of ``source_skeleton``; not modified.
    target_skeleton : Skeleton
        Any rest pose, proportions, names and length unit; y or z up.
    mapping : RetargetMap, optional
        Which source bones drive which target bones; by default
        :func:`kinematics.find_retarget_map` (by joint names).
    feet : bool
        Take the source's foot contacts onto the target's feet and lock them
        there, so that the scaled character does not skate.
    hands : bool
        Keep the wrists where the source's are relative to the root, scaled
        by the ratio of leg lengths (IK on the arms).

    Returns
    -------
    motion : Motion
        F frames of ``target_skeleton``, angles in degrees, the source's
        frame rate and frame numbers. The same skeleton as the source with
        ``feet=False`` gives the input back, to rounding.

    Raises
    ------
    ValueError
        When no bone could be paired (give a map), the map does not fit the
        skeletons, or ``source_motion`` does not fit ``source_skeleton``.
    """
    plan = RetargetPlan(source_skeleton, target_skeleton, mapping)
    return retarget_motion(plan, source_motion, feet, hands)


def retarget_motion(plan: RetargetPlan, motion: Motion, feet: bool = True, hands: bool = False):
    """:func:`retarget` with the plan made: ``motion`` of the plan's source on its target.

    Parameters
    ----------
    plan : RetargetPlan
    motion : Motion
        F frames of ``plan.source``.
    feet, hands : bool
        As for :func:`retarget`.

    Returns
    -------
    motion : Motion
        F frames of ``plan.target``.
    """
    pose = forward_kinematics(plan.source, motion)
    result = transfer(plan, motion, pose)
    if hands and result.num_frames:
        result = keep_hands(plan, motion, pose, result)
    if feet and result.num_frames:
        result = lock_mapped_feet(plan, motion, pose, result)
    return result


def transfer(
    plan: RetargetPlan, motion: Motion, pose: Pose, given: dict[int, np.ndarray] | None = None
) -> Motion:
    """The target's motion, its feet and hands not seen to (see the module docstring).

    Parameters
    ----------
    plan : RetargetPlan
    motion : Motion
        Of the plan's source skeleton, F frames.
    pose : Pose
        Its forward kinematics.
    given : dict of int to ndarray, shape (F, 3), optional
        Dof values (radians) to take as they are for these target bones.

    Returns
    -------
    motion : Motion
        Of the plan's target skeleton.
    """
    target = plan.target
    frames, count = motion.num_frames, target.num_bones
    turn = plan.turn
    rotation = pose.rotation if np.array_equal(turn, np.eye(3)) else turn @ pose.rotation @ turn.T
    source_angles = motion.radians()
    world: list[np.ndarray] = [np.broadcast_to(np.eye(3), (frames, 3, 3))] * count
    angles = np.zeros((frames, count, 3))
    desired: dict[int, np.ndarray] = {}
    trunk = plan.trunk.groups[0].target[0] if plan.trunk is not None else None
    for b in range(count):
        above = world[target.parent[b]] if b else world[0]
        if b == trunk:
            desired.update(_trunk_rotations(plan, rotation, pose, above))
        elif b in plan.first_of and b not in desired:
            desired.update(_chain_rotations(plan, plan.first_of[b], rotation, pose, above))
        dofs = target.dof_mask[b]
        if given is not None and b in given:
            angles[:, b] = given[b]
        elif b in desired and dofs.any():
            axis = target.axis[b]
            local = np.swapaxes(above, -1, -2) @ desired[b]
            if not np.array_equal(axis, np.eye(3)):
                local = axis.T @ local @ axis
            group = plan.first_of.get(b)
            reference = source_angles[:, group.source[0]] if group and group.alike else None
            angles[:, b] = _angles(target, b, local, reference)
            if dofs.all():
                world[b] = desired[b]  # three dofs turn the bone exactly as asked
                continue
        else:
            world[b] = above
            continue
        local = euler_to_matrix(angles[:, b][:, None], target.rotation_order[b])[:, 0]
        world[b] = above @ target.axis[b] @ local @ target.axis[b].T
    translation = np.broadcast_to(target.rest_translation, (frames, count, 3)).copy()
    root = pose.start[:, 0] @ turn.T
    source_height, target_height = plan.heights
    translation[:, 0] = plan.scale * root + plan.up * (target_height - plan.scale * source_height)
    return Motion(
        np.degrees(angles),
        translation,
        np.zeros((frames, count)),
        True,
        motion.frame_rate,
        motion.first_frame,
        target,
        motion.frame_time,
    )


def _chain_rotations(
    plan: RetargetPlan, group: Group, rotation: np.ndarray, pose: Pose, above: np.ndarray
) -> dict[int, np.ndarray]:
    """World rotations (F, 3, 3) of the group's target bones, target axes.

    ``rotation`` (F, B, 3, 3) holds the source bones' world rotations in the
    target's axes, ``above`` the world rotation of the group's parent.
    """
    end = rotation[:, group.source[-1]] @ group.align
    if len(group.target) == 1:
        turned = {group.target[0]: end}
    else:
        change = np.swapaxes(above, -1, -2) @ end
        turned = {
            bone: above @ rotation_power(change, fraction)
            for bone, fraction in zip(group.target, group.fractions, strict=True)
        }
    if group.source_end is None:
        return turned
    span = _span(plan.target, group.path, group.owner, turned)
    goal = plan.source_point(group.source_end, pose) - plan.source_point((group.source[0], 0), pose)
    correction = rotation_between(span, goal)
    return {bone: correction @ turn for bone, turn in turned.items()}


def _trunk_rotations(
    plan: RetargetPlan, rotation: np.ndarray, pose: Pose, above: np.ndarray
) -> dict[int, np.ndarray]:
    """World rotations of the spine's bones, turned together so the trunk points the source's way.

    The trunk is the root's offset to the spine, turned with the spine's
    parent (``above``), and then the spine: of the turns about the spine's
    first joint, the smallest one putting the trunk's end on the source's
    trunk direction from the root.
    """
    trunk, target = plan.trunk, plan.target
    turned: dict[int, np.ndarray] = {}
    for group in trunk.groups:
        over = next((b for b in target.ancestors(group.target[0])[1:] if b in turned), None)
        turned.update(
            _chain_rotations(plan, group, rotation, pose, above if over is None else turned[over])
        )
    spine = _span(target, trunk.path, trunk.owner, turned)
    offset = above @ trunk.offset
    goal = plan.source_point(trunk.source_end, pose) - plan.source_point((0, 0), pose)
    goal /= np.maximum(np.linalg.norm(goal, axis=-1, keepdims=True), 1e-300)
    # |offset + D spine| = t goal: t solves |t goal - offset| = |spine|.
    along = np.einsum("fi,fi->f", goal, offset)
    room = along**2 - np.einsum("fi,fi->f", offset, offset) + np.einsum("fi,fi->f", spine, spine)
    reach = along + np.sqrt(np.maximum(room, 0.0))
    aim = np.where((room > 0.0)[:, None], reach[:, None] * goal - offset, spine)
    correction = rotation_between(spine, aim)
    return {bone: correction @ turn for bone, turn in turned.items()}


def _span(
    skeleton: Skeleton, path: np.ndarray, owner: np.ndarray, turned: dict[int, np.ndarray]
) -> np.ndarray:
    """The vector (F, 3) along ``path``'s bones, each turned as its ``owner`` bone is."""
    vectors = skeleton.direction[path] * skeleton.length[path, None]
    return sum(turned[int(bone)] @ vector for bone, vector in zip(owner, vectors, strict=True))


def _angles(skeleton: Skeleton, bone: int, local: np.ndarray, reference) -> np.ndarray:
    """Dof values (F, 3), radians, of ``bone`` turning by ``local`` (F, 3, 3) in its C frame.

    ``reference`` (F, 3), when given, picks the equivalent angles nearest it;
    otherwise the angles are unwrapped over the frames.
    """
    mask, order = skeleton.dof_mask[bone], tuple(int(a) for a in skeleton.rotation_order[bone])
    if mask.sum() == 1:
        axis = order[0]
        angles = np.zeros(local.shape[:-2] + (3,))
        angles[..., axis] = _hinge_angle(
            local, axis, skeleton.axis[bone].T @ skeleton.direction[bone]
        )
        triples = [angles]
    else:
        angles = euler_angles(local, order)
        i, j, k = order
        other = angles.copy()
        other[..., i] += np.pi
        other[..., j] = np.pi - other[..., j]
        other[..., k] += np.pi
        triples = [angles, other]
    if reference is None:
        return np.where(mask, np.unwrap(angles, axis=0) if len(angles) else angles, 0.0)
    best, nearest = None, None
    for triple in triples:
        shifted = triple + 2.0 * np.pi * np.round((reference - triple) / (2.0 * np.pi))
        distance = np.abs(np.where(mask, shifted - reference, 0.0)).sum(axis=-1)
        closer = np.ones_like(distance, dtype=bool) if best is None else distance < nearest
        best = shifted if best is None else np.where(closer[..., None], shifted, best)
        nearest = distance if nearest is None else np.where(closer, distance, nearest)
    return np.where(mask, best, 0.0)


def euler_angles(rotation: np.ndarray, order: tuple[int, int, int]) -> np.ndarray:
    """Euler angles (..., 3), radians by axis, of rotations ``R = R[o2] R[o1] R[o0]`` (..., 3, 3).

    As :func:`kinematics.core.rotations.matrix_to_euler`, the middle angle in
    [-pi/2, pi/2], but from ``atan2`` (accurate near a quarter turn too).
    """
    i, j, k = order
    sign = 1.0 if (j - i) % 3 == 1 else -1.0
    cosine = np.hypot(rotation[..., k, j], rotation[..., k, k])
    gimbal = cosine < 1e-12
    angles = np.empty(rotation.shape[:-2] + (3,))
    angles[..., j] = np.arctan2(-sign * rotation[..., k, i], cosine)
    angles[..., i] = np.where(
        gimbal,
        np.arctan2(-sign * rotation[..., j, k], rotation[..., j, j]),
        np.arctan2(sign * rotation[..., k, j], rotation[..., k, k]),
    )
    angles[..., k] = np.where(
        gimbal, 0.0, np.arctan2(sign * rotation[..., j, i], rotation[..., i, i])
    )
    return angles


def _hinge_angle(local: np.ndarray, axis: int, direction: np.ndarray) -> np.ndarray:
    """The angle (F,) about coordinate ``axis`` pointing ``direction`` closest to ``local``'s.

    ``direction`` (3,) is the bone's rest direction in its C frame; when it
    lies along the axis, the turn of ``local`` about the axis instead.
    """
    unit = np.eye(3)[axis]
    across = direction - unit * (direction @ unit)
    if np.linalg.norm(across) < 1e-9:
        i, j = (axis + 1) % 3, (axis + 2) % 3
        return np.arctan2(local[..., j, i] - local[..., i, j], local[..., i, i] + local[..., j, j])
    goal = local @ direction
    goal = goal - goal[..., axis, None] * unit
    return np.arctan2(np.cross(across, goal) @ unit, goal @ across)


def lock_mapped_feet(plan: RetargetPlan, motion: Motion, pose: Pose, result: Motion) -> Motion:
    """``result`` with the source's foot contacts locked on the mapped target feet.

    Parameters
    ----------
    plan : RetargetPlan
    motion : Motion
        The source motion, whose contacts are detected
        (:func:`kinematics.detect_contacts`, default thresholds).
    pose : Pose
        Its forward kinematics.
    result : Motion
        The target's motion from :func:`transfer`.

    Returns
    -------
    locked : Motion
        ``result`` with each contact pinned (:func:`kinematics.plan_locks`,
        :func:`kinematics.lock_feet`), the ground under the target's foot
        points as :func:`kinematics.detect_contacts` finds it.
    """
    if not plan.feet:
        return result
    ours = [source for source, _ in plan.feet]
    contacts = detect_contacts(plan.source, motion, ours, pose=pose, up=plan.source_up)
    bones = tuple(bone for _, theirs in plan.feet for bone in theirs)
    heights = point_paths(plan.target, result, bones) @ plan.up
    settings = contacts.settings
    mapped = Contacts(
        tuple(theirs for _, theirs in plan.feet),
        bones,
        {
            bone: contacts.intervals[source]
            for ours_foot, theirs in plan.feet
            for source, bone in zip(ours_foot, theirs, strict=True)
        },
        ContactSettings(
            float(np.percentile(heights, GROUND_PERCENTILE)),
            settings.height * plan.scale,
            settings.speed * plan.scale,
            settings.min_frames,
            plan.target_up,
        ),
        result.num_frames,
    )
    locks = plan_locks(plan.target, result, mapped)
    return lock_feet(plan.target, result, locks, up=plan.target_up).motion


def keep_hands(plan: RetargetPlan, motion: Motion, pose: Pose, result: Motion) -> Motion:
    """``result`` with the wrists where the source's are relative to the root, scaled.

    Each arm's chain from the upper arm to the forearm is solved over the
    frames (:func:`kinematics.solve_frames`) for the source's wrist (the end
    of its forearm) from its root, times the plan's scale, from the target's
    root; then the hands are turned again as the source's.
    """
    ends = {group.source[-1]: group for group in plan.groups}
    targets, target = [], plan.target
    reach_from = plan.source_point((0, 0), pose)
    for side in SIDES:
        forearm = plan.source_parts.get(f"{side} forearm")
        upper = plan.target_parts.get(f"{side} upper arm")
        if forearm is None or upper is None or forearm[0] not in ends:
            continue
        wrist = ends[forearm[0]].target[-1]
        if upper[0] not in target.ancestors(wrist)[1:]:
            continue
        chain = Chain(target, target.bone_names[upper[0]], target.bone_names[wrist])
        reach = plan.source_point((forearm[0], 1), pose) - reach_from
        targets.append((chain, result.translation[:, 0] + plan.scale * reach))
    if not targets:
        return result
    solved = solve_frames(target, result, targets, options=LOCK_OPTIONS, warm="change").motion
    angles = solved.radians()
    given = {int(b): angles[:, b] for chain, _ in targets for b in set(chain.dof_bone.tolist())}
    return transfer(plan, motion, pose, given)
