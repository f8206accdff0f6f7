"""Ray–shape closest hits against independent computations: the textbook quadratic for
spheres, the six face planes one by one for boxes, a 3×3 linear solve for quads and
triangles; and the edge cases every tracer must define (misses, grazing, parallel rays,
rays from inside or from the surface)."""

from __future__ import annotations

import jax
import numpy as np

from shadefit import geometry
from shadefit.fresnel import float64
from tests.conftest import SEED

#: float64 against float64 computations of the same hit by another algorithm.
HIT_TOLERANCE = 1e-12
RAYS = 2000


def _rays(rng: np.random.Generator, count: int = RAYS) -> tuple[np.ndarray, np.ndarray]:
    origins = rng.uniform(-3, 3, size=(count, 3))
    directions = rng.normal(size=(count, 3)) * rng.uniform(0.2, 3, size=(count, 1))
    return origins, directions


def _np(hit: geometry.Hit) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(v) for v in hit)


def test_sphere_against_the_textbook_quadratic() -> None:
    rng = np.random.default_rng(SEED)
    o, d = _rays(rng)
    centre, radius = np.array([0.2, -0.1, 0.3]), 1.3
    with float64():
        t, hit, normal, uv = _np(geometry.intersect_sphere(o, d, centre, radius))
    # |o + t d − c|² = r²: a t² + b t + c = 0, the smallest root ≥ 0.
    a = np.sum(d * d, axis=1)
    b = 2 * np.sum(d * (o - centre), axis=1)
    c = np.sum((o - centre) ** 2, axis=1) - radius**2
    disc = b * b - 4 * a * c
    roots = np.stack(
        [
            (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a),
            (-b + np.sqrt(np.maximum(disc, 0))) / (2 * a),
        ]
    )
    expected = np.where(roots[0] >= 0, roots[0], np.where(roots[1] >= 0, roots[1], np.inf))
    expected = np.where(disc >= 0, expected, np.inf)
    assert np.array_equal(hit, np.isfinite(expected)) and 0.1 < hit.mean() < 0.9
    assert np.allclose(t[hit], expected[hit], rtol=HIT_TOLERANCE, atol=HIT_TOLERANCE)
    assert np.all(t[~hit] == np.inf) and not np.any(np.isnan(t))
    points = o[hit] + t[hit, None] * d[hit]
    assert np.allclose(np.linalg.norm(points - centre, axis=1), radius, atol=1e-12)
    assert np.allclose(normal[hit], (points - centre) / radius, atol=1e-12)
    # The scene's sphere coordinates (docs/scenes.md): longitude about +y from +z
    # towards +x, latitude from −y, in metres along the surface.
    unit = (points - centre) / radius
    longitude = np.arctan2(unit[:, 0], unit[:, 2]) % (2 * np.pi)
    latitude = np.pi - np.arccos(unit[:, 1])
    np.testing.assert_allclose(uv[hit], np.stack([longitude, latitude], 1) * radius, atol=1e-9)
    assert np.all((uv[hit] >= 0) & (uv[hit] <= [2 * np.pi * radius, np.pi * radius]))


def test_sphere_edge_cases() -> None:
    with float64():
        graze = geometry.intersect_sphere([-5.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0, 0, 0.0], 1.0)
        inside = geometry.intersect_sphere([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0, 0, 0.0], 1.0)
        leaving = geometry.intersect_sphere(
            [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0, 0, 0.0], 1.0, t_min=1e-9
        )
        reentering = geometry.intersect_sphere(
            [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0, 0, 0.0], 1.0, t_min=1e-9
        )
        still = geometry.intersect_sphere([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0, 0, 0.0], 1.0)
    assert bool(graze.hit) and float(graze.t) == 5.0  # tangent: the touching point
    assert bool(inside.hit) and float(inside.t) == 0.5  # from inside: the far side
    assert not bool(leaving.hit) and float(leaving.t) == np.inf  # starts on it, leaves
    assert bool(reentering.hit) and abs(float(reentering.t) - 2.0) < 1e-15
    assert not bool(still.hit)  # a zero direction is no ray


