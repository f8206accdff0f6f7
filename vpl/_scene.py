"""What thesis IV's light transport reads of a scene (DESIGN.md "IV."): a triangle soup
that Embree traces, each triangle's diffuse albedo, its emitted radiance (an emitting
triangle is a light, as the furnace sphere's walls), and the scene's point and
rectangular lights.

Every surface is diffuse here: a scene's ``diffuse`` surfaces keep their albedo, and
emitters and metals (theses I–III) absorb, so the VPL images hold the light that the
diffuse surfaces reflect from the lights. Spheres are tessellated for Embree
(:data:`SPHERE_SEGMENTS`); shading is two-sided (a normal faces the side a ray arrives
from).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from shadefit.geometry import CompiledScene, EmbreeTracer, Light

__all__ = ["MAX_LIGHTS", "SPHERE_SEGMENTS", "Emitters", "VplScene"]

F64 = NDArray[np.float64]
#: Segments around a sphere in Embree's soup (sagitta below 6e-4 of the radius).
SPHERE_SEGMENTS = 96
#: Lights at most (each is a row of the light-choice table).
MAX_LIGHTS = 1000


@dataclass(frozen=True)
class Emitters:
    """Every light as one sampling table: ``kind`` 0 point (isotropic), 1 rectangle
    (Lambertian, one-sided), 2 an emitting triangle (Lambertian, on its normal's side).
    ``corner`` and the edges span a rectangle or a triangle (``corner + u·edge_u +
    v·edge_v``); a point light has zero edges. ``power`` is RGB watts."""

    kind: NDArray[np.int32]  # (L,)
    corner: F64  # (L, 3)
    edge_u: F64  # (L, 3)
    edge_v: F64  # (L, 3)
    power: F64  # (L, 3)

    @property
    def normal(self) -> F64:
        """Unit emitting normals ``(L, 3)`` (zero for point lights)."""
        n = np.cross(self.edge_u, self.edge_v)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)

    @property
    def choice(self) -> F64:
        """The probability of each light starting a path: its share of the power (the
        mean of RGB), uniform when every light is black."""
        weight = self.power.mean(axis=1)
        total = float(weight.sum())
        if total <= 0:
            return np.full(len(weight), 1.0 / max(len(weight), 1))
        return weight / total


def _light_rows(lights: tuple[Light, ...]) -> list[tuple[int, F64, F64, F64, F64]]:
    rows = []
    for light in lights:
        power = np.asarray(light.power, np.float64)
        if light.kind == "point":
            zero = np.zeros(3)
            rows.append((0, np.asarray(light.position, np.float64), zero, zero, power))
        elif light.kind == "rect":
            w, h = light.size
            # Local rectangle in the xz plane, facing −y: edges x then z give
            # (1, 0, 0) × (0, 0, 1) = (0, −1, 0).
            local = np.array([[-w / 2, 0.0, -h / 2], [w / 2, 0.0, -h / 2], [-w / 2, 0.0, h / 2]])
            a, b, c = light.transform.apply(local)
            rows.append((1, a, b - a, c - a, power))
        else:
            raise ValueError(f"light {light.name!r}: unknown kind {light.kind!r}")
    return rows


@dataclass(frozen=True)
class VplScene:
    """Triangles ``(M, 3, 3)`` with their shape ids, diffuse ``albedo`` ``(M, 3)`` and
    emitted radiance ``emission`` ``(M, 3)`` (zero for most), and the lights."""

    triangles: F64
    albedo: F64
    shape: NDArray[np.int32]
    lights: tuple[Light, ...] = ()
    emission: F64 = field(default_factory=lambda: np.zeros((0, 3)))
    #: Embree's threads (None: one a core).
    workers: int | None = None

    def __post_init__(self) -> None:
        m = len(self.triangles)
        if self.triangles.shape != (m, 3, 3) or m == 0:
            raise ValueError(f"triangles must be (M, 3, 3), M ≥ 1; got {self.triangles.shape}")
        if self.albedo.shape != (m, 3) or self.shape.shape != (m,):
            raise ValueError(f"one albedo and shape id per triangle ({m})")
        if not np.all((self.albedo >= 0) & (self.albedo <= 1)):
            raise ValueError("albedo must lie in [0, 1]")
        if len(self.emission) == 0:
            object.__setattr__(self, "emission", np.zeros((m, 3)))
        if self.emission.shape != (m, 3) or not np.all(self.emission >= 0):
            raise ValueError(f"emission must be (M, 3) and non-negative; got {self.emission.shape}")
        if len(self.lights) > MAX_LIGHTS:
            raise ValueError(f"{len(self.lights)} lights; at most {MAX_LIGHTS}")

    @classmethod
    def from_compiled(
        cls, scene: CompiledScene, lights: tuple[Light, ...], segments: int = SPHERE_SEGMENTS
    ) -> VplScene:
        """A compiled scene's soup (spheres tessellated), albedo from its diffuse
        surfaces, no emitting triangles, and ``lights``."""
        triangles, shape = scene.soup(segments)
        albedo = np.array(
            [s.albedo if s.kind == "diffuse" else (0.0, 0.0, 0.0) for s in scene.surfaces]
        ).reshape(-1, 3)
        return cls(triangles, albedo[shape], shape, tuple(lights))

    @cached_property
    def tracer(self) -> EmbreeTracer:
        return EmbreeTracer(self.triangles, self.workers)

    @cached_property
    def normals(self) -> F64:
        """Each triangle's unit normal ``(b − a) × (c − a)`` (zero if degenerate)."""
        t = self.triangles
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)

    @cached_property
    def scale(self) -> float:
        """The scene's bounding-box diagonal (for ray offsets)."""
        points = self.triangles.reshape(-1, 3)
        return max(float(np.linalg.norm(points.max(0) - points.min(0))), 1e-6)

    @cached_property
    def emitters(self) -> Emitters:
        """The lights, then every emitting triangle, as one table."""
        rows = _light_rows(self.lights)
        t = self.triangles
        for i in np.flatnonzero(self.emission.max(axis=1) > 0):
            a, u, v = t[i, 0], t[i, 1] - t[i, 0], t[i, 2] - t[i, 0]
            area = 0.5 * float(np.linalg.norm(np.cross(u, v)))
            rows.append((2, a, u, v, np.pi * area * self.emission[i]))
        if not rows:
            zero = np.zeros((0, 3))
            return Emitters(np.zeros(0, np.int32), zero, zero, zero, zero)
        kind, corner, edge_u, edge_v, power = zip(*rows, strict=True)
        return Emitters(
            np.array(kind, np.int32),
            np.array(corner),
            np.array(edge_u),
            np.array(edge_v),
            np.array(power),
        )
