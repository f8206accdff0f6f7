"""Views of a scene: the camera's pixel rays and a cube map's texel rays, with the
matrices that make the GPU rasterise exactly those rays (pixel ``(i, j)``, row ``j``
counted from the bottom as GL reads it back, is the ray through its centre).

Cube-map faces follow the OpenGL specification (4.6 core, table 8.19): face order +X,
−X, +Y, −Y, +Z, −Z; a direction ``r`` with major axis ``m`` maps to
``s = (sc/|m| + 1)/2, t = (tc/|m| + 1)/2`` with ``(sc, tc)`` = (−z, −y), (z, −y),
(x, z), (x, −z), (x, −y), (−x, −y) for the six faces, and texel row 0 at ``t = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._scene import Camera

__all__ = [
    "CUBE_FACES",
    "CUBE_FACE_BASIS",
    "View",
    "camera_view",
    "cube_directions",
    "cube_views",
    "view_rays",
]

F64 = NDArray[np.float64]
#: Face names, in GL's order.
CUBE_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
#: Per face: the rows mapping a direction to (sc, tc, major axis).
CUBE_FACE_BASIS = np.array(
    [
        [[0, 0, -1], [0, -1, 0], [1, 0, 0]],
        [[0, 0, 1], [0, -1, 0], [-1, 0, 0]],
        [[1, 0, 0], [0, 0, 1], [0, 1, 0]],
        [[1, 0, 0], [0, 0, -1], [0, -1, 0]],
        [[1, 0, 0], [0, -1, 0], [0, 0, 1]],
        [[-1, 0, 0], [0, -1, 0], [0, 0, -1]],
    ],
    dtype=np.float64,
)


@dataclass(frozen=True)
class View:
    """A pinhole view: ``eye``, a 3×3 ``basis`` whose rows map a world direction to
    (x, y, depth) in the image plane at depth 1 (x and y in [−1, 1] over the image),
    and the image size (width, height)."""

    name: str
    eye: F64
    basis: F64
    size: tuple[int, int]

    def _through(self, x: F64, y: F64) -> F64:
        plane = np.stack(np.broadcast_arrays(x[None, :], y[:, None], np.ones((len(y), len(x)))), -1)
        return plane @ np.linalg.inv(self.basis).T

    def directions(self) -> F64:
        """Unnormalised ray directions ``(height, width, 3)`` through each pixel's
        centre, row 0 at the bottom."""
        width, height = self.size
        return self._through(
            2 * (np.arange(width) + 0.5) / width - 1, 2 * (np.arange(height) + 0.5) / height - 1
        )

    def corner_directions(self) -> F64:
        """Directions ``(height + 1, width + 1, 3)`` through the pixels' corners."""
        width, height = self.size
        return self._through(
            2 * np.arange(width + 1) / width - 1, 2 * np.arange(height + 1) / height - 1
        )

    def matrix(self, near: float, far: float) -> F64:
        """The 4×4 view-projection matrix (column vectors) that maps the world onto
        these pixels, depth ``near`` to ``far`` onto [−1, 1]."""
        m = np.zeros((4, 4))
        shift = -self.basis @ self.eye
        m[0, :3], m[0, 3] = self.basis[0], shift[0]
        m[1, :3], m[1, 3] = self.basis[1], shift[1]
        a, b = (far + near) / (far - near), -2 * far * near / (far - near)
        m[2, :3], m[2, 3] = a * self.basis[2], a * shift[2] + b
        m[3, :3], m[3, 3] = self.basis[2], shift[2]
        return m


def camera_view(camera: Camera, size: tuple[int, int] | None = None) -> View:
    """The camera's view at its resolution (or ``size``)."""
    width, height = size or camera.resolution
    right, up, back = camera.basis()
    tan = math.tan(math.radians(camera.fov) / 2)
    basis = np.stack([right / (tan * width / height), up / tan, -back])
    return View("camera", np.asarray(camera.position, np.float64), basis, (width, height))


def cube_views(origin: tuple[float, float, float], size: int) -> list[View]:
    """The six faces of a cube map at ``origin``, ``size`` texels a side."""
    eye = np.asarray(origin, np.float64)
    return [
        View(f"cube{face}", eye, CUBE_FACE_BASIS[i], (size, size))
        for i, face in enumerate(CUBE_FACES)
    ]


def cube_directions(size: int) -> F64:
    """Directions ``(6, size, size, 3)`` through every texel centre (GL's convention)."""
    return np.stack([v.directions() for v in cube_views((0.0, 0.0, 0.0), size)])


def view_rays(view: View) -> tuple[F64, F64]:
    """Origins and unit directions ``(height·width, 3)`` of the pixel-centre rays."""
    d = view.directions().reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.broadcast_to(view.eye, d.shape), d