def _box_by_faces(o: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The smallest t ≥ 0 at which the ray meets one of the six faces, inside its edges."""
    best = np.full(len(o), np.inf)
    for axis in range(3):
        for plane in (lo[axis], hi[axis]):
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (plane - o[:, axis]) / d[:, axis]
            point = o + t[:, None] * d
            others = [a for a in range(3) if a != axis]
            within = np.all(
                (point[:, others] >= lo[others] - 1e-12) & (point[:, others] <= hi[others] + 1e-12),
                axis=1,
            )
            ok = np.isfinite(t) & (t >= 0) & within
            best = np.where(ok & (t < best), t, best)
    return best


def test_box_against_its_six_faces() -> None:
    rng = np.random.default_rng(SEED + 1)
    o, d = _rays(rng)
    lo, hi = np.array([-1.0, -0.5, -2.0]), np.array([1.5, 0.7, 0.4])
    with float64():
        t, hit, normal, uv = _np(geometry.intersect_box(o, d, lo, hi))
    expected = _box_by_faces(o, d, lo, hi)
    assert np.array_equal(hit, np.isfinite(expected)) and 0.1 < hit.mean() < 0.9
    assert np.allclose(t[hit], expected[hit], rtol=HIT_TOLERANCE, atol=HIT_TOLERANCE)
    points = o[hit] + t[hit, None] * d[hit]
    on_face = np.isclose(points, np.where(normal[hit] > 0, hi, lo), atol=1e-12)
    assert np.all(on_face[np.abs(normal[hit]) == 1])  # the normal names the face hit
    assert np.all(np.abs(normal[hit]).sum(axis=1) == 1)
    assert np.all((uv[hit] >= 0) & (uv[hit] <= 1)) and not np.any(np.isnan(t))


def test_box_edge_cases() -> None:
    lo, hi = np.zeros(3), np.ones(3)
    with float64():
        room = geometry.intersect_box([0.5, 0.5, 0.5], [0.0, 0.0, 1.0], lo, hi)
        along_face = geometry.intersect_box([-1.0, 0.0, 0.5], [1.0, 0.0, 0.0], lo, hi)
        parallel_outside = geometry.intersect_box([-1.0, 2.0, 0.5], [1.0, 0.0, 0.0], lo, hi)
        from_surface = geometry.intersect_box([0.5, 0.5, 1.0], [0.0, 0.0, 1.0], lo, hi, t_min=1e-9)
    assert bool(room.hit) and float(room.t) == 0.5  # a camera in the room sees the wall
    assert np.array_equal(np.asarray(room.normal), [0, 0, 1.0])  # the outward normal
    assert bool(along_face.hit) and float(along_face.t) == 1.0  # in the plane y = 0
    assert not bool(parallel_outside.hit) and float(parallel_outside.t) == np.inf
    assert not bool(from_surface.hit)  # leaving through the face it starts on


def _planar_by_solve(
    o: np.ndarray, d: np.ndarray, corner: np.ndarray, eu: np.ndarray, ev: np.ndarray
) -> np.ndarray:
    """(t, u, v) of o + t d = corner + u eu + v ev by a linear solve per ray."""
    out = np.full((len(o), 3), np.nan)
    for i in range(len(o)):
        matrix = np.column_stack([d[i], -eu, -ev])
        if abs(np.linalg.det(matrix)) > 1e-12:
            out[i] = np.linalg.solve(matrix, corner - o[i])
    return out


def test_quads_and_triangles_against_a_linear_solve() -> None:
    rng = np.random.default_rng(SEED + 2)
    o, d = _rays(rng, 800)
    corner, eu, ev = (
        np.array([-1.0, -1.0, 0.2]),
        np.array([2.0, 0.3, 0.0]),
        np.array([0.1, 1.5, 0.4]),
    )
    aim = rng.uniform(-0.3, 1.3, size=(len(o), 2))  # toward points in and around it
    d = (corner + aim[:, :1] * eu + aim[:, 1:] * ev - o) * rng.choice([-1.0, 1.0], (len(o), 1))
    solved = _planar_by_solve(o, d, corner, eu, ev)
    t_s, u_s, v_s = solved.T
    forward = t_s >= 0
    with float64():
        quad = _np(geometry.intersect_quad(o, d, corner, eu, ev))
        tri = _np(geometry.intersect_triangle(o, d, corner, corner + eu, corner + ev))
    in_quad = forward & (u_s >= 0) & (u_s <= 1) & (v_s >= 0) & (v_s <= 1)
    in_tri = forward & (u_s >= 0) & (v_s >= 0) & (u_s + v_s <= 1)
    for (t, hit, normal, uv), inside in ((quad, in_quad), (tri, in_tri)):
        assert np.array_equal(hit, inside) and inside.sum() > 50
        assert np.allclose(t[hit], t_s[hit], rtol=1e-11, atol=1e-11)
        assert np.allclose(uv[hit], solved[hit][:, 1:], atol=1e-11)
        n = np.cross(eu, ev) / np.linalg.norm(np.cross(eu, ev))
        assert np.allclose(normal[hit], n) and np.all(t[~hit] == np.inf)


def test_rays_in_the_plane_and_from_the_surface_miss() -> None:
    corner, eu, ev = np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    with float64():
        in_plane = geometry.intersect_quad([-1.0, 0.5, 0.0], [1.0, 0.0, 0.0], corner, eu, ev)
        leaving = geometry.intersect_quad(
            [0.5, 0.5, 0.0], [0.0, 0.0, 1.0], corner, eu, ev, t_min=1e-9
        )
        edge = geometry.intersect_quad([1.0, 0.5, 1.0], [0.0, 0.0, -1.0], corner, eu, ev)
    assert not bool(in_plane.hit) and float(in_plane.t) == np.inf
    assert not bool(leaving.hit)
    assert bool(edge.hit) and float(edge.t) == 1.0  # an edge belongs to the quad


def test_every_shape_under_jit_and_vmap() -> None:
    rng = np.random.default_rng(SEED + 3)
    o, d = _rays(rng, 64)
    with float64():
        direct = geometry.intersect_sphere(o, d, np.zeros(3), 1.0).t
        mapped = jax.jit(
            jax.vmap(lambda a, b: geometry.intersect_sphere(a, b, np.zeros(3), 1.0).t)
        )(o, d)
        boxes = jax.jit(geometry.intersect_box)(o, d, -np.ones(3), np.ones(3)).t
    assert np.array_equal(np.asarray(direct), np.asarray(mapped))
    assert boxes.shape == (64,) and not np.any(np.isnan(np.asarray(boxes)))
