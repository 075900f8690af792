"""Command-line options shared by ``kinematics`` and ``kinematics-viewer``, built from IKOptions.

Each solver option's name, default, choices and help are written once here
from :class:`kinematics.IKOptions`, so both programs spell and document
them alike.
"""

from __future__ import annotations

import argparse

from .ik_options import FAILURE_POLICIES, LIMIT_MODES, SOLVER_NAMES, IKOptions

DEFAULTS = IKOptions()
OPTION_HELP = {
    "solver": f"IK solver: {', '.join(SOLVER_NAMES)} (default {DEFAULTS.solver}, "
    "the course method's pseudo-inverse)",
    "step": f"fraction of each update applied per iteration (default {DEFAULTS.step:g})",
    "epsilon": f"convergence distance, file length units (default {DEFAULTS.epsilon:g})",
    "max_iterations": f"iteration budget per solve (default {DEFAULTS.max_iterations})",
    "damping": f"damped least squares lambda, file length units (dls; default "
    f"{DEFAULTS.damping:g})",
    "limits": "joint limits: "
    + ", ".join(f"{name} ({what})" for name, what in LIMIT_MODES.items())
    + f"; default {DEFAULTS.limits}",
    "on_failure": "when not converged: "
    + ", ".join(f"{name} ({what})" for name, what in FAILURE_POLICIES.items())
    + f"; default {DEFAULTS.on_failure}",
    "restarts": f"new starts allowed when a descent stalls short of the target "
    f"(default {DEFAULTS.restarts}; 0: one descent)",
}
TYPES = {"step": float, "epsilon": float, "max_iterations": int, "damping": float, "restarts": int}
CHOICES = {
    "solver": SOLVER_NAMES,
    "limits": tuple(LIMIT_MODES),
    "on_failure": tuple(FAILURE_POLICIES),
}


def add_solver_options(parser, names=tuple(OPTION_HELP)) -> None:
    """Add ``--solver``, ``--step``, ... (the :class:`IKOptions` fields in ``names``) to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
    names : sequence of str
        Field names of :class:`IKOptions`, all by default.
    """
    for name in names:
        parser.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=TYPES.get(name, str),
            choices=CHOICES.get(name),
            default=getattr(DEFAULTS, name),
            help=OPTION_HELP[name],
        )


def solver_options(args: argparse.Namespace, names=tuple(OPTION_HELP)) -> IKOptions:
    """The :class:`IKOptions` given on the command line (defaults for options not in ``names``).

    Raises
    ------
    ValueError
        Naming the option, for a value out of range.
    """
    given = {name: getattr(args, name) for name in names}
    try:
        return IKOptions(**given)
    except ValueError as error:
        message = str(error)
        for name in given:
            if message.startswith(name + " "):
                message = "--" + name.replace("_", "-") + message[len(name) :]
        raise ValueError(message) from None
