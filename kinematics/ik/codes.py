"""The integer codes the compiled IK kernels take, by name, in one place.

The kernels see solvers, joint-limit modes and what part of a target's
rotation is kept as small integers; the names are those of
:mod:`kinematics.ik.options` and :class:`kinematics.Target`.
"""

from __future__ import annotations

PINV = 0
DLS = 1
TRANSPOSE = 2
CCD = 3
SDLS = 4
SOLVERS = {"pinv": PINV, "dls": DLS, "transpose": TRANSPOSE, "ccd": CCD, "sdls": SDLS}
"""Kernel codes of the solvers of :data:`kinematics.ik.options.SOLVER_NAMES`."""

LIMITS_OFF = 0
LIMITS_CLAMP = 1
LIMITS_RESOLVE = 2
LIMIT_CODES = {"off": LIMITS_OFF, "clamp": LIMITS_CLAMP, "on": LIMITS_RESOLVE}
"""Kernel codes of the limit modes of :data:`kinematics.ik.options.LIMIT_MODES`."""

FREE = 0
KEEP_ROTATION = 1
KEEP_DIRECTION = 2
KEEP_TWIST = 3
KEEP_CODES = {"rotation": KEEP_ROTATION, "direction": KEEP_DIRECTION, "twist": KEEP_TWIST}
"""Kernel codes of :data:`kinematics.ik.target.KEEP_MODES`; ``FREE`` for a target without
rotation."""

SLIDE = 3
"""``dof_axis`` of the root's translation along x is ``SLIDE``, along y ``SLIDE + 1``, along z
``SLIDE + 2`` (rotations are 0, 1, 2): the dofs a chain made with ``translate=True`` adds."""
