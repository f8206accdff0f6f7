"""The reference tracer's ray–triangle test, watertight in float64: no ray passes between
two triangles that share an edge or a vertex.

The test is that of Woop, Benthin and Wald 2013 ("Watertight ray/triangle intersection",
JCGT 2(1)), with its signs exact. Each ray gets a projection along itself onto a plane
(the axis ``z`` where ``|d|`` is largest, sheared: ``x' = x − (d_x / d_z) z``,
``y' = y − (d_y / d_z) z``, so the ray is the origin ``(0, 0)``); a corner ``v`` of a
triangle goes to ``(x', y')`` of ``v − o``, computed from that corner alone, by the same
operations wherever it is a corner. The ray meets the triangle ``a b c`` where the three
edge functions ``U = b' × c'``, ``V = c' × a'``, ``W = a' × b'`` (2-D cross products of
the projected corners) are all ≥ 0 or all ≤ 0 and not all zero (two-sided; a ray in the
triangle's plane has three zero functions and misses it), at
``t = (n · a − n · o) / (n · d)`` on its plane (``n`` the normal).

Watertight, because each edge function's **sign is exact** for the projected corners as
they were rounded: ``sign(p − q)`` for the rounded products ``p = fl(b'_x c'_y)`` and
``q = fl(b'_y c'_x)`` where they differ (rounding is monotonic, so ``p > q`` only where
the exact products are in that order), and where they are equal the sign of the
difference of their rounding errors, each exact (Dekker 1971, "A floating-point technique
for extending the available precision", Numer. Math. 18, with Veltkamp's split). The
signs then describe one real configuration of points in the plane, so a ray through an
edge is inside one of its two triangles (both, on it), and a ray through a vertex inside
one triangle of its fan; Woop et al. reach the same with float32 corners and a fall-back
to double products. It needs shared corners equal to the bit, which
:meth:`~geometry.SceneGeometry.compile` ensures for the room, boxes and meshes.
Möller–Trumbore (:mod:`._rays`), which rounds ``u`` and ``v`` per triangle, lets some of
those rays through (a zero-radiance texel in a reference).

The error terms are computed for every ray and triangle, fused with the rest (about a
tenth of the test's time, measured). Each corner's and edge's numbers are separate
arrays, not slices of one, and nothing is reduced over an axis, so XLA fuses the whole
test into the scan's loop: about 1.45× Möller–Trumbore's rays/s on the default room as
the tracer wrote it before (a first version with slices, gathers, reductions and the
error terms behind a ``lax.cond`` had half of them; docs/performance.md). Coordinates
are taken about the scene's centre. Exactness holds while the products neither overflow
nor fall below float64's normal range: corners and origins within about 1e150 of the
centre and apart by more than about 1e-150 (any scene in metres).
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array
from numpy.typing import NDArray

from ._rays import _dot

__all__ = ["RayFrames", "crossing", "orientation", "ray_frames", "triangle_planes"]

#: Veltkamp's splitter for float64, 2^27 + 1: ``x`` into two halves of 26 bits.
SPLITTER = 134217729.0


class RayFrames(NamedTuple):
    """Per ray ``(N, 3)`` each: its origin about the centre and the two rows of its
    projection (:func:`ray_frames`)."""

    origin: Array
    across: Array
    up: Array


def ray_frames(o: Array, d: Array, centre: Array) -> RayFrames:
    """The projection of each ray ``(N, 3)`` (module docstring): rows ``e_x − s_x e_z``
    and ``e_y − s_y e_z`` as 3-vectors with one exact zero and one exact one, so that a
    dot product with them is the shear."""
    z = jnp.argmax(jnp.abs(d), axis=-1)
    x, y = (z + 1) % 3, (z + 2) % 3
    axes = jnp.arange(3)
    dz = jnp.take_along_axis(d, z[:, None], axis=-1)
    dz = jnp.where(dz == 0, 1.0, dz)  # a null ray: any frame (its plane test fails)

    def row(k: Array) -> Array:
        shear = jnp.take_along_axis(d, k[:, None], axis=-1) / dz
        return jnp.where(axes == k[:, None], 1.0, jnp.where(axes == z[:, None], -shear, 0.0))

    return RayFrames(o - centre, row(x), row(y))


def triangle_planes(triangles: NDArray[np.float64], centre: NDArray[np.float64]) -> NDArray:
    """``(M, 4)``: each triangle's plane ``(n, n · a)`` about ``centre``, ``n`` the
    unnormalised normal ``(b − a) × (c − a)``."""
    p = np.asarray(triangles, np.float64) - np.asarray(centre, np.float64)
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return np.concatenate([normal, np.sum(normal * p[:, 0], axis=-1, keepdims=True)], axis=-1)


def _split(x: Array) -> tuple[Array, Array]:
    c = SPLITTER * x
    high = c - (c - x)
    return high, x - high


def _product_error(a: Array, b: Array, p: Array) -> Array:
    """``a·b − p`` exactly, for ``p`` the rounded ``a·b`` (Dekker's product)."""
    ah, al = _split(a)
    bh, bl = _split(b)
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


def orientation(bx: Array, by: Array, cx: Array, cy: Array) -> Array:
    """A number with the exact sign of ``bx·cy − by·cx`` (which side of the line from the
    origin through ``c`` the point ``b`` lies on, in the plane): the rounded products'
    difference where they differ, else the difference of their rounding errors."""
    p, q = bx * cy, by * cx
    return jnp.where(p != q, p - q, _product_error(bx, cy, p) - _product_error(by, cx, q))


def crossing(
    frames: RayFrames, d: Array, corners: Array, plane: Array, t_min: float
) -> tuple[Array, Array]:
    """``t`` of each ray ``o + t·d`` on a triangle's plane, and whether it meets the
    triangle at ``t ≥ t_min``: ``corners`` ``(3, 3)`` about the centre and ``plane``
    ``(4,)`` of one triangle for every ray, or ``(N, 3, 3)`` and ``(N, 4)``, one per ray."""
    xs = [_dot(corners[..., k, :] - frames.origin, frames.across) for k in range(3)]
    ys = [_dot(corners[..., k, :] - frames.origin, frames.up) for k in range(3)]
    values = [
        orientation(xs[(k + 1) % 3], ys[(k + 1) % 3], xs[(k + 2) % 3], ys[(k + 2) % 3])
        for k in range(3)  # edge k runs from corner k + 1 to corner k + 2
    ]
    above = (values[0] >= 0) & (values[1] >= 0) & (values[2] >= 0)
    below = (values[0] <= 0) & (values[1] <= 0) & (values[2] <= 0)
    towards = _dot(plane[..., :3], d)
    meets = (above ^ below) & (towards != 0)  # both: three zeros, a ray in the plane
    t = (plane[..., 3] - _dot(plane[..., :3], frames.origin)) / jnp.where(meets, towards, 1.0)
    return t, meets & (t >= t_min)
