"""The exact reference ray tracer of a scene (float64, JAX): closest hits with the
radiance there, and any-hit (shadow) queries, over a :class:`~geometry.CompiledScene`.

Every ray is tested against every primitive (a ``lax.scan`` over the triangles, then
over the spheres, keeping the closest so far): exact and simple, with memory linear in
the rays, and a cost of rays × primitives, so meshes of many thousands of triangles are
for Embree (:class:`~geometry.EmbreeTracer`), not this tracer. The triangle test is
Möller–Trumbore, the sphere test that of Haines et al. 2019 (:mod:`._rays`). A ray that
starts on a surface skips it with ``t_min``; a ray through a shared edge takes the first
triangle in scene order; a ray in a triangle's plane misses it; a miss is ``t = +inf``,
shape −1 and zero radiance: values, never NaN. Safe under ``jit`` and ``vmap``.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax.typing import ArrayLike

from shadefit.fresnel import float64

from ._patterns import pattern_radiance
from ._rays import _moller_trumbore, intersect_sphere
from ._scene import CompiledScene

__all__ = [
    "BATCH",
    "MAX_TRACE_RAYS",
    "SceneArrays",
    "SceneHit",
    "occluded",
    "scene_arrays",
    "trace",
    "trace_rays",
]

#: Rays at most in one call.
MAX_TRACE_RAYS = 1 << 24
#: Rays are traced in batches of this many (the last one padded), so one compilation
#: serves every call on a scene and memory stays bounded (about 300 bytes of float64
#: temporaries per ray).
BATCH = 1 << 16


class SceneArrays(NamedTuple):
    """A compiled scene as JAX arrays (a pytree, so it passes through ``jit``)."""

    triangles: Array  # (M, 3, 3)
    triangle_uvs: Array  # (M, 3, 2)
    triangle_shape: Array  # (M,)
    triangle_facet: Array  # (M,)
    sphere_centre: Array  # (K, 3)
    sphere_radius: Array  # (K,)
    sphere_rotation: Array  # (K, 3, 3)
    sphere_shape: Array  # (K,)
    patterns: Array  # (S, 16)


class SceneHit(NamedTuple):
    """Closest hits of a batch of rays with a scene: JAX arrays from
    :func:`trace_rays`, NumPy arrays from :func:`trace`."""

    t: Any  # (N,): +inf where the ray missed
    point: Any  # (N, 3): zero where it missed
    normal: Any  # (N, 3): the surface's unit normal (out of solids, into the room)
    shape: Any  # (N,) int32: the shape id, −1 where it missed
    primitive: Any  # (N,) int32: triangle index, or M + sphere index; −1 where it missed
    facet: Any  # (N,) int32: the flat piece hit (a rectangle, a mesh triangle, a sphere); −1
    uv: Any  # (N, 2): surface coordinates
    radiance: Any  # (N, 3): the emitted radiance there

    @property
    def hit(self) -> Array:
        return self.shape >= 0


def scene_arrays(scene: CompiledScene) -> SceneArrays:
    """The float64 arrays of ``scene``, made once for many :func:`trace` calls."""
    with float64():
        return _arrays(scene)


def _arrays(scene: CompiledScene) -> SceneArrays:
    if len(scene.triangles) == 0:
        raise ValueError("a compiled scene has triangles (its room's)")
    return SceneArrays(
        jnp.asarray(scene.triangles, jnp.float64),
        jnp.asarray(scene.triangle_uvs, jnp.float64),
        jnp.asarray(scene.triangle_shape, jnp.int32),
        jnp.asarray(scene.triangle_facet, jnp.int32),
        jnp.asarray(scene.sphere_centre, jnp.float64),
        jnp.asarray(scene.sphere_radius, jnp.float64),
        jnp.asarray(scene.sphere_rotation, jnp.float64),
        jnp.asarray(scene.sphere_shape, jnp.int32),
        jnp.asarray(scene.patterns, jnp.float64),
    )


def _closest(s: SceneArrays, o: Array, d: Array, t_min: float) -> tuple[Array, Array]:
    """Distance and primitive index (−1: none) of the closest hit of each ray."""
    n = o.shape[0]
    count = s.triangles.shape[0]

    def triangle(
        carry: tuple[Array, Array], item: tuple[Array, Array]
    ) -> tuple[tuple[Array, Array], None]:
        best, index = carry
        tri, i = item
        t, u, v, crosses = _moller_trumbore(o, d, tri[0], tri[1] - tri[0], tri[2] - tri[0], t_min)
        closer = crosses & (u >= 0) & (v >= 0) & (u + v <= 1) & (t < best)
        return (jnp.where(closer, t, best), jnp.where(closer, i, index)), None

    def sphere(
        carry: tuple[Array, Array], item: tuple[Array, Array, Array]
    ) -> tuple[tuple[Array, Array], None]:
        best, index = carry
        centre, radius, i = item
        hit = intersect_sphere(o, d, centre, radius, t_min)
        closer = hit.hit & (hit.t < best)
        return (jnp.where(closer, hit.t, best), jnp.where(closer, count + i, index)), None

    carry = (jnp.full(n, jnp.inf, o.dtype), jnp.full(n, -1, jnp.int32))
    carry, _ = jax.lax.scan(triangle, carry, (s.triangles, jnp.arange(count, dtype=jnp.int32)))
    spheres = s.sphere_radius.shape[0]
    if spheres:
        carry, _ = jax.lax.scan(
            sphere, carry, (s.sphere_centre, s.sphere_radius, jnp.arange(spheres, dtype=jnp.int32))
        )
    return carry


@partial(jax.jit, static_argnames=("t_min",))
def trace_rays(s: SceneArrays, o: Array, d: Array, t_min: float = 0.0) -> SceneHit:
    """Closest hits of rays ``o + t·d`` (``(N, 3)`` JAX arrays) at ``t ≥ t_min``: the
    pure JAX function (jit-compiled, safe under ``vmap``) that :func:`trace` batches."""
    t, primitive = _closest(s, o, d, t_min)
    hit = primitive >= 0
    count = s.triangles.shape[0]
    point = o + jnp.where(hit, t, 0.0)[:, None] * d
    on_triangle = hit & (primitive < count)
    # The winning triangle again, for its barycentrics, normal and surface coordinates
    # (a scene always has triangles: its room's).
    j = jnp.clip(primitive, 0, count - 1)
    tri = s.triangles[j]
    edge_u, edge_v = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    _, u, v, _ = _moller_trumbore(o, d, tri[:, 0], edge_u, edge_v, t_min)
    n_tri = jnp.cross(edge_u, edge_v)
    n_tri = n_tri / jnp.maximum(jnp.linalg.norm(n_tri, axis=-1, keepdims=True), 1e-300)
    tuv = s.triangle_uvs[j]
    uv_tri = (1 - u - v)[:, None] * tuv[:, 0] + u[:, None] * tuv[:, 1] + v[:, None] * tuv[:, 2]
    shape_tri, facet_tri = s.triangle_shape[j], s.triangle_facet[j]
    spheres = s.sphere_radius.shape[0]
    if spheres:
        k = jnp.clip(primitive - count, 0, spheres - 1)
        centre, radius = s.sphere_centre[k], s.sphere_radius[k]
        n_sph = (point - centre) / radius[:, None]
        local = jnp.einsum("nij,nj->ni", s.sphere_rotation[k], n_sph)
        longitude = jnp.mod(jnp.arctan2(local[:, 0], local[:, 2]), 2 * jnp.pi)
        latitude = jnp.arccos(jnp.clip(-local[:, 1], -1.0, 1.0))
        uv_sph = jnp.stack([longitude, latitude], axis=-1) * radius[:, None]
        shape_sph = s.sphere_shape[k]
    else:
        n_sph, uv_sph, shape_sph = jnp.zeros_like(point), jnp.zeros((len(t), 2)), shape_tri
    normal = jnp.where(on_triangle[:, None], n_tri, n_sph)
    uv = jnp.where(on_triangle[:, None], uv_tri, uv_sph)
    shape = jnp.where(hit, jnp.where(on_triangle, shape_tri, shape_sph), -1)
    radiance = pattern_radiance(s.patterns[jnp.maximum(shape, 0)], point, uv)
    zero = ~hit[:, None]
    return SceneHit(
        t=t,
        point=jnp.where(zero, 0.0, point),
        normal=jnp.where(zero, 0.0, normal),
        shape=shape.astype(jnp.int32),
        primitive=primitive,
        facet=jnp.where(hit, jnp.where(on_triangle, facet_tri, primitive), -1),
        uv=jnp.where(zero, 0.0, uv),
        radiance=jnp.where(zero, 0.0, radiance),
    )


def _rays(origins: ArrayLike, directions: ArrayLike) -> tuple[Array, Array]:
    o = jnp.asarray(origins, jnp.float64).reshape(-1, 3)
    d = jnp.asarray(directions, jnp.float64).reshape(-1, 3)
    o, d = jnp.broadcast_arrays(o, d)
    if o.shape[0] > MAX_TRACE_RAYS:
        raise ValueError(f"{o.shape[0]} rays in one call; at most {MAX_TRACE_RAYS}")
    return o, d


def _batches(o: Array, d: Array) -> list[tuple[Array, Array, int]]:
    """``(origins, directions, valid)`` in batches of :data:`BATCH`, the last padded
    with null rays (zero direction: they hit nothing)."""
    out = []
    for start in range(0, max(o.shape[0], 1), BATCH):
        part_o, part_d = o[start : start + BATCH], d[start : start + BATCH]
        valid = part_o.shape[0]
        pad = BATCH - valid
        out.append(
            (jnp.pad(part_o, ((0, pad), (0, 0))), jnp.pad(part_d, ((0, pad), (0, 0))), valid)
        )
    return out


def trace(
    scene: CompiledScene | SceneArrays,
    origins: ArrayLike,
    directions: ArrayLike,
    t_min: float = 0.0,
) -> SceneHit:
    """Closest hits of rays ``origins + t·directions`` (``(N, 3)`` each, or one of them
    ``(3,)``) at ``t ≥ t_min``, in float64, as NumPy arrays."""
    with float64():
        arrays = scene if isinstance(scene, SceneArrays) else scene_arrays(scene)
        o, d = _rays(origins, directions)
        parts = [
            [np.asarray(x)[:valid] for x in trace_rays(arrays, bo, bd, float(t_min))]
            for bo, bd, valid in _batches(o, d)
        ]
        return SceneHit(*(np.concatenate(column) for column in zip(*parts, strict=True)))


def trace_each(
    scene: CompiledScene | SceneArrays, origin: ArrayLike, directions: Sequence[ArrayLike]
) -> list[SceneHit]:
    """Rays from one ``origin`` along each array of ``directions`` (any shape ``(..., 3)``,
    normalised here, so ``t`` is a distance), traced in one batch and split back: one
    :class:`SceneHit` of flat arrays per array."""
    flat = [np.asarray(d, np.float64).reshape(-1, 3) for d in directions]
    d = np.concatenate(flat)
    hit = trace(scene, origin, d / np.linalg.norm(d, axis=1, keepdims=True))
    out, start = [], 0
    for part in flat:
        out.append(SceneHit(*(x[start : start + len(part)] for x in hit)))
        start += len(part)
    return out


@partial(jax.jit, static_argnames=("t_min",))
def _occluded(s: SceneArrays, o: Array, d: Array, t_max: Array, t_min: float) -> Array:
    t, _ = _closest(s, o, d, t_min)
    return t < t_max


def occluded(
    scene: CompiledScene | SceneArrays,
    origins: ArrayLike,
    directions: ArrayLike,
    t_max: ArrayLike,
    t_min: float = 0.0,
) -> np.ndarray:
    """Whether anything lies on each ray at ``t_min ≤ t < t_max`` (shadow rays)."""
    with float64():
        arrays = scene if isinstance(scene, SceneArrays) else scene_arrays(scene)
        o, d = _rays(origins, directions)
        limit = np.broadcast_to(np.asarray(t_max, np.float64), o.shape[:1])
        parts = []
        for index, (bo, bd, valid) in enumerate(_batches(o, d)):
            part = limit[index * BATCH : index * BATCH + valid]
            padded = jnp.pad(jnp.asarray(part), (0, BATCH - valid))
            parts.append(np.asarray(_occluded(arrays, bo, bd, padded, float(t_min)))[:valid])
        return np.concatenate(parts)
