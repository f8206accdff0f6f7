"""Shading a point from the clusters (DESIGN.md "III."): ``L(x, v) ≈ Σ_c L_c ·
f_r(ω'_c, v) · cos θ'_c · Δω'_c``, with the cluster's solid angle seen from ``x``
corrected by one of four variants (``r_c`` its distance from ``o``, ``r'_c`` from ``x``):

- ``classical``: ``Δω' = Δω`` in the direction seen from ``o`` (the non-localized map);
- ``point``: ``Δω' = Δω · r²/r'²`` (thesis III, point to point);
- ``disc``: ``Δω' = 2π (1 − 1/sqrt(1 + ((2π/(2π − Δω))² − 1) · r²/r'²))`` (thesis III,
  the cluster as a disc facing the point; bounded by 2π);
- ``oriented``: ``Δω' = Δω · r²/r'² · cos θ'/cos θ``, with the cluster's normal ``n_c``
  (its vector area's direction) against the directions to ``x`` (``θ'``, clamped at 0:
  a cluster facing away sends nothing) and to ``o`` (``θ``); not in the thesis. Exact
  at ``x = o`` like the thesis's two.

The localized variants look in the direction ``ω' = (p_c − x)/r'``. Every solid angle is
bounded by 2π; a cluster at the shaded point itself (``r' = 0``) contributes nothing.
Visibility from ``x`` is ignored, as the method ignores it.
"""

from __future__ import annotations

import math
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from numpy.typing import ArrayLike, NDArray

from shadefit.data.memo import memoised
from shadefit.fresnel import float64

from ._clusters import COS_FLOOR, Clusters, cluster_count
from ._cube import CLUSTERING_CODE
from ._knobs import VARIANTS
from ._lobes import Lobe, kind_weights, spread

__all__ = ["CHUNK", "VARIANTS", "FresnelTable", "fresnel_rgb", "shade", "solid_angles"]

#: Distances from the shaded point to a cluster below this (metres) count as zero.
MIN_DISTANCE = 1e-9
#: Shaded points per evaluation at most (padded: one compilation for every count), and
#: the (point, cluster) pairs an evaluation may hold (its arrays stay within ~200 MB).
CHUNK = 256
CHUNK_PAIRS = 1 << 20
#: Cluster counts are padded to the first of these that holds them (with clusters of
#: zero solid angle, which add nothing), so that a few compilations serve every M.
CLUSTER_BUCKETS = (6 * 16 * 16, 6 * 32 * 32, 6 * 64 * 64)


def padded(clusters: Clusters) -> Clusters:
    """``clusters`` padded to the first of :data:`CLUSTER_BUCKETS` that holds them."""
    k = clusters.lights
    size = next((b for b in CLUSTER_BUCKETS if b >= k), k)
    if size == k:
        return clusters
    extra = size - k
    o = np.asarray(clusters.origin, np.float64)
    return Clusters(
        np.concatenate([np.asarray(clusters.radiance), np.zeros((extra, 3))]),
        np.concatenate([np.asarray(clusters.solid_angle), np.zeros(extra)]),
        np.concatenate([np.asarray(clusters.position), np.broadcast_to(o, (extra, 3))]),
        np.concatenate([np.asarray(clusters.distance), np.zeros(extra)]),
        np.concatenate([np.asarray(clusters.area), np.zeros((extra, 3))]),
        o,
    )


class FresnelTable(NamedTuple):
    """RGB reflectance ``(G, 3)`` at ``cos θ = 0, 1/(G−1), …, 1`` (the exact spectral
    Fresnel of a metal, tabulated; linear interpolation between, G ≥ 2)."""

    rgb: Array | NDArray[np.float64]


def fresnel_rgb(table: FresnelTable, cos: Array) -> Array:
    """``cos.shape + (3,)``: the table interpolated at ``cos`` (clipped to [0, 1])."""
    rgb = jnp.asarray(table.rgb)
    last = rgb.shape[0] - 1
    position = jnp.clip(cos, 0.0, 1.0) * last
    index = jnp.clip(jnp.floor(position).astype(jnp.int32), 0, last - 1)
    t = (position - index)[..., None]
    return rgb[index] * (1.0 - t) + rgb[index + 1] * t


