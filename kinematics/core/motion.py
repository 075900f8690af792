"""Motions (many frames) and postures (one frame) of a skeleton."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .skeleton import Skeleton

CMU_FRAME_RATE = 120.0


class DofValues:
    """What postures and motions share: dof arrays ``angles``, ``translation``, ``stretch``.

    For a posture the arrays have shape (B, 3), (B, 3) and (B,); for a motion
    a leading frame axis F is added.
    """

    @property
    def nbytes(self) -> int:
        """Bytes of the three dof arrays."""
        return self.angles.nbytes + self.translation.nbytes + self.stretch.nbytes

    def radians(self) -> np.ndarray:
        """``angles`` in radians, shape (..., B, 3)."""
        return np.radians(self.angles) if self.degrees else self.angles

    def copy(self):
        """A deep copy (of the same class)."""
        return replace(
            self,
            angles=self.angles.copy(),
            translation=self.translation.copy(),
            stretch=self.stretch.copy(),
        )


@dataclass(eq=False)
class Posture(DofValues):
    """One frame of dof values, bones in the skeleton's order.

    Attributes
    ----------
    angles : ndarray, shape (B, 3)
        Rotational dof values about x, y, z (by axis), in degrees if
        ``degrees`` else radians; 0 where a bone lacks that dof.
    translation : ndarray, shape (B, 3)
        Translational dofs in file length units; row 0 is the root position.
    stretch : ndarray, shape (B,)
        Values of the ``l`` dof (added to the bone length), file length units.
    degrees : bool
        Unit of ``angles``.
    skeleton : Skeleton or None
        The skeleton these values are for, when known (postures taken from a
        read motion and rest postures know it); lets ``write_amc`` find the
        bone names and dof orders.
    """

    angles: np.ndarray
    translation: np.ndarray
    stretch: np.ndarray
    degrees: bool = True
    skeleton: Skeleton | None = field(default=None, repr=False)

    @property
    def root_translation(self) -> np.ndarray:
        """The root position, shape (3,), file length units."""
        return self.translation[0]

    @classmethod
    def rest(cls, skeleton: Skeleton, degrees: bool = True) -> Posture:
        """The rest posture: every rotation zero, translations at ``skeleton.rest_translation``."""
        count = skeleton.num_bones
        translation = skeleton.rest_translation.copy()
        return cls(np.zeros((count, 3)), translation, np.zeros(count), degrees, skeleton)


@dataclass(eq=False)
class Motion(DofValues):
    """A sequence of frames of dof values, bones in the skeleton's order.

    Attributes
    ----------
    angles : ndarray, shape (F, B, 3)
        Rotational dof values about x, y, z (by axis), degrees if ``degrees``.
    translation : ndarray, shape (F, B, 3)
        Translational dofs in file length units; ``[:, 0]`` is the root path.
    stretch : ndarray, shape (F, B)
        Values of the ``l`` dof, file length units.
    degrees : bool
        Unit of ``angles``.
    frame_rate : float
        Frames per second (120 for CMU captures).
    first_frame : int
        Number of the first frame as written in the AMC (usually 1).
    skeleton : Skeleton or None
        The skeleton the motion was read for, when known.
    frame_time : float or None
        Seconds per frame as a BVH file gave it (``frame_rate`` is its
        inverse), kept so that writing gives the same text; None: ``1 / frame_rate``.
    """

    angles: np.ndarray
    translation: np.ndarray
    stretch: np.ndarray
    degrees: bool = True
    frame_rate: float = CMU_FRAME_RATE
    first_frame: int = 1
    skeleton: Skeleton | None = field(default=None, repr=False)
    frame_time: float | None = None

    @property
    def num_frames(self) -> int:
        """Number of frames F."""
        return self.angles.shape[0]

    @property
    def duration(self) -> float:
        """Length of the motion in seconds, ``num_frames / frame_rate``."""
        return self.num_frames / self.frame_rate

    @property
    def root_translation(self) -> np.ndarray:
        """The root path, shape (F, 3), file length units."""
        return self.translation[:, 0]

    def posture(self, frame: int) -> Posture:
        """Frame ``frame`` (0-based index) as an independent :class:`Posture`."""
        if not -self.num_frames <= frame < self.num_frames:
            raise IndexError(f"frame {frame} out of range for {self.num_frames} frames")
        return Posture(
            self.angles[frame].copy(),
            self.translation[frame].copy(),
            self.stretch[frame].copy(),
            self.degrees,
            self.skeleton,
        )

    def frames(self, first: int, last: int) -> Motion:
        """Frames ``first`` to ``last`` (0-based indices, ``last`` included) as a new motion.

        Its arrays are copies; its frame numbers go on from the file's
        (``first_frame`` is frame ``first``'s number).

        Raises
        ------
        IndexError
            For an empty or out-of-range span.
        """
        if not 0 <= first <= last < self.num_frames:
            raise IndexError(f"frames {first}..{last} are not in {self.num_frames} frames")
        rows = slice(first, last + 1)
        return replace(
            self,
            angles=self.angles[rows].copy(),
            translation=self.translation[rows].copy(),
            stretch=self.stretch[rows].copy(),
            first_frame=self.first_frame + first,
        )

    def set_posture(self, frame: int, posture: Posture) -> None:
        """Overwrite frame ``frame`` with ``posture`` (converted to this unit)."""
        angles = posture.angles
        if posture.degrees != self.degrees:
            angles = np.degrees(angles) if self.degrees else np.radians(angles)
        self.angles[frame] = angles
        self.translation[frame] = posture.translation
        self.stretch[frame] = posture.stretch

    @classmethod
    def from_postures(cls, postures, frame_rate: float = CMU_FRAME_RATE) -> Motion:
        """Stack postures (all in the first one's unit) into a motion."""
        postures = list(postures)
        degrees = postures[0].degrees
        motion = cls(
            np.zeros((len(postures),) + postures[0].angles.shape),
            np.stack([p.translation for p in postures]),
            np.stack([p.stretch for p in postures]),
            degrees,
            frame_rate,
            skeleton=postures[0].skeleton,
        )
        for i, posture in enumerate(postures):
            motion.set_posture(i, posture)
        return motion
