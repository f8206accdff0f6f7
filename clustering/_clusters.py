"""Clustering the localized cube map (DESIGN.md "III."): every face split into M × M
blocks of texels, each block one virtual light of the environment seen from ``o``.

A cluster ``c`` keeps, summed over its texels ``t`` seen (solid angle ``Δω_t`` from
:func:`~clustering.texel_solid_angles`):

- ``Δω_c = Σ Δω_t``, its solid angle from ``o``;
- ``L_c = Σ L_t Δω_t / Δω_c``, its mean radiance;
- ``p_c = Σ p_t Δω_t / Δω_c``, its mean point, and ``r_c = |p_c − o|``;
- ``a_c = Σ A_t n_t``, its vector area (``A_t = Δω_t r_t² / |cos θ_t|``, with ``n_t``
  turned towards ``o``): what the orientation-corrected variant projects.

The GPU runs the same reduction (``clustering/glsl/sf_cluster_reduce.glsl``) and is
checked against this one on the same texels.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array
from numpy.typing import NDArray

from shadefit.data.memo import memoised
from shadefit.fresnel import float64

from ._cube import CLUSTERING_CODE, CubeTexels, texel_solid_angles
from ._knobs import MAX_SIDE, check_side, cluster_count

__all__ = [
    "COS_FLOOR",
    "MAX_SIDE",
    "Clusters",
    "check_side",
    "cluster_count",
    "clusters_from_texture",
    "clusters_texture",
    "reduce",
]

#: A texel seen this close to edge-on counts with this |cos θ| (its area A = Δω r²/cos
#: stays finite; such texels carry almost no solid angle).
COS_FLOOR = 1e-3


class Clusters(NamedTuple):
    """``K = 6 M²`` virtual lights, face by face, row by row (as the texture lays them)."""

    radiance: Array | NDArray[np.float64]  # (K, 3)
    solid_angle: Array | NDArray[np.float64]  # (K,)
    position: Array | NDArray[np.float64]  # (K, 3)
    distance: Array | NDArray[np.float64]  # (K,)
    area: Array | NDArray[np.float64]  # (K, 3) vector area, towards o
    origin: Array | NDArray[np.float64]  # (3,)

    @property
    def lights(self) -> int:
        return int(self.solid_angle.shape[0])


def reduce(texels: CubeTexels, side: int) -> Clusters:
    """The ``side × side`` clusters of every face of ``texels`` (float64, NumPy; kept by
    :mod:`shadefit.data.memo`)."""
    check_side(side, texels.size)

    def compute() -> Clusters:
        with float64():
            clusters = _reduce(texels, side)
            return Clusters(*(np.asarray(a, np.float64) for a in clusters))

    return memoised("clustering.reduce", (texels, side), compute, code=CLUSTERING_CODE)


def _reduce(texels: CubeTexels, side: int) -> Clusters:
    n = texels.size
    b = n // side
    o = jnp.asarray(texels.origin)
    weight = jnp.asarray(texel_solid_angles(n))[None] * jnp.asarray(texels.seen)  # (6,n,n)
    offset = jnp.asarray(texels.position) - o
    distance2 = jnp.sum(offset * offset, axis=-1)
    length = jnp.sqrt(distance2)
    unit = offset / jnp.where(length > 0, length, 1.0)[..., None]
    normal = jnp.asarray(texels.normal)
    cos = jnp.sum(normal * unit, axis=-1)
    toward = jnp.where(cos > 0, -1.0, 1.0)  # the normal turned towards o
    area = weight * distance2 / jnp.maximum(jnp.abs(cos), COS_FLOOR)
    vector_area = (area * toward)[..., None] * normal

    def blocks(a: Array) -> Array:
        """(6, n, n, ...) → (6·M², ...) sums over each b × b block."""
        tail = a.shape[3:]
        a = a.reshape(6, side, b, side, b, *tail)
        return a.sum(axis=(2, 4)).reshape(6 * side * side, *tail)

    solid = blocks(weight)
    safe = jnp.where(solid > 0, solid, 1.0)
    radiance = blocks(weight[..., None] * jnp.asarray(texels.radiance)) / safe[:, None]
    position = blocks(weight[..., None] * jnp.asarray(texels.position)) / safe[:, None]
    position = jnp.where(solid[:, None] > 0, position, o)
    return Clusters(
        radiance,
        solid,
        position,
        jnp.linalg.norm(position - o, axis=-1),
        blocks(vector_area),
        o,
    )


def clusters_texture(clusters: Clusters, side: int) -> NDArray[np.float32]:
    """The clusters as the shader reads them: a ``(3M, 6M, 4)`` float texture, cluster
    ``(face f, row i, column j)`` at texel ``(x = f·M + j, y = q·M + i)`` of quantity
    ``q``: 0 = (radiance, Δω), 1 = (point, r), 2 = (vector area, 0)."""
    k = cluster_count(side)
    if clusters.lights != k:
        raise ValueError(f"{clusters.lights} clusters are not 6 × {side}²")

    def grid(values: NDArray[np.float64]) -> NDArray[np.float64]:
        # (6, M, M, 4) → (M, 6M, 4): row i, columns face-major
        return values.reshape(6, side, side, 4).transpose(1, 0, 2, 3).reshape(side, 6 * side, 4)

    q0 = np.concatenate(
        [np.asarray(clusters.radiance), np.asarray(clusters.solid_angle)[:, None]], 1
    )
    q1 = np.concatenate([np.asarray(clusters.position), np.asarray(clusters.distance)[:, None]], 1)
    q2 = np.concatenate([np.asarray(clusters.area), np.zeros((k, 1))], 1)
    return np.concatenate([grid(q0), grid(q1), grid(q2)], 0).astype(np.float32)


def clusters_from_texture(
    texture: NDArray[np.floating], side: int, origin: NDArray[np.float64]
) -> Clusters:
    """The inverse of :func:`clusters_texture` (the GPU reduction's output), float64."""
    t = np.asarray(texture, np.float64)
    if t.shape != (3 * side, 6 * side, 4):
        raise ValueError(f"a {side}-side cluster texture is (3M, 6M, 4), got {t.shape}")

    def flat(q: int) -> NDArray[np.float64]:
        block = t[q * side : (q + 1) * side]  # (M, 6M, 4)
        return block.reshape(side, 6, side, 4).transpose(1, 0, 2, 3).reshape(-1, 4)

    q0, q1, q2 = flat(0), flat(1), flat(2)
    return Clusters(q0[:, :3], q0[:, 3], q1[:, :3], q1[:, 3], q2[:, :3], np.asarray(origin))
