"""An orbit camera: a target point looked at from a yaw, pitch and distance.

World space is the display space of the renderer: y up, metres. Matrices are
row-major numpy arrays acting on column vectors (``p' = M @ p``); transpose them
before handing them to OpenGL.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DEFAULT_YAW = np.radians(35.0)
DEFAULT_PITCH = np.radians(-12.0)
MIN_PITCH = np.radians(-89.0)
MAX_PITCH = np.radians(10.0)  # looking up a little at most, so the eye stays above the floor
ORBIT_RADIANS_PER_PIXEL = 0.008
ZOOM_PER_WHEEL_STEP = 0.88
FRAMING_MARGIN = 1.15


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (``np.cross`` costs ~10 µs on vectors this small)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """View matrix looking from ``eye`` at ``target``.

    Parameters
    ----------
    eye, target, up : ndarray, shape (3,)

    Returns
    -------
    view : ndarray, shape (4, 4)
        World to camera (camera looks down its -z axis).
    """
    forward = target - eye
    forward = forward / np.linalg.norm(forward)
    right = cross(forward, up)
    right = right / np.linalg.norm(right)
    true_up = cross(right, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective projection (clip z in [-w, w]).

    Parameters
    ----------
    fov_y : float
        Vertical field of view, radians.
    aspect : float
        Width over height.
    near, far : float
        Clip plane distances, metres.

    Returns
    -------
    projection : ndarray, shape (4, 4)
    """
    f = 1.0 / np.tan(fov_y / 2.0)
    projection = np.zeros((4, 4))
    projection[0, 0] = f / aspect
    projection[1, 1] = f
    projection[2, 2] = (far + near) / (near - far)
    projection[2, 3] = 2.0 * far * near / (near - far)
    projection[3, 2] = -1.0
    return projection


@dataclass
class OrbitCamera:
    """Camera orbiting ``target`` at ``distance`` metres.

    Attributes
    ----------
    target : ndarray, shape (3,)
        Point looked at, metres.
    yaw : float
        Rotation about the world y axis, radians; 0 looks along -z.
    pitch : float
        Elevation, radians; negative looks down.
    distance : float
        Eye to target, metres.
    fov_y : float
        Vertical field of view, radians.
    center_shift : float
        Horizontal shift of the image centre in normalised device units
        (1 is half the viewport width; positive moves the target right), so
        the character can sit in the middle of the area a side panel leaves.
    """

    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = DEFAULT_YAW
    pitch: float = DEFAULT_PITCH
    distance: float = 4.0
    fov_y: float = np.radians(40.0)
    center_shift: float = 0.0

    def forward(self) -> np.ndarray:
        """Unit viewing direction, shape (3,)."""
        cp = np.cos(self.pitch)
        return np.array([-np.sin(self.yaw) * cp, np.sin(self.pitch), -np.cos(self.yaw) * cp])

    def eye(self) -> np.ndarray:
        """Eye position, shape (3,), metres."""
        return self.target - self.forward() * self.distance

    def view_matrix(self) -> np.ndarray:
        """World to camera, shape (4, 4)."""
        return look_at(self.eye(), self.target, np.array([0.0, 1.0, 0.0]))

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """Camera to clip space for width/height ``aspect``, shape (4, 4)."""
        near = max(self.distance * 0.01, 0.01)
        projection = perspective(self.fov_y, aspect, near, self.distance * 20.0 + 50.0)
        projection[0, 2] = -self.center_shift  # x_ndc += center_shift
        return projection

    def view_projection(self, aspect: float) -> np.ndarray:
        """World to clip space, shape (4, 4)."""
        return self.projection_matrix(aspect) @ self.view_matrix()

    def orbit(self, dx: float, dy: float) -> None:
        """Turn around the target by a mouse drag of (dx, dy) pixels."""
        self.yaw -= dx * ORBIT_RADIANS_PER_PIXEL
        self.pitch = float(np.clip(self.pitch - dy * ORBIT_RADIANS_PER_PIXEL, MIN_PITCH, MAX_PITCH))

    def pan(self, dx: float, dy: float, viewport_height: float) -> None:
        """Slide target and eye so the scene follows a drag of (dx, dy) pixels."""
        view = self.view_matrix()
        metres_per_pixel = 2.0 * self.distance * np.tan(self.fov_y / 2.0) / viewport_height
        self.target = self.target + (-dx * view[0, :3] + dy * view[1, :3]) * metres_per_pixel

    def zoom(self, steps: float, cursor: tuple[float, float], size: tuple[int, int]) -> None:
        """Dolly towards the point under the cursor.

        Parameters
        ----------
        steps : float
            Wheel steps; positive zooms in.
        cursor : tuple of float
            Cursor position in pixels, origin top left.
        size : tuple of int
            Viewport width and height in pixels.
        """
        factor = ZOOM_PER_WHEEL_STEP**steps
        width, height = size
        ndc_x = 2.0 * cursor[0] / width - 1.0 - self.center_shift
        ndc_y = 1.0 - 2.0 * cursor[1] / height
        view = self.view_matrix()
        half_h = np.tan(self.fov_y / 2.0) * self.distance
        under_cursor = (
            self.target
            + view[0, :3] * ndc_x * half_h * width / height
            + view[1, :3] * ndc_y * half_h
        )
        self.target = under_cursor + (self.target - under_cursor) * factor
        self.distance *= factor

    def frame(self, points: np.ndarray) -> None:
        """Aim at and fit a set of points, keeping the viewing angles.

        Parameters
        ----------
        points : ndarray, shape (N, 3)
            Points to keep in view, metres.
        """
        low, high = points.min(axis=0), points.max(axis=0)
        self.target = (low + high) / 2.0
        radius = max(float(np.linalg.norm(high - low)) / 2.0, 0.1)
        self.distance = FRAMING_MARGIN * radius / np.sin(self.fov_y / 2.0)

    def reset(self, points: np.ndarray) -> None:
        """Back to the default viewing angles, framing ``points`` (N, 3)."""
        self.yaw, self.pitch = DEFAULT_YAW, DEFAULT_PITCH
        self.frame(points)

    def project(self, points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        """Pixel positions of world points.

        Parameters
        ----------
        points : ndarray, shape (N, 3)
            Metres.
        size : tuple of int
            Viewport width and height in pixels.

        Returns
        -------
        pixels : ndarray, shape (N, 2)
            x to the right and y down from the top-left corner, pixels.
        """
        width, height = size
        homogeneous = np.c_[points, np.ones(len(points))] @ self.view_projection(width / height).T
        ndc = homogeneous[:, :2] / homogeneous[:, 3:4]
        return np.c_[(ndc[:, 0] + 1.0) * width / 2.0, (1.0 - ndc[:, 1]) * height / 2.0]
