"""What a clustered localized cube map is made of (DESIGN.md "III."): per texel, the
radiance, the world point and normal that the reference point ``o`` sees through it, and
the texel's exact solid angle seen from ``o``.

The solid angle of a texel is face-independent: the texel ``[x0, x1] × [y0, y1]`` of the
face plane at distance 1 subtends ``A(x1, y1) − A(x0, y1) − A(x1, y0) + A(x0, y0)`` with
``A(x, y) = atan2(x·y, sqrt(x² + y² + 1))`` (the solid angle of the rectangle from the
face centre to ``(x, y)``; e.g. Driscoll 2012, "Cubemap texel solid angle", and the
rectangle case of Van Oosterom and Strackee 1983). The six faces sum to 4π.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from shadefit import geometry

__all__ = ["CubeTexels", "box_texels", "cube_texels", "texel_solid_angles"]

#: The subpackages whose code computes clustering's sums and references (the keys of
#: :func:`shadefit.data.memo.memoised`).
CLUSTERING_CODE = ("clustering", "geometry", "fresnel")

F64 = NDArray[np.float64]


class CubeTexels(NamedTuple):
    """A cube map seen from ``origin``: ``(6, n, n, ...)`` in GL's face order, texel row 0
    at ``t = 0``. ``seen`` is False where the texel sees nothing (radiance 0)."""

    origin: F64  # (3,)
    radiance: F64  # (6, n, n, 3)
    position: F64  # (6, n, n, 3) world point seen through the texel centre
    normal: F64  # (6, n, n, 3) unit surface normal there
    seen: NDArray[np.bool_]  # (6, n, n)

    @property
    def size(self) -> int:
        return int(self.radiance.shape[1])


def _corner_area(x: F64, y: F64) -> F64:
    return np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))


def texel_solid_angles(size: int) -> F64:
    """Solid angles ``(size, size)`` of one face's texels seen from the cube's centre
    (the same on every face); they sum to 4π/6."""
    if size < 1:
        raise ValueError(f"a cube face has at least one texel a side, got {size}")
    edges = 2.0 * np.arange(size + 1) / size - 1.0
    a = _corner_area(edges[None, :], edges[:, None])  # [row (y), column (x)]
    return a[1:, 1:] - a[:-1, 1:] - a[1:, :-1] + a[:-1, :-1]


def cube_texels(faces: Sequence[geometry.Images], origin: Sequence[float]) -> CubeTexels:
    """The texels of six faces traced or rasterised from ``origin``
    (:func:`geometry.traced_set` or :func:`geometry.gpu_set` of a ``cube:POINT`` view)."""
    if len(faces) != 6:
        raise ValueError(f"a cube map has six faces, got {len(faces)}")
    seen = np.stack([np.isfinite(f.distance) & (f.shape >= 0) for f in faces])
    radiance = np.where(seen[..., None], np.stack([f.radiance for f in faces]), 0.0)
    o = np.asarray(origin, np.float64)
    position = np.where(seen[..., None], np.stack([f.position for f in faces]), o)
    normal = np.stack([f.normal for f in faces]).astype(np.float64)
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    normal = np.where(length > 0, normal / np.where(length > 0, length, 1.0), 0.0)
    return CubeTexels(o, radiance.astype(np.float64), position.astype(np.float64), normal, seen)


def box_texels(half: float, radiance: Sequence[Sequence[float]], size: int) -> CubeTexels:
    """The cube map at the centre of the box ``[−half, half]³`` whose six walls (GL's
    face order +x, −x, +y, −y, +z, −z) emit the constant ``radiance`` ``(6, 3)``: the
    prototype's scene, where every face of the map is one whole wall."""
    if not half > 0:
        raise ValueError(f"the box's half side must be positive, got {half}")
    values = np.asarray(radiance, np.float64)
    if values.shape != (6, 3):
        raise ValueError(f"six walls' RGB radiance (6, 3) expected, got {values.shape}")
    d = geometry.cube_directions(size)
    axis = np.abs(d).max(axis=-1, keepdims=True)
    position = half * d / axis
    normal = np.zeros_like(d)
    for face in range(6):
        normal[face, ..., face // 2] = 1.0 if face % 2 else -1.0  # facing the centre
    rgb = np.broadcast_to(values[:, None, None, :], d.shape).copy()
    return CubeTexels(np.zeros(3), rgb, position, normal, np.ones(d.shape[:3], bool))
