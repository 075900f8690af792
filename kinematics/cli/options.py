"""Command-line options shared by ``kinematics`` and ``kinematics-viewer``.

Each solver option's name, default, choices and help are written once here
from :class:`kinematics.IKOptions`, so both programs spell and document
them alike; so are ``--target``, ``--frames``, ``--version``, the one-line error of a bad
argument and the plural of a count.
"""

from __future__ import annotations

import argparse
import math
import re
from importlib import metadata
from pathlib import Path

from ..core.frame_range import FrameRange
from ..core.motion import CMU_FRAME_RATE
from ..ik.options import FAILURE_POLICIES, LIMIT_MODES, SOLVER_NAMES, IKOptions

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
    "angle_tolerance": "convergence angle of oriented targets, degrees "
    f"(default {DEFAULTS.angle_tolerance:g})",
}
TYPES = {
    "step": float,
    "epsilon": float,
    "max_iterations": int,
    "damping": float,
    "restarts": int,
    "angle_tolerance": float,
}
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


DISTRIBUTION = "kinematics-viewer"
"""The name the project is installed under (``pyproject.toml``)."""


class ArgumentParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line: ``PROG: error: ...``.

    Subparsers made by it are of this class too.
    """

    def error(self, message: str):
        """Print ``PROG: error: MESSAGE (see PROG --help)`` on stderr and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_version(parser: argparse.ArgumentParser) -> None:
    """Add ``--version``, printing the program's name and the installed version."""
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")


