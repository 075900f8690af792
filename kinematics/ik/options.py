"""The parameters of an IK solve, defined once: defaults, choices and their validation.

:func:`kinematics.solve_ik` takes them as keyword arguments, the command line
and the viewer build their options from :class:`IKOptions`, and the tests
read the defaults and choices from here.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..core.validation import check_choice, check_count, check_positive
from .codes import SOLVERS

SOLVER_NAMES = tuple(SOLVERS)
"""``pinv`` (the course method: pseudo-inverse by SVD), ``dls``, ``transpose``, ``ccd``, ``sdls``.
"""

LIMIT_MODES = {
    "on": "clamp and resolve",
    "clamp": "plain clamp (the course method)",
    "off": "limits ignored",
}
"""Joint-limit modes by name, with what each does."""

FAILURE_POLICIES = {
    "revert": "return the start posture",
    "keep": "return the closest pose found",
}
"""What a solve that does not converge returns, by name."""

MAX_ITERATIONS = 1_000_000
"""The largest ``max_iterations`` accepted (the error history holds one float per iteration)."""

MAX_RESTARTS = 1000
"""The largest ``restarts`` accepted."""


def limit_mode(limits) -> str:
    """The name in :data:`LIMIT_MODES` of ``limits``: also ``True`` (on) and ``False`` (off)."""
    if isinstance(limits, bool) or type(limits).__name__ == "bool_":
        return "on" if limits else "off"
    if isinstance(limits, str) and limits in LIMIT_MODES:
        return limits
    names = ", ".join(repr(name) for name in LIMIT_MODES)
    raise ValueError(f"limits must be one of {names}, True or False; got {limits!r}")


@dataclass(frozen=True)
class IKOptions:
    """How :func:`kinematics.solve_ik` solves; the defaults are the project's.

    Attributes
    ----------
    solver : str
        One of :data:`SOLVER_NAMES`; ``pinv`` is the course method.
    step : float
        Fraction of the solver's update applied per iteration, > 0.
    epsilon : float
        Convergence distance, file length units, > 0.
    max_iterations : int
        1 to :data:`MAX_ITERATIONS`.
    limits : str
        One of :data:`LIMIT_MODES` (``True`` and ``False`` are taken as
        ``"on"`` and ``"off"``).
    on_failure : str
        One of :data:`FAILURE_POLICIES`.
    damping : float
        Damped least squares lambda, file length units, > 0 (``dls`` only).
    restarts : int
        New starts allowed when a descent stalls, 0 to :data:`MAX_RESTARTS`.
    angle_tolerance : float
        Convergence angle of oriented targets, degrees, > 0: an effector is
        on an oriented target when within ``epsilon`` of its point and
        within this angle of its orientation.

    Raises
    ------
    ValueError
        Naming the first attribute out of range.
    """

    solver: str = "pinv"
    step: float = 0.1
    epsilon: float = 1e-3
    max_iterations: int = 1000
    limits: str = "on"
    on_failure: str = "revert"
    damping: float = 0.25
    restarts: int = 4
    angle_tolerance: float = 0.5

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        set_field(self, "solver", check_choice("solver", self.solver, SOLVER_NAMES))
        set_field(self, "step", check_positive("step", self.step))
        set_field(self, "epsilon", check_positive("epsilon", self.epsilon))
        set_field(
            self,
            "max_iterations",
            check_count("max_iterations", self.max_iterations, 1, MAX_ITERATIONS),
        )
        set_field(self, "limits", limit_mode(self.limits))
        set_field(self, "on_failure", check_choice("on_failure", self.on_failure, FAILURE_POLICIES))
        set_field(self, "damping", check_positive("damping", self.damping))
        set_field(self, "restarts", check_count("restarts", self.restarts, 0, MAX_RESTARTS))
        set_field(self, "angle_tolerance", check_positive("angle_tolerance", self.angle_tolerance))

    def arguments(self) -> dict:
        """The options as keyword arguments of :func:`kinematics.solve_ik`."""
        return asdict(self)
