"""References for thesis III, independent of the clustering (DESIGN.md "III."):

- :func:`texel_reference`: the same integral over every full-resolution texel, each the
  planar quad its four corner rays from ``o`` cut from the plane of the surface seen
  through it, weighed by its exact solid angle from ``x`` (Van Oosterom and Strackee,
  :func:`geometry.quad_solid_angle`). Visibility from ``x`` is ignored, as the method
  ignores it: this isolates what clustering loses.
- :func:`traced_irradiance`: the irradiance with visibility, from a cube map traced at
  ``x`` itself (the tracer sees what ``x`` sees, including what ``o`` cannot): what the
  method cannot see.
- :func:`box_irradiance`: for walls of constant radiance, Lambert's closed-form polygon
  irradiance (:func:`geometry.polygon_irradiance`), which needs no cube map at all.
- :func:`sh_irradiance`: the baseline from practice, the non-localized irradiance of
  nine spherical harmonics (Ramamoorthi and Hanrahan 2001, "An efficient representation
  for irradiance environment maps", eqs. 7–8 and 10).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from numpy.typing import ArrayLike, NDArray

from shadefit import geometry
from shadefit._progress import fraction
from shadefit.data.memo import memoised
from shadefit.fresnel import float64

from ._cube import CLUSTERING_CODE, CubeTexels, texel_solid_angles
from ._estimates import FresnelTable
from ._knobs import MAX_REFERENCE_SIZE
from ._lobes import Lobe, kind_weights, spread
from ._tiles import behind, kd_order, tiles

__all__ = [
    "MAX_REFERENCE_SIZE",
    "MAX_TRACED_POINTS",
    "box_irradiance",
    "sh_irradiance",
    "texel_quads",
    "texel_reference",
    "traced_irradiance",
]

F64 = NDArray[np.float64]
#: Shaded points per jitted batch of the texel reference.
REFERENCE_CHUNK = 16
#: Tiles (:data:`._tiles.TILE` quads each) per jitted batch: a point batch's tiles are
#: split into batches of these sizes, the last padded, so that every sum of one lobe
#: kind, whatever its count, runs one of three compiled programs (before batches of a
#: fixed size, each count was its own: 17 compilations of 0.3–0.9 s in a cold run of the
#: default scene).
TILE_BATCHES = (16, 64, 256)
#: The share of a batch that may be padding rather than split what is left in two.
BATCH_WASTE = 0.25
#: A corner ray this close to parallel to its texel's plane is cut at the centre's distance.
PARALLEL = 1e-9
#: Shaded points one traced reference may cover (each traces 6 · size² rays).
MAX_TRACED_POINTS = 4096
#: The traced reference starts its rays this far (metres) along the normal.
TRACE_OFFSET = 1e-6


def texel_quads(texels: CubeTexels) -> F64:
    """Corners ``(6n², 4, 3)`` of every texel's world quad: the corner rays from ``o``
    cut by the plane through the texel's point with its normal (texels that see
    nothing: a zero quad)."""
    n = texels.size
    o = texels.origin
    corners = np.stack([v.corner_directions() for v in geometry.cube_views((0.0, 0.0, 0.0), n)])
    quads = np.stack(
        [corners[:, :-1, :-1], corners[:, :-1, 1:], corners[:, 1:, 1:], corners[:, 1:, :-1]], 3
    )  # (6, n, n, 4, 3)
    p = texels.position[..., None, :]
    normal = texels.normal[..., None, :]
    along = np.sum(normal * quads, axis=-1)
    distance = np.sum(normal * (p - o), axis=-1)
    centre = np.linalg.norm(texels.position - o, axis=-1)[..., None] / np.linalg.norm(
        quads, axis=-1
    )
    scale = np.where(
        np.abs(along) > PARALLEL, distance / np.where(np.abs(along) > PARALLEL, along, 1.0), centre
    )
    scale = np.where(scale > 0, scale, centre)
    world = o + scale[..., None] * quads
    world = np.where(texels.seen[..., None, None], world, o)
    return world.reshape(-1, 4, 3)


def _lerp(table: Array, index: Array, t: Array) -> Array:
    """``table`` interpolated between ``index`` and ``index + 1`` (both in bounds)."""
    low = table.at[index].get(mode="promise_in_bounds")
    high = table.at[index + 1].get(mode="promise_in_bounds")
    return low * (1.0 - t) + high * t


@partial(jax.jit, static_argnames=("kind",))
def _texel_sum(
    kind: str,
    parameter: Array,
    widen: Array,
    quads: Array,
    centres: Array,
    radiance: Array,
    points: Array,
    fresnel: FresnelTable | None,
    total: Array,
) -> Array:
    """``total`` plus the sum over the quads ``(K, 4, 3)`` (``centres`` ``(K, 3)``,
    ``radiance`` ``(K, 3)``) at the ``points`` ``(N, 9)``: each point, normal and view."""
    x, normal, view = points[:, 0:3], points[:, 3:6], points[:, 6:9]
    p = x[:, None, :]
    omega = jnp.abs(
        geometry.quad_solid_angle(
            p, quads[None, :, 0], quads[None, :, 1], quads[None, :, 2], quads[None, :, 3]
        )
    )  # (N, K)
    # The direction to each texel's centre one component at a time: as an (N, K, 3)
    # difference XLA materialised it in every batch (a tenth of the diffuse sums' time).
    centre = [centres[None, :, i] - x[:, None, i] for i in range(3)]
    length = jnp.sqrt(centre[0] * centre[0] + centre[1] * centre[1] + centre[2] * centre[2])
    safe = jnp.where(length > 0, length, 1.0)
    direction = (centre[0] / safe, centre[1] / safe, centre[2] / safe)
    weight, cos = kind_weights(kind, parameter, normal, view, direction, omega, widen)
    if fresnel is None:
        return total + jnp.einsum("nk,kc->nc", weight, radiance)
    # fresnel_rgb per channel, each interpolated and summed in one fused loop (the
    # (N, K, 3) table lookup of fresnel_rgb materialised: 2.6 times slower, measured).
    rgb = jnp.asarray(fresnel.rgb)
    last = rgb.shape[0] - 1
    position = jnp.clip(cos, 0.0, 1.0) * last
    index = jnp.clip(jnp.floor(position).astype(jnp.int32), 0, last - 1)
    t = position - index
    return total + jnp.stack(
        [
            jnp.sum(
                weight * _lerp(rgb[:, c], index, t) * radiance[None, :, c],
                axis=1,
            )
            for c in range(3)
        ],
        axis=-1,
    )


def texel_reference(
    texels: CubeTexels,
    lobe: Lobe,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None = None,
    fresnel: FresnelTable | None = None,
) -> F64:
    """``(N, 3)``: irradiance (diffuse) or reflected radiance (glossy) at ``x`` summed
    over every texel of ``texels`` with its exact solid angle from ``x``; kept by
    :mod:`shadefit.data.memo` under its inputs."""
    xs, ns = np.asarray(x, np.float64), np.asarray(normal, np.float64)
    vs = None if view is None else np.asarray(view, np.float64)

    def compute() -> F64:
        with float64():
            return _texel_reference(texels, lobe, xs, ns, vs, fresnel)

    key = (texels, lobe, xs, ns, vs, fresnel)
    return memoised("clustering.texel_reference", key, compute, code=CLUSTERING_CODE)


def _texel_reference(
    texels: CubeTexels,
    lobe: Lobe,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None,
    fresnel: FresnelTable | None,
) -> F64:
    if texels.size > MAX_REFERENCE_SIZE:
        raise ValueError(
            f"a {texels.size}² cube map is too large to sum texel by texel "
            f"(at most {MAX_REFERENCE_SIZE}²)"
        )
    quads = texel_quads(texels)
    radiance = texels.radiance.reshape(-1, 3)
    return quad_sums(quads, radiance, texels.size, lobe, x, normal, view, fresnel)


def quad_sums(
    quads: ArrayLike,
    radiance: ArrayLike,
    size: int,
    lobe: Lobe,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None,
    fresnel: FresnelTable | None,
) -> F64:
    """``(N, 3)``: the lobe's sum at ``x`` over world quads ``(K, 4, 3)`` of constant
    ``radiance`` ``(K, 3)``, each with its exact solid angle from ``x`` (the glossy lobes
    widened for the texels of a ``size``² map). A batch of points leaves out the tiles
    of quads whose every term its lobe weighs by exactly 0 (:mod:`._tiles`). Call inside
    :func:`float64`."""
    quad_array = np.asarray(quads, np.float64).reshape(-1, 4, 3)
    radiance_array = np.asarray(radiance, np.float64).reshape(-1, 3)
    xs = np.asarray(x, np.float64).reshape(-1, 3)
    out = np.zeros((len(xs), 3))
    tiled = tiles(quad_array, radiance_array)
    if tiled.occupied == 0 or len(xs) == 0:
        return out
    ns = np.asarray(normal, np.float64).reshape(-1, 3)
    vs = ns if view is None else np.asarray(view, np.float64).reshape(-1, 3)
    # The planes each point's lobe is 0 behind: its horizon, and Phong's mirror's.
    planes = [ns]
    if lobe.kind == "phong":
        planes.append(2.0 * np.sum(ns * vs, axis=1, keepdims=True) * ns - vs)
    table = None if fresnel is None else FresnelTable(*(jnp.asarray(a) for a in fresnel))
    on_device = (jnp.asarray(tiled.quads), jnp.asarray(tiled.centres), jnp.asarray(tiled.radiance))
    parameter, widen = jnp.asarray(lobe.parameter), jnp.asarray(spread(size))
    order = kd_order(ns, REFERENCE_CHUNK)
    for start in range(0, len(xs), REFERENCE_CHUNK):
        pick = order[start : start + REFERENCE_CHUNK]
        index = np.concatenate([pick, np.full(REFERENCE_CHUNK - len(pick), pick[-1])])
        left_out = np.zeros((len(pick), tiled.occupied), bool)
        for plane in planes:
            left_out |= behind(plane[pick], xs[pick], tiled.centre, tiled.radius)
        active = np.flatnonzero(~np.all(left_out, axis=0))
        points = jnp.asarray(np.concatenate([xs[index], ns[index], vs[index]], axis=1))
        total = jnp.zeros((REFERENCE_CHUNK, 3))
        for batch in _tile_batches(active, tiled.occupied):
            block = _gather(jnp.asarray(batch), *on_device)
            total = _texel_sum(lobe.kind, parameter, widen, *block, points, table, total)
        out[pick] = np.asarray(total)[: len(pick)]
        fraction(min(start + REFERENCE_CHUNK, len(xs)), len(xs))  # a background job's cancel
    return out


def _tile_batches(active: NDArray[np.int64], padding: int) -> list[NDArray[np.int32]]:
    """``active`` tile indices in batches of the sizes :data:`TILE_BATCHES`: the
    smallest that holds what is left if at most :data:`BATCH_WASTE` of it is padding
    (the all-padding tile ``padding``), else the largest that it fills."""
    batches = []
    start = 0
    while start < len(active):
        left = len(active) - start
        fits = [s for s in TILE_BATCHES if s >= left and left >= s * (1.0 - BATCH_WASTE)]
        size = fits[0] if fits else max([s for s in TILE_BATCHES if s <= left] or TILE_BATCHES[:1])
        batch = np.full(size, padding, np.int32)
        part = active[start : start + size]
        batch[: len(part)] = part
        batches.append(batch)
        start += size
    return batches


@jax.jit
def _gather(index: Array, quads: Array, centres: Array, radiance: Array) -> tuple[Array, ...]:
    """The quads, centres and radiance of the tiles ``index`` of :class:`._tiles.Tiles`'
    arrays, as :func:`_texel_sum` takes them: a small program for each tile count, so
    that :func:`_texel_sum` compiles once for each batch size, whatever the count."""
    return (
        jnp.take(quads, index, axis=0).reshape(-1, 4, 3),
        jnp.take(centres, index, axis=0).reshape(-1, 3),
        jnp.take(radiance, index, axis=0).reshape(-1, 3),
    )


def traced_irradiance(
    scene: geometry.CompiledScene | geometry.SceneArrays,
    x: ArrayLike,
    normal: ArrayLike,
    size: int,
) -> F64:
    """``(N, 3)``: the irradiance at ``x`` (unit ``normal``) with visibility, from a cube
    map of ``size`` texels a side traced at each point (texel solid angles exact, the
    cosine at the texel centre)."""
    xs = np.asarray(x, np.float64).reshape(-1, 3)
    ns = np.asarray(normal, np.float64).reshape(-1, 3)
    if len(xs) > MAX_TRACED_POINTS:
        raise ValueError(f"{len(xs)} points to trace; at most {MAX_TRACED_POINTS}")
    return memoised(
        "clustering.traced_irradiance",
        (scene, xs, ns, size),
        lambda: _traced_irradiance(scene, xs, ns, size),
        code=CLUSTERING_CODE,
    )


def _traced_irradiance(
    scene: geometry.CompiledScene | geometry.SceneArrays,
    xs: NDArray[np.float64],
    ns: NDArray[np.float64],
    size: int,
) -> F64:
    d = geometry.cube_directions(size).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    omega = np.tile(texel_solid_angles(size).reshape(-1), 6)
    per_call = max(1, (1 << 20) // len(d))
    out = np.zeros((len(xs), 3))
    for start in range(0, len(xs), per_call):
        part = slice(start, start + per_call)
        origins = (xs[part] + TRACE_OFFSET * ns[part])[:, None, :]
        hit = geometry.trace(
            scene,
            np.broadcast_to(origins, (len(origins), len(d), 3)),
            np.broadcast_to(d, (len(origins), len(d), 3)),
        )
        radiance = hit.radiance.reshape(len(origins), len(d), 3)
        cos = np.maximum(ns[part] @ d.T, 0.0)
        out[part] = np.einsum("nk,nkc->nc", cos * omega, radiance)
    return out


def box_irradiance(
    half: float, radiance: Sequence[Sequence[float]], x: ArrayLike, normal: ArrayLike
) -> F64:
    """``(N, 3)``: the exact irradiance at ``x`` inside the box ``[−half, half]³`` whose
    walls (+x, −x, +y, −y, +z, −z) emit the constant RGB ``radiance`` ``(6, 3)``."""
    h = float(half)
    walls = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for sign in (1.0, -1.0):
            corners = np.zeros((4, 3))
            corners[:, axis] = sign * h
            corners[:, u] = [-h, h, h, -h]
            corners[:, v] = [-h, -h, h, h]
            walls.append(corners)
    values = np.asarray(radiance, np.float64)
    xs = np.asarray(x, np.float64).reshape(-1, 3)
    ns = np.asarray(normal, np.float64).reshape(-1, 3)
    out = np.zeros((len(xs), 3))
    for i, (point, n) in enumerate(zip(xs, ns, strict=True)):
        for wall, rgb in zip(walls, values, strict=True):
            out[i] += rgb * geometry.polygon_irradiance(point, n, wall)
    return out


def _sh9(d: F64) -> F64:
    """The nine real spherical harmonics ``(N, 9)`` (bands 0–2) at unit ``d``."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    c0 = 0.5 / math.sqrt(math.pi)
    c1 = math.sqrt(3 / (4 * math.pi))
    c2 = math.sqrt(15 / (4 * math.pi))
    c20 = math.sqrt(5 / (16 * math.pi))
    c22 = math.sqrt(15 / (16 * math.pi))
    return np.stack(
        [
            np.full_like(x, c0),
            c1 * y,
            c1 * z,
            c1 * x,
            c2 * x * y,
            c2 * y * z,
            c20 * (3 * z * z - 1),
            c2 * x * z,
            c22 * (x * x - y * y),
        ],
        axis=1,
    )


#: The clamped cosine's band factors Â_l (Ramamoorthi and Hanrahan 2001, eq. 8).
SH_BANDS = np.array([math.pi] + [2 * math.pi / 3] * 3 + [math.pi / 4] * 5)


def sh_irradiance(texels: CubeTexels, normal: ArrayLike) -> F64:
    """``(N, 3)``: the non-localized irradiance of the map's nine-coefficient projection
    at each unit ``normal`` (the same at every point: the engines' diffuse baseline)."""
    n = texels.size
    d = geometry.cube_directions(n).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    omega = np.tile(texel_solid_angles(n).reshape(-1), 6)
    coefficients = (_sh9(d) * omega[:, None]).T @ texels.radiance.reshape(-1, 3)  # (9, 3)
    ns = np.asarray(normal, np.float64).reshape(-1, 3)
    return (_sh9(ns) * SH_BANDS) @ coefficients
