"""Thesis IV's converged reference (DESIGN.md "IV."), without VPLs: a path tracer over
the same G-buffer points (Embree rays, next-event estimation to a light chosen by
power, cosine-weighted bounces, Russian roulette by albedo as the light paths use, at
most :data:`~vpl._paths.MAX_DEPTH` bounces), with each pixel's standard error. It never
clamps: the VPL image's clamp ε shows in its error against this.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._gather import GBuffer, pair_contributions
from ._paths import MAX_DEPTH, RAY_OFFSET
from ._sampling import cosine_directions, face_towards, sample_emitters
from ._scene import VplScene

__all__ = ["MAX_SAMPLES", "Reference", "path_traced"]

F64 = NDArray[np.float64]
#: Samples per pixel at most.
MAX_SAMPLES = 1 << 14
#: Paths traced at once (bounds memory: ~400 bytes a path).
PATH_CHUNK = 1 << 18


@dataclass(frozen=True)
class Reference:
    """The path-traced radiance reflected at each G-buffer pixel (the light the VPLs
    carry: emission seen directly is left out), its standard error, and the samples."""

    radiance: F64  # (P, 3)
    standard_error: F64  # (P, 3)
    samples: int


def _next_event(scene: VplScene, x: F64, n: F64, albedo: F64, rng: np.random.Generator) -> F64:
    """One light sample's reflected radiance at each vertex (shadow ray by Embree)."""
    _, y, ny, power = sample_emitters(scene.emitters, len(x), rng)
    c = pair_contributions(x, n, albedo, y, ny, power, 0.0)
    live = np.flatnonzero(c.max(axis=1) > 0)
    if len(live):
        offset = RAY_OFFSET * scene.scale
        w = y[live] - x[live]
        d = np.linalg.norm(w, axis=1)
        blocked = scene.tracer.occluded(x[live], w / d[:, None], d - offset, t_min=offset)
        c[live[blocked]] = 0.0
    return c


def _paths(scene: VplScene, x: F64, n: F64, albedo: F64, rng: np.random.Generator) -> F64:
    """One path's estimate from each camera vertex ``(x, n, albedo)``."""
    total = np.zeros_like(x)
    weight = np.ones_like(x)  # throughput before the vertex's albedo
    index = np.arange(len(x))
    offset = RAY_OFFSET * scene.scale
    for depth in range(MAX_DEPTH + 1):
        total[index] += weight * _next_event(scene, x, n, albedo, rng)
        if depth == MAX_DEPTH:
            break
        # Cosine sampling of a Lambertian BRDF: f cos / pdf = albedo.
        weight = weight * albedo
        d = cosine_directions(n, rng)
        hits = scene.tracer.closest(x, d, t_min=offset)
        triangle = hits.primitive
        alive = hits.hit
        x = x[alive] + hits.t[alive][:, None] * d[alive]
        n = face_towards(scene.normals[triangle[alive]], d[alive])
        albedo = scene.albedo[triangle[alive]]
        weight, index = weight[alive], index[alive]
        q = albedo.max(axis=1)
        survive = rng.random(len(q)) < q
        x, n, albedo, index = x[survive], n[survive], albedo[survive], index[survive]
        weight = weight[survive] / q[survive][:, None]
        if len(x) == 0:
            break
    return total


def path_traced(scene: VplScene, gbuffer: GBuffer, samples: int, seed: int) -> Reference:
    """``samples`` paths per valid pixel of ``gbuffer`` (``seed`` repeats them)."""
    if not 1 <= samples <= MAX_SAMPLES:
        raise ValueError(f"1 to {MAX_SAMPLES} samples per pixel; got {samples}")
    rng = np.random.default_rng(seed)
    valid = np.flatnonzero(gbuffer.valid)
    count = len(gbuffer.position)
    first = np.zeros((count, 3))
    second = np.zeros((count, 3))
    per_chunk = max(1, PATH_CHUNK // max(len(valid), 1))
    done = 0
    while done < samples:
        k = min(per_chunk, samples - done)
        pixel = np.tile(valid, k)
        value = _paths(
            scene, gbuffer.position[pixel], gbuffer.normal[pixel], gbuffer.albedo[pixel], rng
        )
        for channel in range(3):
            first[:, channel] += np.bincount(pixel, value[:, channel], minlength=count)
            second[:, channel] += np.bincount(pixel, value[:, channel] ** 2, minlength=count)
        done += k
    mean = first / samples
    variance = np.maximum(second / samples - mean * mean, 0.0) / max(samples - 1, 1)
    return Reference(mean, np.sqrt(variance), samples)
