"""Light paths of thesis IV (DESIGN.md "IV."; Keller 1997, "Instant radiosity"): random
walks from the lights that leave virtual point lights (VPLs) where they start and at
every diffuse surface they reach.

A path starts on a light chosen by its power, carrying ``Φ_light / p_light`` (divided
by the number of paths when a set is taken, :meth:`Vpls.first`). Its first VPL is the
light sample itself (isotropic for a point light, Lambertian for a rectangle or an
emitting triangle). At each hit of albedo ρ it leaves a Lambertian VPL of power ρ·β and
goes on with probability ``q = max(ρ)`` (Russian roulette, β ← β·ρ/q: unbiased), in a
cosine-weighted direction, for at most :data:`MAX_DEPTH` bounces. So a zero albedo ends
a path, and albedo 1 walks until a ray leaves the scene or the depth runs out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._sampling import cosine_directions, face_towards, sample_emitters, uniform_directions
from ._scene import VplScene

__all__ = ["MAX_DEPTH", "MAX_PATHS", "MAX_VPLS", "Vpls", "shoot"]

F64 = NDArray[np.float64]
#: Bounces at most per path (a closed scene of albedo 1 stops here).
MAX_DEPTH = 64
#: Light paths at most in one call.
MAX_PATHS = 1 << 16
#: VPLs at most in one set (the GPU reads them from a texture row each).
MAX_VPLS = 8192
#: Rays start this fraction of the scene's size off the surface they leave.
RAY_OFFSET = 1e-5


@dataclass(frozen=True)
class Vpls:
    """VPLs in path order: position, normal (zero: isotropic, a point light's), RGB
    power, the bounce that left it (0: on the light) and the path it belongs to. Their
    powers are for ``paths`` paths in all."""

    position: F64  # (N, 3)
    normal: F64  # (N, 3)
    power: F64  # (N, 3)
    depth: NDArray[np.int32]  # (N,)
    path: NDArray[np.int32]  # (N,)
    paths: int

    def __len__(self) -> int:
        return len(self.position)

    def first(self, count: int) -> Vpls:
        """At least ``count`` VPLs (all if there are fewer): those of the fewest first
        whole paths that hold them, their powers rescaled to that many paths (so every
        prefix is an unbiased set of its own)."""
        if count < 1:
            raise ValueError(f"a VPL count is positive; got {count}")
        if count >= len(self):
            return self
        last = int(self.path[count - 1])
        keep = self.path <= last
        scale = self.paths / (last + 1)
        return Vpls(
            self.position[keep],
            self.normal[keep],
            self.power[keep] * scale,
            self.depth[keep],
            self.path[keep],
            last + 1,
        )

    def take(self, index: NDArray[np.int64]) -> Vpls:
        """The VPLs at ``index``, in that order (for the same paths)."""
        return Vpls(
            self.position[index],
            self.normal[index],
            self.power[index],
            self.depth[index],
            self.path[index],
            self.paths,
        )

    def dropped(self, fraction: float) -> Vpls:
        """Without the VPLs whose power (the mean of RGB) is below ``fraction`` of the
        largest (thesis IV's drop threshold; 0 drops only black VPLs)."""
        weight = self.power.mean(axis=1)
        keep = weight > fraction * (float(weight.max()) if len(weight) else 0.0)
        return self.take(np.flatnonzero(keep))


def shoot(scene: VplScene, paths: int, seed: int, max_depth: int = MAX_DEPTH) -> Vpls:
    """``paths`` light paths from the scene's lights (``seed`` repeats them), their VPLs
    in path order (a path's in bounce order); black VPLs are not kept."""
    if not 1 <= paths <= MAX_PATHS:
        raise ValueError(f"1 to {MAX_PATHS} light paths; got {paths}")
    if not 0 <= max_depth <= MAX_DEPTH:
        raise ValueError(f"0 to {MAX_DEPTH} bounces; got {max_depth}")
    emitters = scene.emitters
    if len(emitters.kind) == 0:
        raise ValueError("the scene has no lights and no emitting surfaces")
    rng = np.random.default_rng(seed)
    _, point, normal, beta = sample_emitters(emitters, paths, rng)
    beta = beta / paths
    path = np.arange(paths, dtype=np.int32)
    isotropic = np.linalg.norm(normal, axis=1) == 0
    direction = np.where(
        isotropic[:, None],
        uniform_directions(paths, rng),
        cosine_directions(np.where(isotropic[:, None], [[0.0, 0.0, 1.0]], normal), rng),
    )
    lit = beta.max(axis=1) > 0
    out = [(point[lit], normal[lit], beta[lit], np.zeros(lit.sum(), np.int32), path[lit])]
    offset = RAY_OFFSET * scene.scale
    for depth in range(1, max_depth + 1):
        if len(point) == 0:
            break
        hits = scene.tracer.closest(point, direction, t_min=offset)
        alive = hits.hit
        if not alive.any():
            break
        triangle = hits.primitive[alive]
        point = point[alive] + hits.t[alive][:, None] * direction[alive]
        normal = face_towards(scene.normals[triangle], direction[alive])
        albedo = scene.albedo[triangle]
        beta, path = beta[alive], path[alive]
        power = beta * albedo
        lit = power.max(axis=1) > 0
        out.append(
            (point[lit], normal[lit], power[lit], np.full(lit.sum(), depth, np.int32), path[lit])
        )
        q = albedo.max(axis=1)
        survive = rng.random(len(q)) < q
        beta = beta[survive] * albedo[survive] / q[survive][:, None]
        point, normal, path = point[survive], normal[survive], path[survive]
        direction = cosine_directions(normal, rng)
    position, normals, power, depths, owner = (np.concatenate(c) for c in zip(*out, strict=True))
    order = np.lexsort((depths, owner))
    return Vpls(position[order], normals[order], power[order], depths[order], owner[order], paths)
