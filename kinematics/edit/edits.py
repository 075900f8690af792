"""The edits kept beside a motion: displacement keys and foot locks (what a sidecar file holds)."""

from __future__ import annotations

from dataclasses import dataclass, field

from .feet import Lock
from .warp import DisplacementKeys


@dataclass(frozen=True, eq=False)
class Edits:
    """The keys and locks of an edited motion. Immutable; compared by value.

    Attributes
    ----------
    keys : DisplacementKeys
        Warps of the motion (:func:`kinematics.edit.warp.apply_keys`).
    locks : tuple of Lock
        Foot points pinned on their contacts (:func:`kinematics.edit.feet.lock_feet`).
    """

    keys: DisplacementKeys = field(default_factory=DisplacementKeys)
    locks: tuple[Lock, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "locks", tuple(self.locks))

    def __eq__(self, other) -> bool:
        return isinstance(other, Edits) and (self.keys, self.locks) == (other.keys, other.locks)

    __hash__ = None

    @property
    def nbytes(self) -> int:
        """Bytes of the arrays held."""
        return sum(key.nbytes for key in self.keys) + sum(lock.pin.nbytes for lock in self.locks)
