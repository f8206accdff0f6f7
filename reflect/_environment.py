"""What a distance impostor looks up (DESIGN.md "II."): the environment seen from a
reference point ``o``, as radiance and distance per direction, in two forms.

- :class:`CubeMap`: the localized cube map the GPU samples, mirrored texel for texel
  (nearest texel, GL's face selection and ``(s, t)`` of :mod:`geometry._views`), from the
  traced faces or read back from the GPU's.
- :class:`ExactEnvironment`: the same lookup by tracing the ray from ``o`` (float64): a
  cube map of infinite resolution, which separates the search's error from the texel
  sampling's.

Both answer :func:`fetch` with ``(radiance (N, 3), distance (N,), shape (N,))``; a
direction of zero length answers a miss (distance ``+inf``, shape −1), never NaN.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array

from shadefit import geometry

__all__ = [
    "CubeMap",
    "Environment",
    "ExactEnvironment",
    "PaddedCube",
    "bucket",
    "cube_map",
    "fetch",
    "padded",
]

#: Directions shorter than this (metres) have no texel: the lookup answers a miss.
ZERO_DIRECTION = 1e-12
#: The smallest side a cube map is padded to inside a compiled lookup (:func:`bucket`):
#: every map up to it shares one program (the report's resolution study reads 32² to 256²
#: maps); its arrays are 6·256²·4 float64, 12.6 MB.
SMALLEST_BUCKET = 256


class CubeMap(NamedTuple):
    """Six faces ``(6, n, n)`` in GL's order, texel row 0 at ``t = 0``: radiance and the
    distance from the reference point in ``rgba``, the visible shape's id in ``shape``."""

    rgba: Array | np.ndarray  # (6, n, n, 4) float64
    shape: Array | np.ndarray  # (6, n, n) int32

    @property
    def size(self) -> int:
        return int(self.rgba.shape[1])


class ExactEnvironment(NamedTuple):
    """The environment traced from ``origin`` (the scene without its reflectors)."""

    arrays: geometry.SceneArrays
    origin: Array  # (3,)


class PaddedCube(NamedTuple):
    """A :class:`CubeMap` of side ``side`` (a scalar array, traced inside ``jit``) stored
    in arrays of the larger side :func:`bucket` gives (the rest never read): a compiled
    lookup serves every map of a bucket, so reflectors whose ``cube_size`` differ share
    XLA's compilations (issue 27)."""

    rgba: Array | np.ndarray  # (6, b, b, 4)
    shape: Array | np.ndarray  # (6, b, b)
    side: Array | np.ndarray  # () int32: the map's own n ≤ b


Environment = CubeMap | PaddedCube | ExactEnvironment


def bucket(size: int) -> int:
    """The side a map of side ``size`` is padded to: :data:`SMALLEST_BUCKET`, or the next
    power of two above it (a larger map is at most four times its own texels)."""
    side = SMALLEST_BUCKET
    while side < size:
        side *= 2
    return side


def padded(cube: CubeMap) -> PaddedCube:
    """``cube`` in the arrays of its :func:`bucket` (its texels at the same indices)."""
    n, b = cube.size, bucket(cube.size)
    rgba = np.zeros((6, b, b, 4), np.float64)
    rgba[:, :n, :n] = np.asarray(cube.rgba)
    shape = np.full((6, b, b), -1, np.int32)
    shape[:, :n, :n] = np.asarray(cube.shape)
    return PaddedCube(rgba, shape, np.asarray(n, np.int32))


def cube_map(faces: Sequence[geometry.Images]) -> CubeMap:
    """A :class:`CubeMap` from six faces traced or rasterised from the reference point
    (:func:`geometry.traced_set` or :func:`geometry.gpu_set` of a ``cube:POINT`` view).
    Texels that see nothing keep distance ``+inf`` (the miss every method checks)."""
    if len(faces) != 6:
        raise ValueError(f"a cube map has six faces, got {len(faces)}")
    rgba = np.stack([np.dstack([f.radiance, f.distance]) for f in faces])
    shape = np.stack([f.shape for f in faces]).astype(np.int32)
    return CubeMap(rgba.astype(np.float64), shape)


def _texels(directions: Array, size: int | Array) -> tuple[Array, Array, Array]:
    """Face, row and column of the texel GL's nearest filter reads in each direction
    (major axis: the largest magnitude, x before y before z on ties)."""
    a = jnp.abs(directions)
    axis = jnp.where(
        (a[:, 0] >= a[:, 1]) & (a[:, 0] >= a[:, 2]), 0, jnp.where(a[:, 1] >= a[:, 2], 1, 2)
    )
    negative = jnp.take_along_axis(directions, axis[:, None], axis=1)[:, 0] < 0
    face = 2 * axis + negative.astype(axis.dtype)
    basis = jnp.asarray(geometry.CUBE_FACE_BASIS)[face]  # (N, 3, 3)
    sc_tc_ma = jnp.einsum("nij,nj->ni", basis, directions)
    major = jnp.maximum(jnp.abs(sc_tc_ma[:, 2]), ZERO_DIRECTION)
    s = (sc_tc_ma[:, 0] / major + 1.0) / 2.0
    t = (sc_tc_ma[:, 1] / major + 1.0) / 2.0
    column = jnp.clip(jnp.floor(s * size), 0, size - 1).astype(jnp.int32)
    row = jnp.clip(jnp.floor(t * size), 0, size - 1).astype(jnp.int32)
    return face, row, column


def fetch(environment: Environment, directions: Array) -> tuple[Array, Array, Array]:
    """Radiance ``(N, 3)``, distance ``(N,)`` and shape id ``(N,)`` seen from the reference
    point in each of ``directions`` ``(N, 3)`` (any length)."""
    length = jnp.linalg.norm(directions, axis=1)
    zero = length < ZERO_DIRECTION
    if isinstance(environment, CubeMap | PaddedCube):
        side = (
            environment.size if isinstance(environment, CubeMap) else jnp.asarray(environment.side)
        )
        face, row, column = _texels(directions, side)
        texel = jnp.asarray(environment.rgba)[face, row, column]
        radiance, distance = texel[:, :3], texel[:, 3]
        shape = jnp.asarray(environment.shape)[face, row, column]
    else:
        unit = directions / jnp.where(zero, 1.0, length)[:, None]
        hit = geometry.trace_rays(
            environment.arrays, jnp.broadcast_to(environment.origin, unit.shape), unit
        )
        radiance, distance, shape = hit.radiance, hit.t, hit.shape
    return (
        jnp.where(zero[:, None], 0.0, radiance),
        jnp.where(zero, jnp.inf, distance),
        jnp.where(zero, -1, shape),
    )
