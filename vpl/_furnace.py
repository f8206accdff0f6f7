"""The furnace (DESIGN.md "IV."): a closed diffuse sphere of radius ρ, albedo a and
uniform emitted radiance L_e. Every pair of its points has G = cos θ_x cos θ_y / |x − y|²
= 1/(4ρ²), so the radiance is L_e / (1 − a) everywhere, and a clamp ε on |x − y|²
scales every gathered pair by a factor known in closed form: exact answers for the VPL
sum and for the path tracer.
"""

from __future__ import annotations

import numpy as np

from shadefit.geometry import Camera
from shadefit.geometry._scene import _uv_sphere

from ._scene import VplScene

__all__ = ["furnace_camera", "furnace_clamp_factor", "furnace_radiance", "furnace_scene"]


def furnace_scene(radius: float, albedo: float, emitted: float, segments: int = 128) -> VplScene:
    """The furnace at the origin, tessellated into ``segments`` × ``segments/2`` quads
    wound inwards (its walls emit into the sphere)."""
    if radius <= 0 or not 0 <= albedo <= 1 or emitted < 0:
        raise ValueError(f"ρ > 0, a in [0, 1], L_e ≥ 0; got {radius}, {albedo}, {emitted}")
    triangles = _uv_sphere(segments)[:, ::-1] * radius
    m = len(triangles)
    return VplScene(
        triangles,
        np.full((m, 3), float(albedo)),
        np.zeros(m, np.int32),
        emission=np.full((m, 3), float(emitted)),
    )


def furnace_camera() -> Camera:
    """A camera at the furnace's centre."""
    return Camera((0.0, 0.0, 0.0), (0.3, -0.2, -1.0), fov=90.0)


def furnace_radiance(emitted: float, albedo: float) -> float:
    """L = L_e / (1 − a): the radiance everywhere in the furnace (a < 1)."""
    if not 0 <= albedo < 1:
        raise ValueError(f"the furnace's albedo lies in [0, 1); got {albedo}")
    return emitted / (1 - albedo)


def furnace_clamp_factor(radius: float, epsilon: float) -> float:
    """The mean of min(1, |x − y|² / ε) over the sphere's points y for any x on it: the
    factor a clamp ε scales every gathered pair by. |x − y|² is uniform on [0, 4ρ²]
    (Archimedes), so it is 1 − ε/(8ρ²) for ε ≤ 4ρ², else 2ρ²/ε. With the light paths
    exact, the gathered radiance is a·L·factor, so the clamp changes L = L_e/(1 − a) by
    −a·(1 − factor) relatively (a = 0.6, ρ = 1: ε = 0.1 → −0.75 %, 0.5 → −3.75 %)."""
    if radius <= 0 or epsilon < 0:
        raise ValueError(f"ρ > 0 and ε ≥ 0; got {radius}, {epsilon}")
    top = 4 * radius * radius
    return 1 - epsilon / (2 * top) if epsilon <= top else top / (2 * epsilon)
