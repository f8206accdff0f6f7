"""The gather of thesis IV (DESIGN.md "IV."), on the CPU in float64: what VPL ``i``
sends a visible point x,

    Φ_i · e_i · cos θ_x / max(|x − y_i|², ε) · ρ_x / π,

with ``e_i = cos θ_y / π`` for a Lambertian VPL and ``1 / (4π)`` for an isotropic one
(a point light's): so ``G = cos θ_x cos θ_y / max(|x − y|², ε)`` as the thesis writes it.
Cosines are clamped at zero, so a VPL behind x, or x behind it, sends nothing, and
x and y on one plane give exactly zero; ε = 0 is allowed (unclamped), and a VPL on x
sends zero (a pair closer than :data:`COINCIDENT` is empty), never NaN.

The camera's G-buffer is traced by Embree through each pixel's centre (the same points
for every image and the reference, so their differences are the method's alone).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit.geometry import Camera, camera_view
from shadefit.geometry._views import view_rays

from ._paths import Vpls
from ._sampling import face_towards
from ._scene import VplScene

__all__ = [
    "COINCIDENT",
    "MAX_PIXELS",
    "GBuffer",
    "camera_gbuffer",
    "pair_contributions",
    "pixel_blocks",
    "unoccluded",
]

F64 = NDArray[np.float64]
#: Pixels at most in a VPL image.
MAX_PIXELS = 1 << 18
#: A VPL this close to x (squared distance, m²) sends nothing.
COINCIDENT = 1e-24
#: (pixel, VPL) pairs at most in one block of the unoccluded gather (~100 MB).
PAIR_BLOCK = 1 << 20


@dataclass(frozen=True)
class GBuffer:
    """The camera's visible points: position, two-sided normal (towards the eye),
    albedo (zero where the pixel shows no diffuse surface), per pixel of a
    ``(height, width)`` image flattened row by row, row 0 at the bottom."""

    position: F64  # (P, 3)
    normal: F64  # (P, 3)
    albedo: F64  # (P, 3)
    size: tuple[int, int]  # (width, height)

    @property
    def valid(self) -> NDArray[np.bool_]:
        """Pixels that show a diffuse surface (the ones every error is taken over)."""
        return np.asarray(self.albedo.max(axis=1) > 0)


def camera_gbuffer(scene: VplScene, camera: Camera, size: tuple[int, int]) -> GBuffer:
    """The G-buffer of ``camera`` at ``size = (width, height)``."""
    width, height = size
    if width < 1 or height < 1 or width * height > MAX_PIXELS:
        raise ValueError(f"1 to {MAX_PIXELS} pixels; got {width} × {height}")
    view = camera_view(camera, size)
    origins, directions = view_rays(view)
    hits = scene.tracer.closest(origins, directions)
    hit = hits.hit
    triangle = np.where(hit, hits.primitive, 0)
    position = np.where(hit[:, None], origins + np.where(hit, hits.t, 0.0)[:, None] * directions, 0)
    normal = np.where(hit[:, None], face_towards(scene.normals[triangle], directions), 0.0)
    albedo = np.where(hit[:, None], scene.albedo[triangle], 0.0)
    return GBuffer(position, normal, albedo, (width, height))


def pair_contributions(
    x: F64, nx: F64, albedo: F64, y: F64, ny: F64, power: F64, epsilon: float
) -> F64:
    """The RGB radiance each VPL ``(y, ny, power)`` sends each point ``(x, nx,
    albedo)`` (rows paired, ``(N, 3)`` each, or broadcast), unoccluded."""
    if not epsilon >= 0:
        raise ValueError(f"the clamp ε is ≥ 0; got {epsilon}")
    w = y - x
    d2 = np.einsum("...i,...i->...", w, w)
    empty = d2 < COINCIDENT
    inv = 1.0 / np.sqrt(np.where(empty, 1.0, d2))
    cos_x = np.maximum(np.einsum("...i,...i->...", nx, w) * inv, 0.0)
    cos_y = np.maximum(-np.einsum("...i,...i->...", ny, w) * inv, 0.0)
    isotropic = np.einsum("...i,...i->...", ny, ny) < 0.5
    emission = np.where(isotropic, 0.25, cos_y) / np.pi
    g = np.where(empty, 0.0, emission * cos_x / np.maximum(np.where(empty, 1.0, d2), epsilon))
    return power * (g / np.pi)[..., None] * albedo


def pixel_blocks(
    gbuffer: GBuffer, vpls: Vpls, epsilon: float, pixels: NDArray[np.int64]
) -> Iterator[tuple[slice, F64]]:
    """Every VPL's contribution to ``pixels`` ``(K,)``, unoccluded, in blocks of
    :data:`PAIR_BLOCK` pairs at most: ``(rows of pixels, (k, N, 3))`` each."""
    step = max(1, PAIR_BLOCK // max(len(vpls), 1))
    for start in range(0, len(pixels), step):
        p = pixels[start : start + step]
        yield (
            slice(start, start + len(p)),
            pair_contributions(
                gbuffer.position[p][:, None],
                gbuffer.normal[p][:, None],
                gbuffer.albedo[p][:, None],
                vpls.position[None],
                vpls.normal[None],
                vpls.power[None],
                epsilon,
            ),
        )


def unoccluded(gbuffer: GBuffer, vpls: Vpls, epsilon: float, pixels: NDArray[np.int64]) -> F64:
    """Every VPL's unoccluded sum at ``pixels`` ``(K,)``: ``(K, 3)``, float64."""
    out = np.zeros((len(pixels), 3))
    for rows, c in pixel_blocks(gbuffer, vpls, epsilon, pixels):
        out[rows] = c.sum(axis=1)
    return out
