"""Checks of postures, motions and numbers given to the library, each raising ``ValueError``
that names the argument.

In the style of pytransform3d's ``check_*`` helpers: each takes the user's
value, returns it in the form the computation wants, and says in the message
what was expected and what was given.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .motion import Motion, Posture
from .skeleton import Skeleton


def check_choice(name: str, value, choices):
    """``value`` when it is one of ``choices`` (strings); ``ValueError`` listing them otherwise."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
    return value


def check_positive(name: str, value) -> float:
    """``value`` as a float; ``ValueError`` unless it is a finite real number > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number > 0; got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0; got {value!r}")
    return float(value)


def check_count(name: str, value, least: int, most: int | None = None) -> int:
    """``value`` as an int; ``ValueError`` unless it is an integer in ``[least, most]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    if value < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    if most is not None and value > most:
        raise ValueError(f"{name} must be an integer <= {most}; got {value!r}")
    return int(value)


def skeleton_size(skeleton: Skeleton, values: DofArrays) -> float:
    """How far from the origin a posture can put any bone end, at most, file length units.

    The total length of the bones plus the absolute values of the posture's
    stretches and translations (the root's position among them): no
    effector lies farther from the origin.
    """
    return (
        skeleton.total_length
        + float(np.abs(values.stretch).sum())
        + float(np.abs(values.translation).sum())
    )


class DofArrays(NamedTuple):
    """The dof arrays of a posture or motion, checked: float64, C-contiguous, the skeleton's shape.

    Attributes
    ----------
    angles : ndarray, shape (..., B, 3)
    translation : ndarray, shape (..., B, 3)
    stretch : ndarray, shape (..., B)
    """

    angles: np.ndarray
    translation: np.ndarray
    stretch: np.ndarray


def check_dof_arrays(
    skeleton: Skeleton,
    angles,
    translation,
    stretch,
    lead: tuple[int, ...] | None = None,
    owner: str = "",
    finite: bool = False,
) -> DofArrays:
    """The dof arrays as float64, after checking their shapes and types against ``skeleton``.

    The compiled kernels index these arrays by bone without bounds checks,
    so every array must have exactly the skeleton's shape.

    Parameters
    ----------
    skeleton : Skeleton
    angles, translation, stretch : array_like
        Shapes ``lead + (B, 3)``, ``lead + (B, 3)`` and ``lead + (B,)``, of a
        real floating or integer type.
    lead : tuple of int, optional
        The leading shape required (``()`` for a posture); by default that of
        ``angles``, whatever it is.
    owner : str
        Prefix of the arrays' names in messages (``"posture."``).
    finite : bool
        Whether every value must be finite.

    Returns
    -------
    values : DofArrays

    Raises
    ------
    ValueError
        Naming the first array of the wrong type or shape, or holding a
        non-finite value when ``finite``.
    """
    count = skeleton.num_bones
    arrays = []
    for name, value, tail in (
        ("angles", angles, (count, 3)),
        ("translation", translation, (count, 3)),
        ("stretch", stretch, (count,)),
    ):
        array = np.asarray(value)
        if array.dtype.kind not in "fiu":
            raise ValueError(
                f"{owner}{name} must hold real numbers (float or int); got dtype {array.dtype}"
            )
        if lead is None:
            lead = array.shape[:-2] if array.ndim >= 2 else ()
        shape = (*lead, *tail)
        if array.shape != shape:
            raise ValueError(
                f"{owner}{name} must have shape {shape} for this skeleton of {count} bones; "
                f"got {array.shape}"
            )
        array = np.ascontiguousarray(array, dtype=np.float64)
        if finite and not np.isfinite(array).all():
            raise ValueError(f"{owner}{name} holds non-finite values")
        arrays.append(array)
    return DofArrays(*arrays)


def check_posture(skeleton: Skeleton, posture: Posture, finite: bool = True) -> DofArrays:
    """The arrays of ``posture`` checked by :func:`check_dof_arrays`: shapes (B, 3), (B, 3), (B,).

    ``ValueError`` also unless ``posture`` is a :class:`Posture` with a
    boolean ``degrees``.
    """
    if not isinstance(posture, Posture):
        raise ValueError(f"posture must be a Posture; got {type(posture).__name__}")
    _check_unit("posture", posture.degrees)
    return check_dof_arrays(
        skeleton, posture.angles, posture.translation, posture.stretch, (), "posture.", finite
    )


def check_motion(skeleton: Skeleton, motion: Motion, finite: bool = False) -> DofArrays:
    """The arrays of ``motion`` checked by :func:`check_dof_arrays`: (F, B, 3), (F, B, 3), (F, B).

    ``ValueError`` also unless ``motion`` is a :class:`Motion` with a
    boolean ``degrees``.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    _check_unit("motion", motion.degrees)
    shape = np.shape(motion.angles)
    if len(shape) != 3:
        raise ValueError(f"motion.angles must have shape (F, {skeleton.num_bones}, 3); got {shape}")
    return check_dof_arrays(
        skeleton, motion.angles, motion.translation, motion.stretch, shape[:1], "motion.", finite
    )


def check_dof_values(
    skeleton: Skeleton, values: Posture | Motion, finite: bool = False
) -> DofArrays:
    """:func:`check_posture` or :func:`check_motion`, whichever ``values`` is."""
    if isinstance(values, Motion):
        return check_motion(skeleton, values, finite)
    if isinstance(values, Posture):
        return check_posture(skeleton, values, finite)
    raise ValueError(f"expected a Motion or a Posture; got {type(values).__name__}")


def _check_unit(owner: str, degrees) -> None:
    if not isinstance(degrees, (bool, np.bool_)):
        raise ValueError(f"{owner}.degrees must be True or False; got {degrees!r}")
