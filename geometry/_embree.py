"""Rays on the CPU by Embree 4 (the ``embreex`` package): the second, independent ray
engine that checks the JAX tracer, and the shadow-ray engine of thesis IV.

Embree traces float32 triangles, in its robust mode (``RTC_SCENE_FLAG_ROBUST``), which
still lets some rays through a vertex that float32 triangles share (measured: rays from
inside an icosphere aimed at its vertices, geometry/_tracer.py guards against it). Batches
are split over the cores with threads (embreex releases the GIL while Embree runs:
measured 2.0× on 2 cores for 10⁶ rays). ``t_min`` is applied by starting each ray
``t_min`` along its direction (Embree's own ``tnear`` is not exposed by embreex), and a
miss is ``+inf`` with primitive ``-1``.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MAX_TRIANGLES", "EmbreeHits", "EmbreeTracer"]

#: Triangles at most in one tracer (Embree's memory grows with them; no scene of the
#: theses comes near).
MAX_TRIANGLES = 10_000_000
#: Rays per task when a batch is split over the cores.
CHUNK = 1 << 16
#: embreex's distance of a miss.
_EMBREE_MISS = 1e37


@dataclass(frozen=True)
class EmbreeHits:
    """Closest hits of a batch of rays: float64 copies of Embree's float32 results."""

    t: NDArray[np.float64]  # (N,), +inf where it missed
    primitive: NDArray[np.int64]  # (N,), the triangle's index, -1 where it missed
    uv: NDArray[np.float64]  # (N, 2): barycentric weights of the second and third vertex
    normal: NDArray[np.float64]  # (N, 3): unit (v1 − v0) × (v2 − v0), zero where it missed

    @property
    def hit(self) -> NDArray[np.bool_]:
        return self.primitive >= 0


def _rays(origins: ArrayLike, directions: ArrayLike) -> tuple[NDArray[np.float32], ...]:
    o = np.ascontiguousarray(np.asarray(origins, dtype=np.float32).reshape(-1, 3))
    d = np.ascontiguousarray(np.asarray(directions, dtype=np.float32).reshape(-1, 3))
    if o.shape != d.shape:
        raise ValueError(f"origins {o.shape} and directions {d.shape} must be alike")
    if not (np.all(np.isfinite(o)) and np.all(np.isfinite(d))):
        raise ValueError("ray origins and directions must be finite")
    return o, d


class EmbreeTracer:
    """A triangle soup ``(M, 3, 3)`` (vertices in order) in an Embree scene."""

    def __init__(self, triangles: ArrayLike, workers: int | None = None) -> None:
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh

        soup = np.ascontiguousarray(np.asarray(triangles, dtype=np.float32))
        if soup.ndim != 3 or soup.shape[1:] != (3, 3) or len(soup) == 0:
            raise ValueError(f"triangles must be (M, 3, 3) with M ≥ 1; got {soup.shape}")
        if len(soup) > MAX_TRIANGLES:
            raise ValueError(f"{len(soup)} triangles; at most {MAX_TRIANGLES}")
        if not np.all(np.isfinite(soup)):
            raise ValueError("triangle vertices must be finite")
        self.triangles = soup
        self._scene: Any = rtcore_scene.EmbreeScene(robust=True)
        self._mesh = TriangleMesh(self._scene, soup)
        self.workers = workers or max(1, len(os.sched_getaffinity(0)))

    def _split(self, function: Any, count: int) -> list[Any]:
        """``function`` of each slice of ``count`` rays: as many slices as workers (at
        most :data:`CHUNK` rays each), so that a batch keeps every core busy."""
        step = max(1, min(CHUNK, -(-count // self.workers)))
        slices = [slice(i, min(i + step, count)) for i in range(0, count, step)]
        if self.workers == 1 or len(slices) == 1:
            return [function(s) for s in slices]
        with ThreadPoolExecutor(self.workers) as pool:
            return list(pool.map(function, slices))

    def closest(self, origins: ArrayLike, directions: ArrayLike, t_min: float = 0.0) -> EmbreeHits:
        """Closest hits at ``t ≥ t_min`` (in units of each direction's length)."""
        o, d = _rays(origins, directions)
        start = o + np.float32(t_min) * d

        def run(part: slice) -> dict[str, NDArray[Any]]:
            result: dict[str, NDArray[Any]] = self._scene.run(start[part], d[part], output=1)
            return result

        parts = self._split(run, len(o)) if len(o) else []
        if not parts:
            empty = np.zeros(0)
            return EmbreeHits(
                empty, np.zeros(0, np.int64), empty.reshape(0, 2), empty.reshape(0, 3)
            )
        primitive = np.concatenate([p["primID"] for p in parts]).astype(np.int64)
        hit = primitive >= 0
        t = np.concatenate([p["tfar"] for p in parts]).astype(np.float64) + t_min
        t = np.where(hit & (t < _EMBREE_MISS), t, np.inf)
        uv = np.stack(
            [np.concatenate([p["u"] for p in parts]), np.concatenate([p["v"] for p in parts])],
            axis=1,
        ).astype(np.float64)
        normal = np.concatenate([p["Ng"] for p in parts]).astype(np.float64)
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.where(
            hit[:, None] & (length > 0), normal / np.where(length > 0, length, 1), 0.0
        )
        return EmbreeHits(t, primitive, np.where(hit[:, None], uv, 0.0), normal)

    def primitives(
        self, origins: ArrayLike, directions: ArrayLike, t_min: float = 0.0
    ) -> NDArray[np.int64]:
        """The closest triangle of each ray at ``t ≥ t_min`` (−1 where it missed): Embree's
        bare query, without the distances, barycentric weights and normals that
        :meth:`closest` converts (the accelerated float64 tracer recomputes the hit)."""
        o, d = _rays(origins, directions)
        start = o + np.float32(t_min) * d

        def run(part: slice) -> NDArray[Any]:
            result: NDArray[Any] = self._scene.run(start[part], d[part])
            return result

        parts = self._split(run, len(o)) if len(o) else [np.zeros(0, np.int32)]
        return np.concatenate(parts).astype(np.int64)

    def occluded(
        self, origins: ArrayLike, directions: ArrayLike, t_max: ArrayLike, t_min: float = 0.0
    ) -> NDArray[np.bool_]:
        """Whether anything lies on each ray between ``t_min`` and ``t_max`` (shadow rays:
        from a shaded point towards a light, ``t_max`` just short of it)."""
        o, d = _rays(origins, directions)
        start = o + np.float32(t_min) * d
        limit = np.ascontiguousarray(
            np.broadcast_to(np.asarray(t_max, dtype=np.float64) - t_min, (len(o),)), np.float32
        )

        def run(part: slice) -> NDArray[Any]:
            result: NDArray[Any] = self._scene.run(
                start[part], d[part], dists=limit[part].copy(), query="OCCLUDED"
            )
            return result

        parts = self._split(run, len(o)) if len(o) else [np.zeros(0, np.int32)]
        return np.concatenate(parts) >= 0
