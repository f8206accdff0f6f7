"""Embree (embreex, float32) against the JAX tracer (float64) on a triangulated scene: a
room, two boxes and a tilted quad. Closest hits agree to float32 precision; where the two
engines name different triangles the ray passes within float32 rounding of an edge, and
those cases are counted and bounded."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from shadefit import geometry
from shadefit.fresnel import float64
from tests.conftest import SEED

RAYS = 20_000
#: float32 Embree against float64 JAX: relative error of t, and of the hit point.
T_TOLERANCE = 2e-5
#: Rays allowed to disagree on the triangle hit (edges and silhouettes), as a fraction.
EDGE_FRACTION = 2e-3


def _box(low: list[float], high: list[float]) -> np.ndarray:
    """The 12 triangles of an axis-aligned box."""
    lo, hi = np.array(low), np.array(high)
    corners = np.array([[hi[i] if (k >> i) & 1 else lo[i] for i in range(3)] for k in range(8)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return np.array([corners[[f[0], f[i], f[i + 1]]] for f in faces for i in (1, 2)])


def _scene() -> np.ndarray:
    quad = np.array([[0.5, -1.0, -0.5], [1.5, -1.0, 0.3], [1.5, 0.2, 0.9], [0.5, 0.2, 0.1]])
    return np.concatenate(
        [
            _box([-3, -2, -1.5], [3, 2, 2.5]),  # the room
            _box([-2, -1, -1.5], [-1, 0.5, 0]),
            _box([0, 0.8, -1.5], [1.2, 1.6, -0.2]),
            quad[[0, 1, 2]][None],
            quad[[0, 2, 3]][None],
        ]
    )


@jax.jit
def _jax_closest(o: jax.Array, d: jax.Array, tri: jax.Array) -> tuple[jax.Array, jax.Array]:
    hits = geometry.intersect_triangle(
        o[:, None, :], d[:, None, :], tri[None, :, 0], tri[None, :, 1], tri[None, :, 2]
    )
    return jnp.min(hits.t, axis=1), jnp.argmin(hits.t, axis=1)


def test_embree_agrees_with_the_jax_tracer() -> None:
    triangles = _scene()
    rng = np.random.default_rng(SEED)
    origins = rng.uniform([-2.9, -1.9, -1.4], [2.9, 1.9, 2.4], size=(RAYS, 3))
    directions = rng.normal(size=(RAYS, 3))
    tracer = geometry.EmbreeTracer(triangles)
    embree = tracer.closest(origins, directions)
    with float64():
        t, index = (np.asarray(v) for v in _jax_closest(origins, directions, triangles))
    # Rays start inside the closed room: every one hits something.
    assert np.all(np.isfinite(t)) and np.all(embree.hit)
    assert np.allclose(embree.t, t, rtol=T_TOLERANCE, atol=T_TOLERANCE)
    differ = embree.primitive != index
    # A different triangle is right when it is hit at the same distance too: the two
    # halves of a face at their diagonal, neighbouring faces at an edge, or coplanar faces
    # (the boxes stand on the floor). Else the ray must pass within float32 rounding of
    # an edge of Embree's triangle. Such rays are few.
    assert differ.mean() <= EDGE_FRACTION, differ.sum()
    chosen = triangles[embree.primitive[differ]]
    with float64():
        other = np.asarray(
            geometry.intersect_triangle(
                origins[differ], directions[differ], chosen[:, 0], chosen[:, 1], chosen[:, 2]
            ).t
        )
    points = origins[differ] + t[differ, None] * directions[differ]
    for p, t_other, t_best, triangle in zip(points, other, t[differ], chosen, strict=True):
        same = abs(t_other - t_best) <= T_TOLERANCE * max(1.0, t_best)
        assert same or _distance_to_edges(p, triangle) < 1e-4


def _distance_to_edges(point: np.ndarray, triangle: np.ndarray) -> float:
    best = np.inf
    for i in range(3):
        a, b = triangle[i], triangle[(i + 1) % 3]
        s = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0, 1)
        best = min(best, float(np.linalg.norm(point - (a + s * (b - a)))))
    return best


def test_misses_t_min_and_shadow_rays() -> None:
    tracer = geometry.EmbreeTracer(_box([0, 0, 0], [1, 1, 1]))
    out = tracer.closest([[5.0, 5.0, 5.0], [0.5, 0.5, -1.0]], [[1.0, 0, 0], [0, 0, 1.0]])
    assert list(out.hit) == [False, True] and out.t[0] == np.inf and out.primitive[0] == -1
    assert abs(out.t[1] - 1.0) < 1e-6 and np.allclose(np.abs(out.normal[1]), [0, 0, 1])
    leaving = tracer.closest([[0.5, 0.5, 1.0]], [[0, 0, 1.0]], t_min=1e-4)
    assert not leaving.hit[0]
    shadow = tracer.occluded([[0.5, 0.5, -1.0]] * 2, [[0, 0, 1.0]] * 2, t_max=np.array([0.5, 1.5]))
    assert list(shadow) == [False, True]  # the face at t = 1 lies beyond 0.5, before 1.5


def test_batches_split_over_the_cores_give_the_same_hits() -> None:
    triangles = _scene()
    rng = np.random.default_rng(SEED + 1)
    origins = rng.uniform(-1, 1, size=(3 * 65_536 + 17, 3))
    directions = rng.normal(size=origins.shape)
    one = geometry.EmbreeTracer(triangles, workers=1).closest(origins, directions)
    many = geometry.EmbreeTracer(triangles, workers=4).closest(origins, directions)
    assert np.array_equal(one.t, many.t) and np.array_equal(one.primitive, many.primitive)


def test_the_bare_query_names_the_closest_hits_triangles() -> None:
    """``primitives`` (the accelerated tracer's query) gives ``closest``'s triangles, −1
    for a miss and behind ``t_min``, split over any number of workers."""
    triangles = _scene()
    rng = np.random.default_rng(SEED + 2)
    origins = rng.uniform(-1, 1, size=(2 * 65_536 + 5, 3))
    directions = rng.normal(size=origins.shape)
    origins[:3] = [[5.0, 5.0, 5.0], [5.0, 5.0, 5.0], [5.0, 5.0, 5.0]]  # away from the scene
    directions[:3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 1.0]]
    closest = geometry.EmbreeTracer(triangles).closest(origins, directions, t_min=1e-3)
    for workers in (1, 3):
        bare = geometry.EmbreeTracer(triangles, workers=workers).primitives(
            origins, directions, t_min=1e-3
        )
        assert bare.dtype == np.int64 and np.array_equal(bare, closest.primitive)
    assert np.all(closest.primitive[:3] == -1) and np.count_nonzero(closest.hit) > len(origins) // 2
    box = geometry.EmbreeTracer(_box([0, 0, 0], [1, 1, 1]))
    assert list(box.primitives([[0.5, 0.5, 1.0]], [[0, 0, 1.0]], t_min=1e-4)) == [-1]
