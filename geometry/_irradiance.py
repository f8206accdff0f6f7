"""The irradiance at a point from a uniformly emitting polygon: Lambert's formula.

For a polygon of constant radiance ``L`` above the tangent plane of a receiver at ``x``
with unit normal ``n`` (Lambert 1760, *Photometria*; in this form Arvo 1995, "Applications
of irradiance tensors to the simulation of non-Lambertian phenomena", SIGGRAPH, eq. 3):

    E = L · n · Φ,   Φ = ½ Σ_i θ_i · (a_i × b_i) / |a_i × b_i|,

with ``a_i, b_i`` the unit vectors from ``x`` to the ends of edge ``i`` and ``θ_i`` the
angle between them. A polygon that crosses the tangent plane is first clipped to the
half-space above it (:func:`clip_polygon`), as light from below the horizon does not
reach the receiver. Thesis III's reference for diffuse walls of constant radiance.

Plain NumPy, float64: the clip changes the vertex count, which JAX's static shapes do
not allow; it is a reference, not a kernel.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["clip_polygon", "polygon_irradiance"]

FloatArray = NDArray[np.float64]
#: Edges shorter than this (relative to the distance) contribute nothing (0/0).
DEGENERATE = 1e-300


def clip_polygon(vertices: ArrayLike, origin: ArrayLike, normal: ArrayLike) -> FloatArray:
    """The part of the polygon ``(N, 3)`` in the half-space ``normal · (y − origin) ≥ 0``
    (Sutherland–Hodgman against one plane); ``(M, 3)``, possibly empty."""
    v = np.asarray(vertices, dtype=np.float64)
    o = np.asarray(origin, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    side = (v - o) @ n
    out: list[FloatArray] = []
    for i in range(len(v)):
        j = (i + 1) % len(v)
        if side[i] >= 0:
            out.append(v[i])
        if (side[i] >= 0) != (side[j] >= 0):
            t = side[i] / (side[i] - side[j])
            out.append(v[i] + t * (v[j] - v[i]))
    return np.asarray(out, dtype=np.float64).reshape(-1, 3)


def polygon_irradiance(
    point: ArrayLike, normal: ArrayLike, vertices: ArrayLike, radiance: float = 1.0
) -> float:
    """Irradiance at ``point`` (unit ``normal``) from the planar polygon ``vertices``
    ``(N, 3)`` of uniform ``radiance``; either vertex order (the sign of ``n · Φ`` is the
    polygon's orientation, so its magnitude is taken)."""
    x = np.asarray(point, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    polygon = clip_polygon(vertices, x, n)
    if len(polygon) < 3:
        return 0.0
    directions = polygon - x
    lengths = np.linalg.norm(directions, axis=1)
    if np.any(lengths == 0):
        raise ValueError("the receiving point lies on a vertex of the polygon")
    unit = directions / lengths[:, None]
    total = np.zeros(3)
    for i in range(len(unit)):
        a, b = unit[i], unit[(i + 1) % len(unit)]
        cross = np.cross(a, b)
        norm = np.linalg.norm(cross)
        if norm < DEGENERATE:
            continue
        angle = np.arctan2(norm, np.dot(a, b))
        total += angle * cross / norm
    return float(radiance * abs(0.5 * np.dot(n, total)))
