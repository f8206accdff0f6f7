"""The exact reference ray tracer of a scene (float64, JAX): closest hits with the
radiance there, and any-hit (shadow) queries, over a :class:`~geometry.CompiledScene`.

Two ways to the same float64 hits:

- **direct** (scenes of at most :data:`DIRECT_TRIANGLES` triangles, the rooms of the
  theses): every ray is tested against every primitive (a ``lax.scan`` over the
  triangles, then over the spheres, keeping the closest so far): exact and simple, with
  memory linear in the rays and a cost of rays × primitives.
- **accelerated** (meshes): Embree's BVH (:class:`~geometry.EmbreeTracer`, float32)
  names each ray's closest triangle, and that of two rays beside it (a hundred float32
  units in the last place away: Embree lets some rays through a shared vertex, to what
  lies behind); where the three name triangles that share a vertex, the first and every
  triangle sharing a vertex with it (at most :data:`MAX_NEIGHBOURS`) are tested again in
  float64 and the closest is kept, so a ray that float32 put on the wrong side of a
  shared edge gets the triangle float64 finds; where they disagree, the neighbours of
  all three are; the spheres are tested exactly as in the direct way; a ray whose
  float64 test misses every candidate (or put just inside a silhouette by float32) is
  traced the direct way. The hit, its normal, surface coordinates and radiance are then
  the direct way's, from the same formulas. A triangle float32 misses although float64
  hits it, with no neighbour of Embree's triangles in between, is missed here too: a
  silhouette ray within float32's rounding (about 1e-7 of the scene's size) of an open
  edge, or a crack in a mesh whose triangles are smaller than the shift (about 2e-5 of
  its largest coordinate).

The triangle test is watertight (:mod:`._watertight`: Woop et al.'s, with exact signs,
so no ray slips between two triangles that share an edge or a vertex), the sphere test
that of Haines et al. 2019 (:mod:`._rays`); the barycentric coordinates of the triangle
hit (for its surface coordinates) are Möller–Trumbore's. A ray that starts on a surface
skips it with ``t_min``; a ray through a shared edge takes the triangle float64 puts
nearer, the first in scene order on a tie; a ray in a triangle's plane misses it; a miss
is ``t = +inf``, shape −1 and zero radiance: values, never NaN.
:func:`trace_rays` (the direct way) is safe under ``jit`` and ``vmap``. Rays go in
batches bounded by their work (:data:`BATCH_WORK` ray–primitive tests), so no batch
holds the thread for long: Ctrl-C and SIGTERM are honoured between batches, and each
batch reports the fraction done (:func:`shadefit._progress.fraction`).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax.typing import ArrayLike

from shadefit._progress import fraction
from shadefit.fresnel import float64

from ._patterns import pattern_radiance
from ._rays import _moller_trumbore, intersect_sphere
from ._scene import CompiledScene
from ._watertight import crossing, ray_frames, triangle_planes

__all__ = [
    "BATCH",
    "BATCH_WORK",
    "DIRECT_TRIANGLES",
    "MAX_NEIGHBOURS",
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
#: Rays are traced in batches of at most this many (the last one padded), so one
#: compilation serves every call on a scene and memory stays bounded (about 300 bytes
#: of float64 temporaries per ray).
BATCH = 1 << 16
#: Ray–primitive tests in one batch: a scene of P primitives is traced in batches of
#: the power of two nearest below BATCH_WORK / P rays (at most BATCH, at least
#: MIN_BATCH), about a quarter of a second at the direct way's 30 M tests/s on two cores.
BATCH_WORK = 1 << 23
#: The fewest rays in a batch.
MIN_BATCH = 1 << 8
#: Scenes with more triangles than this are traced the accelerated way (module
#: docstring).
DIRECT_TRIANGLES = 2048
#: Triangles sharing a vertex with Embree's, at most, tested again in float64 (a
#: vertex of more triangles, the pole of a fan, keeps the first in scene order).
MAX_NEIGHBOURS = 64
#: Accelerated scenes kept built (Embree's BVH and the neighbour table), newest last.
_BUILT_SCENES = 4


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
    centre: Array  # (3,): the triangles' bounding box's centre, the origin of the next two
    triangle_corners: Array  # (M, 3, 3): the triangles about the centre (._watertight)
    triangle_planes: Array  # (M, 4): each triangle's plane (n, n · a)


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
    corners = np.asarray(scene.triangles, np.float64).reshape(-1, 3)
    centre = (corners.min(axis=0) + corners.max(axis=0)) / 2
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
        jnp.asarray(centre, jnp.float64),
        jnp.asarray(np.asarray(scene.triangles, np.float64) - centre, jnp.float64),
        jnp.asarray(triangle_planes(scene.triangles, centre), jnp.float64),
    )


def _closest(s: SceneArrays, o: Array, d: Array, t_min: float) -> tuple[Array, Array]:
    """Distance and primitive index (−1: none) of the closest hit of each ray."""
    n = o.shape[0]
    count = s.triangles.shape[0]
    frames = ray_frames(o, d, s.centre)

    def triangle(
        carry: tuple[Array, Array], item: tuple[Array, Array, Array]
    ) -> tuple[tuple[Array, Array], None]:
        best, index = carry
        corners, plane, i = item
        t, meets = crossing(frames, d, corners, plane, t_min)
        closer = meets & (t < best)
        return (jnp.where(closer, t, best), jnp.where(closer, i, index)), None

    carry = (jnp.full(n, jnp.inf, o.dtype), jnp.full(n, -1, jnp.int32))
    carry, _ = jax.lax.scan(
        triangle,
        carry,
        (s.triangle_corners, s.triangle_planes, jnp.arange(count, dtype=jnp.int32)),
    )
    return _closer_spheres(s, o, d, t_min, carry)


def _closer_spheres(
    s: SceneArrays, o: Array, d: Array, t_min: float, carry: tuple[Array, Array]
) -> tuple[Array, Array]:
    """``carry`` (distance, primitive) with every sphere closer than it taken instead
    (primitive M + the sphere's index)."""
    count = s.triangles.shape[0]

    def sphere(
        carry: tuple[Array, Array], item: tuple[Array, Array, Array]
    ) -> tuple[tuple[Array, Array], None]:
        best, index = carry
        centre, radius, i = item
        hit = intersect_sphere(o, d, centre, radius, t_min)
        closer = hit.hit & (hit.t < best)
        return (jnp.where(closer, hit.t, best), jnp.where(closer, count + i, index)), None

    spheres = s.sphere_radius.shape[0]
    if spheres:
        carry, _ = jax.lax.scan(
            sphere, carry, (s.sphere_centre, s.sphere_radius, jnp.arange(spheres, dtype=jnp.int32))
        )
    return carry


def _record(
    s: SceneArrays, o: Array, d: Array, t: Array, primitive: Array, t_min: float
) -> SceneHit:
    """The :class:`SceneHit` of rays whose closest hit is ``t`` on ``primitive``."""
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


_record_jit = jax.jit(_record, static_argnames=("t_min",))


@partial(jax.jit, static_argnames=("t_min",))
def trace_rays(s: SceneArrays, o: Array, d: Array, t_min: float = 0.0) -> SceneHit:
    """Closest hits of rays ``o + t·d`` (``(N, 3)`` JAX arrays) at ``t ≥ t_min``, every
    primitive tested (the direct way): the pure JAX function (jit-compiled, safe under
    ``vmap``) that :func:`trace` batches for the scenes of the theses."""
    t, primitive = _closest(s, o, d, t_min)
    return _record(s, o, d, t, primitive, t_min)


_closest_jit = jax.jit(_closest, static_argnames=("t_min",))


@partial(jax.jit, static_argnames=("t_min",))
def _candidates_closest(
    s: SceneArrays, o: Array, d: Array, candidates: Array, t_min: float
) -> tuple[Array, Array, Array]:
    """The closest hit of each ray among its candidate triangles ``(N, K)`` (−1: none;
    each row in scene order, so a tie keeps the first as the direct way does) and the
    spheres, in float64; and whether a candidate triangle was hit."""
    n = o.shape[0]
    frames = ray_frames(o, d, s.centre)

    def column(carry: tuple[Array, Array], index: Array) -> tuple[tuple[Array, Array], None]:
        best, chosen = carry
        j = jnp.maximum(index, 0)
        t, meets = crossing(frames, d, s.triangle_corners[j], s.triangle_planes[j], t_min)
        closer = (index >= 0) & meets & (t < best)
        return (jnp.where(closer, t, best), jnp.where(closer, index, chosen)), None

    carry = (jnp.full(n, jnp.inf, o.dtype), jnp.full(n, -1, jnp.int32))
    carry, _ = jax.lax.scan(column, carry, candidates.T)
    found = carry[1] >= 0
    t, primitive = _closer_spheres(s, o, d, t_min, carry)
    return t, primitive, found


def _mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser (Steele, Lea and Flood 2014): every bit of ``z`` reaches
    every bit of the result."""
    with np.errstate(over="ignore"):
        z = z + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def vertex_neighbours(triangles: np.ndarray, limit: int = MAX_NEIGHBOURS) -> np.ndarray:
    """For each triangle of a soup ``(M, 3, 3)``, the triangles sharing a vertex with it
    (vertices equal to the bit), itself included, ascending, −1 padded: ``(M, K)``,
    ``K ≤ limit + 1``. A vertex of more than ``limit`` triangles lends its first
    ``limit``; the memory is bounded by 3 M × limit pairs."""
    count = len(triangles)
    # A vertex is named by a hash of its coordinates' bits (−0 as +0): two positions
    # that collide only lend each other's triangles as extra candidates, which the
    # float64 test then rejects.
    corners = np.ascontiguousarray(triangles, np.float64).reshape(-1, 3) + 0.0
    bits = corners.view(np.uint64)
    key = np.zeros(len(bits), np.uint64)
    for axis in range(3):
        key = _mix(key ^ bits[:, axis])
    by_key = np.argsort(key)
    ordered = key[by_key]
    vertex = np.empty(len(key), np.int64)
    vertex[by_key] = np.cumsum(np.concatenate([[True], ordered[1:] != ordered[:-1]])) - 1
    owner = np.repeat(np.arange(count), 3)
    order = np.argsort(vertex, kind="stable")  # each vertex's triangles, in scene order
    counts = np.bincount(vertex)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    per = np.minimum(counts[vertex], limit)
    rows = np.concatenate([np.arange(count), np.repeat(owner, per)])
    within = np.arange(per.sum()) - np.repeat(np.cumsum(per) - per, per)
    cols = np.concatenate([np.arange(count), owner[order][np.repeat(starts[vertex], per) + within]])
    pairs = np.sort(rows.astype(np.int64) * count + cols)  # (a sort: faster than unique's hash)
    pairs = pairs[np.concatenate([[True], pairs[1:] != pairs[:-1]])]
    rows, cols = pairs // count, pairs % count
    width = np.bincount(rows, minlength=count)
    rank = np.arange(len(rows)) - np.repeat(np.cumsum(width) - width, width)
    table = np.full((count, int(min(width.max(), limit + 1))), -1, np.int32)
    keep = rank < table.shape[1]
    table[rows[keep], rank[keep]] = cols[keep]
    return table


class _Built(NamedTuple):
    triangles: Array  # the scene's own array (kept, so its id names it)
    tracer: Any  # EmbreeTracer
    neighbours: np.ndarray  # (M, K) int32
    shift: float  # how far beside each ray the two others go (SHIFT_ULPS)


_BUILT: OrderedDict[int, _Built] = OrderedDict()


def _built(s: SceneArrays) -> _Built:
    """Embree's BVH and the neighbour table of an accelerated scene, built once."""
    entry = _BUILT.get(id(s.triangles))
    if entry is not None and entry.triangles is s.triangles:
        _BUILT.move_to_end(id(s.triangles))
        return entry
    from ._embree import EmbreeTracer

    soup = np.asarray(s.triangles)
    largest = float(np.max(np.abs(soup)))
    shift = SHIFT_ULPS * float(np.spacing(np.float32(max(largest, 1e-30))))
    entry = _Built(s.triangles, EmbreeTracer(soup), vertex_neighbours(soup), shift)
    _BUILT[id(s.triangles)] = entry
    while len(_BUILT) > _BUILT_SCENES:
        _BUILT.popitem(last=False)
    return entry


def accelerated(s: SceneArrays) -> bool:
    """Whether :func:`trace` takes the accelerated way for ``s`` (module docstring)."""
    return int(s.triangles.shape[0]) > DIRECT_TRIANGLES


def _rays_per_batch(primitives: int) -> int:
    rays = BATCH_WORK // max(primitives, 1)
    return int(min(BATCH, max(MIN_BATCH, 1 << max(rays.bit_length() - 1, 0))))


def batch_size(s: SceneArrays) -> int:
    """Rays in one batch of ``s`` (:data:`BATCH_WORK`)."""
    spheres = int(s.sphere_radius.shape[0])
    if accelerated(s):
        return _rays_per_batch(MAX_NEIGHBOURS + 1 + spheres)
    return _rays_per_batch(int(s.triangles.shape[0]) + spheres)


#: The two rays beside each ray that Embree also traces (accelerated way) start this many
#: float32 units in the last place of the scene's largest coordinate from its origin
#: (along two world axes, at least 0.7 of it across the ray): far enough that float32's
#: cracks (a unit or two wide) do not hold all three.
SHIFT_ULPS = 128
#: Rays per padded batch of the second float64 test (accelerated way: the rays whose
#: three Embree hits disagree).
DISAGREEING_BATCH = 1 << 8


def _suggested(built: _Built, o: np.ndarray, d: np.ndarray, t_min: float) -> np.ndarray:
    """Embree's closest triangle ``(N, 3)`` for each ray and for the two rays beside it,
    whose origins are moved :data:`SHIFT_ULPS` along each of the two world axes the ray
    is least aligned with (at least 0.7 of the shift across the ray, and never along one
    line: the ray's largest component is at least 1/√3); −1 where Embree hit nothing.
    The three sets are one Embree call, split over the cores."""
    n = len(o)
    rows = np.arange(n)
    axis = np.argmax(np.abs(d), axis=1)
    origins = np.empty((3, n, 3))
    origins[:] = o
    for k in (1, 2):
        origins[k, rows, (axis + k) % 3] += built.shift
    directions = np.broadcast_to(d, (3, n, 3)).reshape(-1, 3)
    return built.tracer.primitives(origins.reshape(-1, 3), directions, t_min).reshape(3, n).T


def _padded(rows: np.ndarray, size: int, value: float) -> Array:
    """``rows`` padded with ``value`` to ``size`` rows, as a JAX array."""
    return jnp.asarray(np.pad(rows, ((0, size - len(rows)), (0, 0)), constant_values=value))


def _accelerated_closest(
    s: SceneArrays, o: Array, d: Array, valid: int, t_min: float
) -> tuple[Array, Array]:
    """Distance and primitive of each ray's closest hit, the accelerated way, for a
    padded batch whose first ``valid`` rays are real.

    Embree's float32 triangles have cracks where its own test lets a ray through a
    shared edge or vertex (in its robust mode too: measured on an icosphere seen from
    inside), and such a ray hits what lies behind. So Embree also traces two rays beside
    each (:data:`SHIFT_ULPS` away): where the three hit triangles that share a vertex
    (or all miss), the first one's neighbours are the candidates; where they disagree
    (a crack, or a silhouette within the shift), the neighbours of all three are, in a
    second float64 test."""
    built = _built(s)
    size = o.shape[0]
    rays_o, rays_d = np.asarray(o), np.asarray(d)  # gathers in NumPy: no XLA op per shape
    suggested = _suggested(built, rays_o[:valid], rays_d[:valid], t_min)
    main = suggested[:, 0]
    for k in (1, 2):  # where Embree's own ray missed, the first ray beside that hit
        main = np.where(main < 0, suggested[:, k], main)
    hit = np.flatnonzero(main >= 0)
    # Most rays' three hits name one triangle (or miss): only the others are searched.
    same = np.all((suggested == main[:, None]) | (suggested < 0), axis=1)
    check = np.flatnonzero((main >= 0) & ~same)
    near = built.neighbours[main[check]]  # (C, K)
    others = suggested[check]  # (C, 3)
    agree = np.ones(valid, bool)
    agree[check] = np.all(
        (others < 0) | np.any(near[:, None, :] == others[:, :, None], axis=2), axis=1
    )
    candidates = np.full((size, built.neighbours.shape[1]), -1, np.int32)
    candidates[hit] = built.neighbours[main[hit]]  # (H, K)
    t, primitive, found = _candidates_closest(s, o, d, jnp.asarray(candidates), t_min)
    t, primitive, found = np.array(t), np.array(primitive), np.array(found)
    disagree = np.flatnonzero(~agree)
    for start in range(0, len(disagree), DISAGREEING_BATCH):
        rays = disagree[start : start + DISAGREEING_BATCH]
        union = built.neighbours[np.maximum(suggested[rays], 0)]  # (R, 3, K)
        union = np.where((suggested[rays] >= 0)[:, :, None], union, -1).reshape(len(rays), -1)
        union = np.sort(np.where(union < 0, np.iinfo(np.int32).max, union), axis=1)
        union = np.where(union == np.iinfo(np.int32).max, -1, union).astype(np.int32)
        ut, up, uf = _candidates_closest(
            s,
            _padded(rays_o[rays], DISAGREEING_BATCH, 0.0),
            _padded(rays_d[rays], DISAGREEING_BATCH, 0.0),
            _padded(union, DISAGREEING_BATCH, -1),
            t_min,
        )
        t[rays], primitive[rays] = np.asarray(ut)[: len(rays)], np.asarray(up)[: len(rays)]
        found[rays] = np.asarray(uf)[: len(rays)]
    lost = np.flatnonzero(~found[:valid])
    if len(lost):  # float64 hit none of Embree's candidates: every primitive, directly
        direct = _rays_per_batch(int(s.triangles.shape[0] + s.sphere_radius.shape[0]))
        for start in range(0, len(lost), direct):
            rays = lost[start : start + direct]
            lo, ld = _padded(rays_o[rays], direct, 0.0), _padded(rays_d[rays], direct, 0.0)
            lt, lp = _closest_jit(s, lo, ld, t_min)
            t[rays], primitive[rays] = np.asarray(lt)[: len(rays)], np.asarray(lp)[: len(rays)]
    return jnp.asarray(t), jnp.asarray(primitive)


def _rays(origins: ArrayLike, directions: ArrayLike) -> tuple[Array, Array]:
    o = jnp.asarray(origins, jnp.float64).reshape(-1, 3)
    d = jnp.asarray(directions, jnp.float64).reshape(-1, 3)
    o, d = jnp.broadcast_arrays(o, d)
    if o.shape[0] > MAX_TRACE_RAYS:
        raise ValueError(f"{o.shape[0]} rays in one call; at most {MAX_TRACE_RAYS}")
    return o, d


def _batches(o: Array, d: Array, size: int) -> list[tuple[Array, Array, int]]:
    """``(origins, directions, valid)`` in batches of ``size``, the last padded with
    null rays (zero direction: they hit nothing)."""
    out = []
    for start in range(0, max(o.shape[0], 1), size):
        part_o, part_d = o[start : start + size], d[start : start + size]
        valid = part_o.shape[0]
        pad = size - valid
        out.append(
            (jnp.pad(part_o, ((0, pad), (0, 0))), jnp.pad(part_d, ((0, pad), (0, 0))), valid)
        )
    return out


def _traced(
    arrays: SceneArrays,
    o: Array,
    d: Array,
    t_min: float,
    batch: Callable[[Array, Array, int, int], Any],
) -> list[Any]:
    """``batch(origins, directions, valid, start)`` of every batch of the rays (``start``
    the index of its first ray), with the fraction done reported after each."""
    parts = []
    total = int(o.shape[0])
    size = batch_size(arrays)
    for index, (bo, bd, valid) in enumerate(_batches(o, d, size)):
        parts.append(batch(bo, bd, valid, index * size))
        fraction(min(total, (index + 1) * size), total)
    return parts


def trace(
    scene: CompiledScene | SceneArrays,
    origins: ArrayLike,
    directions: ArrayLike,
    t_min: float = 0.0,
) -> SceneHit:
    """Closest hits of rays ``origins + t·directions`` (``(N, 3)`` each, or one of them
    ``(3,)``) at ``t ≥ t_min``, in float64, as NumPy arrays (the direct or the
    accelerated way: module docstring)."""
    with float64():
        arrays = scene if isinstance(scene, SceneArrays) else scene_arrays(scene)
        o, d = _rays(origins, directions)
        fast = accelerated(arrays)

        def batch(bo: Array, bd: Array, valid: int, start: int) -> list[np.ndarray]:
            if fast:
                t, primitive = _accelerated_closest(arrays, bo, bd, valid, float(t_min))
                hit = _record_jit(arrays, bo, bd, t, primitive, float(t_min))
            else:
                hit = trace_rays(arrays, bo, bd, float(t_min))
            return [np.asarray(x)[:valid] for x in hit]

        parts = _traced(arrays, o, d, float(t_min), batch)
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
        size = batch_size(arrays)
        fast = accelerated(arrays)

        def batch(bo: Array, bd: Array, valid: int, start: int) -> np.ndarray:
            part = limit[start : start + valid]
            if fast:
                t, _ = _accelerated_closest(arrays, bo, bd, valid, float(t_min))
                return np.asarray(t)[:valid] < part
            padded = jnp.pad(jnp.asarray(part), (0, size - valid))
            return np.asarray(_occluded(arrays, bo, bd, padded, float(t_min)))[:valid]

        return np.concatenate(_traced(arrays, o, d, float(t_min), batch))
