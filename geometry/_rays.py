"""Exact closest hits of rays with the shapes of a scene, batched, in JAX.

Every function takes rays ``origin, direction`` (``(..., 3)``; the direction need not be
unit, ``t`` is in its units) and a shape, broadcasts them, and returns a :class:`Hit`:
the distance ``t`` along the ray (``+inf`` for a miss: a value, never NaN), whether it
hit, the shape's outward unit normal there, and surface coordinates ``(u, v)``. Hits
closer than ``t_min`` are ignored, so a ray leaving a surface does not hit it again.
Every function is safe under ``jit``, ``vmap`` and float64 (``fresnel.float64``).

- sphere: the quadratic in the form of Haines, Günther and Akenine-Möller 2019 ("Precision
  improvements for ray/sphere intersection", Ray Tracing Gems ch. 7): the discriminant
  from the ray's closest approach, the two roots from Vieta, so neither cancels;
- axis-aligned box: the slab method (Kay and Kajiya 1986), with rays parallel to a slab
  decided by where their origin lies, not by ``0 · inf``; a ray from inside (a camera in
  the room) hits the far side;
- parallelogram (quad) and triangle: Möller and Trumbore 1997 ("Fast, minimum storage
  ray-triangle intersection", J. Graphics Tools 2(1)), two-sided; a ray in the plane
  misses.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
from jax import Array
from jax.typing import ArrayLike

__all__ = [
    "MISS",
    "Hit",
    "intersect_box",
    "intersect_quad",
    "intersect_sphere",
    "intersect_triangle",
]

#: The distance of a miss.
MISS = float("inf")


class Hit(NamedTuple):
    """Closest hits of a batch of rays with one shape."""

    t: Array  # (...,): distance along the ray, +inf where it missed
    hit: Array  # (...,) bool
    normal: Array  # (..., 3): the shape's outward unit normal (zero where it missed)
    uv: Array  # (..., 2): surface coordinates (see each function; zero where it missed)


def _dot(a: Array, b: Array) -> Array:
    """``a · b`` over the last axis (length 3), written out so that XLA fuses it with
    its producers (a reduction would materialise ``a * b``; see _solid_angle.py)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _finish(t: Array, hit: Array, normal: Array, uv: Array) -> Hit:
    return Hit(
        jnp.where(hit, t, MISS),
        hit,
        jnp.where(hit[..., None], normal, 0.0),
        jnp.where(hit[..., None], uv, 0.0),
    )


def intersect_sphere(
    origin: ArrayLike,
    direction: ArrayLike,
    centre: ArrayLike,
    radius: ArrayLike,
    t_min: float = 0.0,
) -> Hit:
    """Rays against the sphere ``|p − centre| = radius``; ``uv`` are the scene's surface
    coordinates of a sphere (docs/scenes.md), here with the world's axes: (longitude
    about +y, from +z towards +x, in [0, 2π); latitude from −y, in [0, π]) times the
    radius, in metres. The scene tracer computes the same in each sphere's own frame."""
    o, d = jnp.asarray(origin), jnp.asarray(direction)
    c, r = jnp.asarray(centre), jnp.asarray(radius)
    length = jnp.linalg.norm(d, axis=-1)
    unit = d / jnp.where(length > 0, length, 1.0)[..., None]
    f = o - c
    b = -_dot(f, unit)  # distance (in unit steps) to the closest approach
    closest = f + b[..., None] * unit
    discriminant = r * r - _dot(closest, closest)
    root = jnp.sqrt(jnp.maximum(discriminant, 0.0))
    q = b + jnp.where(b >= 0, root, -root)
    far_or_near = q
    other = jnp.where(q != 0, (_dot(f, f) - r * r) / jnp.where(q != 0, q, 1.0), 0.0)
    t0, t1 = jnp.minimum(far_or_near, other), jnp.maximum(far_or_near, other)
    t_unit = jnp.where(t0 >= t_min * length, t0, t1)
    real = (discriminant >= 0) & (length > 0)
    hit = real & (t_unit >= t_min * length)
    t = t_unit / jnp.where(length > 0, length, 1.0)
    point = o + t[..., None] * d
    normal = (point - c) / jnp.where(r > 0, r, 1.0)[..., None]
    longitude = jnp.mod(jnp.arctan2(normal[..., 0], normal[..., 2]), 2 * jnp.pi)
    latitude = jnp.arccos(jnp.clip(-normal[..., 1], -1.0, 1.0))
    uv = jnp.stack([longitude, latitude], axis=-1) * r[..., None]
    return _finish(t, hit & (r > 0), normal, uv)