def solid_angles(
    variant: str, clusters: Clusters, x: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Directions ``(N, K, 3)`` (unit, or zero for a cluster at ``x``) and solid angles
    ``(N, K)`` of every cluster seen from the points ``x`` ``(N, 3)`` (float64)."""
    with float64():
        arrays = Clusters(*(jnp.asarray(a) for a in clusters))
        d, w = _solid_angles(variant, arrays, jnp.asarray(x).reshape(-1, 3))
        return np.asarray(d), np.asarray(w)


def _solid_angles(variant: str, clusters: Clusters, x: Array) -> tuple[Array, Array]:
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}: expected one of {', '.join(VARIANTS)}")
    p = jnp.asarray(clusters.position)[None]
    omega0 = jnp.asarray(clusters.solid_angle)[None]
    if variant == "classical":
        towards = p - jnp.asarray(clusters.origin)
        r = jnp.linalg.norm(towards, axis=-1, keepdims=True)
        direction = towards / jnp.where(r > 0, r, 1.0)
        return jnp.broadcast_to(direction, (x.shape[0], *direction.shape[1:])), jnp.broadcast_to(
            omega0, (x.shape[0], omega0.shape[1])
        )
    towards = p - x[:, None, :]
    distance2 = jnp.sum(towards * towards, axis=-1)
    near = distance2 < MIN_DISTANCE**2
    distance2 = jnp.where(near, 1.0, distance2)
    direction = jnp.where(near[..., None], 0.0, towards / jnp.sqrt(distance2)[..., None])
    r2 = jnp.asarray(clusters.distance)[None] ** 2
    if variant == "point":
        omega = omega0 * r2 / distance2
    elif variant == "disc":
        tan2 = (2 * math.pi / (2 * math.pi - omega0)) ** 2 - 1.0
        omega = 2 * math.pi * (1.0 - 1.0 / jnp.sqrt(1.0 + tan2 * r2 / distance2))
    else:
        area = jnp.asarray(clusters.area)[None]
        length = jnp.linalg.norm(area, axis=-1)
        facing = area / jnp.where(length > 0, length, 1.0)[..., None]  # towards o
        towards_o = jnp.asarray(clusters.origin) - p
        cos_o = jnp.sum(facing * towards_o, axis=-1) / jnp.maximum(
            jnp.linalg.norm(towards_o, axis=-1), MIN_DISTANCE
        )
        cos_x = jnp.maximum(-jnp.sum(facing * direction, axis=-1), 0.0)
        omega = omega0 * r2 / distance2 * cos_x / jnp.maximum(cos_o, COS_FLOOR)
    return direction, jnp.where(near, 0.0, jnp.minimum(omega, 2 * math.pi))


@partial(jax.jit, static_argnames=("variant", "kind"))
def _shade(
    variant: str,
    kind: str,
    parameter: Array,
    spread: Array,
    clusters: Clusters,
    x: Array,
    normal: Array,
    view: Array,
    fresnel: FresnelTable | None,
) -> Array:
    direction, omega = _solid_angles(variant, clusters, x)
    weight, cos = kind_weights(kind, parameter, normal, view, direction, omega, spread)
    radiance = jnp.asarray(clusters.radiance)[None]
    if fresnel is None:
        return jnp.sum(weight[..., None] * radiance, axis=1)
    return jnp.sum(weight[..., None] * radiance * fresnel_rgb(fresnel, cos), axis=1)


def shade(
    variant: str,
    lobe: Lobe,
    clusters: Clusters,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None = None,
    fresnel: FresnelTable | None = None,
) -> NDArray[np.float64]:
    """``(N, 3)``: the irradiance (``diffuse``) or the reflected radiance (glossy lobes,
    times ``fresnel`` when given) at the points ``x`` with unit ``normal`` seen from the
    unit ``view`` direction (towards the viewer), from every cluster by ``variant``."""
    xs = np.asarray(x, np.float64).reshape(-1, 3)
    ns = np.asarray(normal, np.float64).reshape(-1, 3)
    vs = ns if view is None else np.asarray(view, np.float64).reshape(-1, 3)
    if lobe.glossy and view is None:
        raise ValueError(f"the {lobe.name} lobe needs the view direction")

    def compute() -> NDArray[np.float64]:
        with float64():
            return _chunks(variant, lobe, clusters, xs, ns, vs, fresnel)

    key = (variant, lobe, clusters, xs, ns, vs, fresnel)
    return memoised("clustering.shade", key, compute, code=CLUSTERING_CODE)


def _chunks(
    variant: str,
    lobe: Lobe,
    clusters: Clusters,
    xs: NDArray[np.float64],
    ns: NDArray[np.float64],
    vs: NDArray[np.float64],
    fresnel: FresnelTable | None,
) -> NDArray[np.float64]:
    table = None if fresnel is None else FresnelTable(*(jnp.asarray(a) for a in fresnel))
    side = round(math.sqrt(clusters.lights / 6))
    if cluster_count(side) != clusters.lights:
        raise ValueError(f"{clusters.lights} clusters are not six square faces")
    widen = jnp.asarray(spread(side))
    arrays = Clusters(*(jnp.asarray(a) for a in padded(clusters)))
    parameter = jnp.asarray(lobe.parameter)
    size = max(8, min(CHUNK, CHUNK_PAIRS // arrays.lights))
    out = np.zeros((len(xs), 3))
    for start in range(0, len(xs), size):
        stop = min(start + size, len(xs))
        pad = size - (stop - start)

        def chunk(a: NDArray[np.float64], _s: int = start, _e: int = stop, _p: int = pad) -> Array:
            return jnp.asarray(np.concatenate([a[_s:_e], np.repeat(a[_s : _s + 1], _p, 0)]))

        values = _shade(
            variant, lobe.kind, parameter, widen, arrays, chunk(xs), chunk(ns), chunk(vs), table
        )
        out[start:stop] = np.asarray(values)[: stop - start]
    return out