def version() -> str:
    """The installed distribution's version; ``pyproject.toml``'s in a source tree that is not."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
        found = re.search(r'^version = "(.+)"$', _read(pyproject), flags=re.M)
        return found.group(1) if found else "(unknown version)"


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError:
        return ""


def add_target_option(parser, help: str, required: bool = False) -> None:
    """Add ``--target`` (repeatable), written ``X,Y,Z`` or ``X Y Z``, to ``parser``.

    ``args.target`` is then a list of ``[x, y, z]`` float lists. The parser
    must be given :func:`target_arguments` of the command line, which joins
    ``X Y Z`` into one word and lets a point start with ``-``.
    """
    parser.add_argument(
        "--target",
        action="append",
        type=parse_point,
        required=required,
        default=None if required else [],
        metavar="X,Y,Z",
        help=help + "; written X,Y,Z or X Y Z",
    )


THREE_NUMBER_OPTIONS = ("--target", "--rotation")
"""Options whose value is three numbers, ``A,B,C`` or ``A B C`` (:func:`target_arguments`)."""


def target_arguments(argv: list[str]) -> list[str]:
    """``argv`` with each ``--target X Y Z`` or ``--target X,Y,Z`` as one ``--target=X,Y,Z``.

    The same for every option of :data:`THREE_NUMBER_OPTIONS` (``--rotation
    RX RY RZ``). argparse takes a word starting with ``-`` that is not a
    plain negative number (``-2,1,3``, ``-1e3``) for an option; joined to
    ``--target=`` it is the option's value. Words that are not numbers are
    left alone, for argparse to report.
    """
    words = list(argv)
    result = []
    while words:
        word = words.pop(0)
        if word == "--":
            result += [word, *words]
            break
        if word not in THREE_NUMBER_OPTIONS or not words:
            result.append(word)
        elif all(_is_number(w) for w in words[:3]) and len(words) >= 3:
            result.append(word + "=" + ",".join(words[:3]))
            del words[:3]
        elif _is_point(words[0]):
            result.append(word + "=" + words.pop(0))
        else:
            result.append(word)
    return result


def add_rotation_options(parser) -> None:
    """Add ``--rotation RX RY RZ`` and ``--keep-rotation`` (repeatable) to ``parser``.

    Both append to ``args.rotation``, in the order given: three angles in
    degrees (a list of floats) or :data:`KEEP_ROTATION`. The k-th of them
    goes with the k-th ``--chain``; chains after the last are free to turn.
    The parser must be given :func:`target_arguments` of the command line.
    """
    parser.add_argument(
        "--rotation",
        action="append",
        type=parse_angles,
        default=[],
        metavar="RX,RY,RZ",
        help="global rotation of the matching --chain's effector bone: degrees about the world "
        "axes, x first (Rz·Ry·Rx, the ASF's rx ry rz order; 0 0 0 is the bone's rest "
        "orientation); written RX,RY,RZ or RX RY RZ",
    )
    parser.add_argument(
        "--keep-rotation",
        dest="rotation",
        action="append_const",
        const=KEEP_ROTATION,
        help="hold the matching --chain's effector bone as it is turned in the start posture "
        "(in --chain order with --rotation)",
    )


KEEP_ROTATION = "keep"
"""What ``--keep-rotation`` appends to ``args.rotation``."""


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def _is_point(word: str) -> bool:
    parts = word.split(",")
    return len(parts) == 3 and all(_is_number(part) for part in parts)


def parse_point(text: str) -> list[float]:
    """Parse ``X,Y,Z`` (or ``X Y Z`` in one word) into a list of three finite floats.

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else, saying how a point is written.
    """
    return _three_numbers(text, "a point", "X,Y,Z or X Y Z, e.g. -2,1,3", "coordinates")


def parse_angles(text: str) -> list[float]:
    """Parse ``RX,RY,RZ`` (or ``RX RY RZ`` in one word), degrees, into three finite floats.

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else, saying how a rotation is written.
    """
    return _three_numbers(text, "a rotation", "RX,RY,RZ or RX RY RZ, e.g. 0,-90,0", "angles")


def frame_range(text: str) -> FrameRange:
    """Parse ``FIRST:LAST[:STEP]`` or ``FRAME`` (AMC frame numbers) into a :class:`FrameRange`.

    The argparse type of ``--frames``: :meth:`FrameRange.parse`.

    Raises
    ------
    argparse.ArgumentTypeError
        For anything else, saying how a range is written.
    """
    try:
        return FrameRange.parse(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _three_numbers(text: str, what: str, written: str, parts: str) -> list[float]:
    words = [word for word in re.split(r"[,\s]+", text.strip()) if word]
    if len(words) != 3 or not all(_is_number(word) for word in words):
        raise argparse.ArgumentTypeError(f"{what} is three numbers {written}; got {text!r}")
    values = [float(word) for word in words]
    if not all(math.isfinite(value) for value in values):
        raise argparse.ArgumentTypeError(f"{what}'s {parts} must be finite; got {text!r}")
    return values


def plural(count: int, noun: str, plural_noun: str | None = None) -> str:
    """``"1 frame"``, ``"2 frames"``: ``count`` and ``noun``, plural unless ``count`` is 1."""
    return f"{count} {noun if count == 1 else plural_noun or noun + 's'}"


def add_frame_rate(parser: argparse.ArgumentParser) -> None:
    """Add the ``--frame-rate`` option (AMC files do not store their rate)."""
    parser.add_argument(
        "--frame-rate",
        type=float,
        default=CMU_FRAME_RATE,
        help=f"frames per second of an AMC motion (default {CMU_FRAME_RATE:g}, CMU)",
    )


def add_posing_options(parser: argparse.ArgumentParser) -> None:
    """Add the full-body posing options (``ik`` and the viewer): pins, priorities, balance."""
    parser.add_argument(
        "--priority",
        action="append",
        type=count_of("a priority"),
        default=[],
        metavar="P",
        help="priority of the matching --chain's target, 0 first: each later priority is "
        "solved without moving the targets before it (default 0, or 1 with --pin, or 2 with "
        "--balance)",
    )
    parser.add_argument(
        "--pin",
        action="append",
        default=[],
        metavar="BONE",
        help="hold BONE's end point and orientation where they are, at priority 0 (its chain "
        "runs from the root); repeat for more pins",
    )
    parser.add_argument(
        "--translate-root",
        action="store_true",
        help="chains from the root may move the root's translation (the hips) as well",
    )
    parser.add_argument(
        "--balance",
        action="store_true",
        help="keep the centre of mass's horizontal position over where it starts, at priority 1",
    )


def count_of(what: str):
    """An argparse type for an integer 0 or more; ``what`` names it in the error.

    ``count_of("a priority")`` refuses ``-1`` with "a priority is an integer 0
    or more; got '-1'".
    """

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = -1
        if value < 0:
            raise argparse.ArgumentTypeError(f"{what} is an integer 0 or more; got {text!r}")
        return value

    return parse