def intersect_box(
    origin: ArrayLike, direction: ArrayLike, low: ArrayLike, high: ArrayLike, t_min: float = 0.0
) -> Hit:
    """Rays against the axis-aligned box ``[low, high]`` (its surface: from inside, the
    far face); ``uv`` spans the face that was hit, in the order of its two other axes."""
    o, d = jnp.asarray(origin), jnp.asarray(direction)
    lo, hi = jnp.asarray(low), jnp.asarray(high)
    parallel = d == 0
    safe = jnp.where(parallel, 1.0, d)
    t_a, t_b = (lo - o) / safe, (hi - o) / safe
    inside_slab = (o >= lo) & (o <= hi)
    near = jnp.where(parallel, jnp.where(inside_slab, -jnp.inf, jnp.inf), jnp.minimum(t_a, t_b))
    far = jnp.where(parallel, jnp.where(inside_slab, jnp.inf, -jnp.inf), jnp.maximum(t_a, t_b))
    t_near, t_far = jnp.max(near, axis=-1), jnp.min(far, axis=-1)
    entering = t_near >= t_min
    t = jnp.where(entering, t_near, t_far)
    hit = (t_near <= t_far) & (t >= t_min) & jnp.isfinite(t)
    axis = jnp.where(entering, jnp.argmax(near, axis=-1), jnp.argmin(far, axis=-1))
    one_hot = jnp.arange(3) == axis[..., None]
    point = o + jnp.where(jnp.isfinite(t), t, 0.0)[..., None] * d
    centre = (lo + hi) / 2
    sign = jnp.where(point - centre >= 0, 1.0, -1.0)
    normal = jnp.where(one_hot, sign, 0.0)
    extent = jnp.where(hi > lo, hi - lo, 1.0)
    local = (point - lo) / extent
    others = jnp.stack([(axis + 1) % 3, (axis + 2) % 3], axis=-1)
    uv = jnp.clip(jnp.take_along_axis(local, jnp.sort(others, axis=-1), axis=-1), 0.0, 1.0)
    return _finish(t, hit, normal, uv)


def _moller_trumbore(
    o: Array, d: Array, corner: Array, edge_u: Array, edge_v: Array, t_min: float
) -> tuple[Array, Array, Array, Array]:
    """``t, u, v`` of the ray in the plane ``corner + u·edge_u + v·edge_v`` and whether
    the ray crosses that plane at ``t ≥ t_min``."""
    p = jnp.cross(d, edge_v)
    determinant = _dot(edge_u, p)
    crosses = determinant != 0
    inverse = 1.0 / jnp.where(crosses, determinant, 1.0)
    s = o - corner
    u = _dot(s, p) * inverse
    q = jnp.cross(s, edge_u)
    v = _dot(d, q) * inverse
    t = _dot(edge_v, q) * inverse
    return t, u, v, crosses & (t >= t_min)


def _face_normal(edge_u: Array, edge_v: Array) -> Array:
    n = jnp.cross(edge_u, edge_v)
    length = jnp.linalg.norm(n, axis=-1)
    return n / jnp.where(length > 0, length, 1.0)[..., None]


def intersect_quad(
    origin: ArrayLike,
    direction: ArrayLike,
    corner: ArrayLike,
    edge_u: ArrayLike,
    edge_v: ArrayLike,
    t_min: float = 0.0,
) -> Hit:
    """Rays against the parallelogram ``corner + u·edge_u + v·edge_v``, ``u, v ∈ [0, 1]``
    (a rectangle when the edges are perpendicular); normal ``edge_u × edge_v``."""
    o, d = jnp.asarray(origin), jnp.asarray(direction)
    c, eu, ev = jnp.asarray(corner), jnp.asarray(edge_u), jnp.asarray(edge_v)
    t, u, v, crosses = _moller_trumbore(o, d, c, eu, ev, t_min)
    hit = crosses & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
    normal = jnp.broadcast_to(_face_normal(eu, ev), jnp.broadcast_shapes(o.shape, d.shape, c.shape))
    return _finish(t, hit, normal, jnp.stack([u, v], axis=-1))


def intersect_triangle(
    origin: ArrayLike,
    direction: ArrayLike,
    a: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    t_min: float = 0.0,
) -> Hit:
    """Rays against the triangle ``a b c``; ``uv`` are the barycentric weights of ``b``
    and ``c``; normal ``(b − a) × (c − a)``."""
    o, d = jnp.asarray(origin), jnp.asarray(direction)
    pa, pb, pc = jnp.asarray(a), jnp.asarray(b), jnp.asarray(c)
    eu, ev = pb - pa, pc - pa
    t, u, v, crosses = _moller_trumbore(o, d, pa, eu, ev, t_min)
    hit = crosses & (u >= 0) & (v >= 0) & (u + v <= 1)
    normal = jnp.broadcast_to(
        _face_normal(eu, ev), jnp.broadcast_shapes(o.shape, d.shape, pa.shape)
    )
    return _finish(t, hit, normal, jnp.stack([u, v], axis=-1))
