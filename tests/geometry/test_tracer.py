"""The scene tracer (float64 JAX) against independent references: closed forms for a ray
from inside the room (the plane it meets first, by hand), the quadratic formula in
mpmath for spheres, patterns evaluated by integer arithmetic, and Embree (float32, a
second engine) over the default room's triangles. Plus the defined results at the
extremes: rays leaving a surface, grazing an edge, parallel to a face, of zero length."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest

from shadefit import geometry
from shadefit.fresnel import float64
from shadefit.reports import load_scene
from tests.conftest import SEED

#: float32 Embree against float64 JAX: relative error of t.
T_TOLERANCE = 2e-5
#: Rays allowed to hit another shape in Embree than in JAX (edges), as a fraction.
EDGE_FRACTION = 2e-3


@pytest.fixture(scope="module")
def room() -> geometry.SceneGeometry:
    scene = load_scene().geometry
    assert scene is not None
    return scene


def _room_distance(low: np.ndarray, high: np.ndarray, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Closed form: from inside a box, the first wall along each ray."""
    with np.errstate(divide="ignore"):
        t = np.where(d > 0, (high - o) / d, np.where(d < 0, (low - o) / d, np.inf))
    return t.min(axis=1)


def test_rays_inside_an_empty_room_meet_the_wall_the_closed_form_names() -> None:
    low, high = np.array([-2.5, 0.0, -2.25]), np.array([2.5, 3.0, 2.25])
    surface = geometry.Surface("w", "emitter", geometry.Pattern("constant", ((1.0, 0.5, 0.25),)))
    scene = geometry.SceneGeometry(tuple(low), tuple(high), ("w",) * 6, {"w": surface}).compile()  # type: ignore[arg-type]
    rng = np.random.default_rng(SEED)
    o = rng.uniform(low + 0.01, high - 0.01, (5000, 3))
    d = rng.normal(size=(5000, 3))
    hit = geometry.trace(scene, o, d)
    expected = _room_distance(low, high, o, d)
    np.testing.assert_allclose(hit.t, expected, rtol=1e-12)
    np.testing.assert_allclose(hit.point, o + expected[:, None] * d, atol=1e-11)
    # The normal faces into the room, and the face is the one the closed form names.
    assert np.all(np.einsum("ij,ij->i", hit.normal, d) < 0)
    np.testing.assert_array_equal(hit.radiance, np.broadcast_to([1.0, 0.5, 0.25], (5000, 3)))


def test_spheres_against_the_quadratic_formula_in_mpmath(room: geometry.SceneGeometry) -> None:
    scene = room.compile()
    rng = np.random.default_rng(SEED + 1)
    centre, radius = scene.sphere_centre[0], scene.sphere_radius[0]
    o = np.array([0.0, 1.6, 2.0])
    target = centre + rng.uniform(-0.29, 0.29, (200, 3))
    d = target - o
    hit = geometry.trace(scene, o, d)
    mpmath.mp.dps = 40
    for i in range(0, 200, 20):
        oc = [mpmath.mpf(float(o[k])) - mpmath.mpf(float(centre[k])) for k in range(3)]
        dd = [mpmath.mpf(float(x)) for x in d[i]]
        a = sum(x * x for x in dd)
        b = 2 * sum(x * y for x, y in zip(oc, dd, strict=False))
        c = sum(x * x for x in oc) - mpmath.mpf(float(radius)) ** 2
        t = (-b - mpmath.sqrt(b * b - 4 * a * c)) / (2 * a)
        # Nothing lies between the camera and a sphere in front of it here.
        if hit.shape[i] == scene.shape_names.index("gold_ball"):
            assert abs(float(t) - hit.t[i]) <= 1e-12 * float(t)


def test_radiance_of_the_checker_and_grid_by_integer_arithmetic(
    room: geometry.SceneGeometry,
) -> None:
    scene = room.compile()
    rng = np.random.default_rng(SEED + 2)
    # Straight down onto the floor (a grid of lines 0.04 wide every 0.5 m), from inside.
    xz = rng.uniform([-2.4, -2.2], [2.4, 2.2], (4000, 2))
    o = np.stack([xz[:, 0], np.full(4000, 0.05), xz[:, 1]], axis=1)
    hit = geometry.trace(scene, o, np.array([0.0, -1.0, 0.0]))
    floor = scene.shape_names.index("room.floor")
    on_floor = hit.shape == floor
    assert on_floor.mean() > 0.8  # the rest start inside a crate and meet its bottom
    u, v = hit.uv[on_floor, 0], hit.uv[on_floor, 1]
    # Surface coordinates on the floor: metres from the room's corner along z then x.
    np.testing.assert_allclose(u, o[on_floor, 2] + 2.25, atol=1e-12)
    np.testing.assert_allclose(v, o[on_floor, 0] + 2.5, atol=1e-12)

    def near_line(x: float) -> bool:  # within half the width of a multiple of 0.5
        return abs(x - 0.5 * round(x / 0.5)) < 0.02

    line = np.array([near_line(a) or near_line(b) for a, b in zip(u, v, strict=False)])
    expected = np.where(line[:, None], [0.90, 0.85, 0.60], [0.35, 0.30, 0.25])
    np.testing.assert_allclose(hit.radiance[on_floor], expected, atol=0)
    # A checker wall: the square's parity from integer cell indices.
    o = np.stack(
        [np.full(2000, 0.0), rng.uniform(0.05, 2.95, 2000), rng.uniform(-2.2, 2.2, 2000)], 1
    )
    hit = geometry.trace(scene, o, np.array([-1.0, 0.0, 0.0]))
    left = hit.shape == scene.shape_names.index("room.left")
    cells = np.floor(hit.uv[left] / 0.5).astype(int)
    odd = (cells[:, 0] + cells[:, 1]) % 2 == 1
    expected = np.where(odd[:, None], [0.22, 0.28, 0.45], [0.80, 0.78, 0.70])
    np.testing.assert_allclose(hit.radiance[left], expected, atol=0)


def test_extremes_are_values_never_nan(room: geometry.SceneGeometry) -> None:
    scene = room.compile()
    floor_point = np.array([0.3, 0.0, 0.1])
    # Leaving the floor: t_min skips it; without t_min it is hit at t = 0.
    up = geometry.trace(scene, floor_point, np.array([0.0, 1.0, 0.0]), t_min=1e-9)
    assert up.shape[0] == scene.shape_names.index("room.ceiling")
    np.testing.assert_allclose(up.t, 3.0, rtol=1e-12)
    # In the plane of the floor (parallel to it): misses the floor, meets a wall.
    along = geometry.trace(scene, floor_point, np.array([1.0, 0.0, 0.0]))
    assert along.shape[0] != scene.shape_names.index("room.floor") and np.isfinite(along.t[0])
    # A zero direction hits nothing; NaN never appears.
    none = geometry.trace(scene, floor_point + 1, np.zeros(3))
    assert none.shape[0] == -1 and none.t[0] == np.inf and np.all(none.radiance == 0)
    # Through a room corner exactly (an edge of three faces): a wall, a finite distance.
    corner = geometry.trace(scene, np.array([0.0, 1.5, 0.0]), np.array([2.5, 1.5, 2.25]))
    np.testing.assert_allclose(corner.t, 1.0, rtol=1e-12)
    for hit in (up, along, none, corner):
        for field in hit:
            assert not np.any(np.isnan(np.asarray(field, dtype=np.float64)))


def test_trace_rays_works_under_jit_and_vmap(room: geometry.SceneGeometry) -> None:
    scene = room.compile()
    rng = np.random.default_rng(SEED + 3)
    o = np.broadcast_to([0.0, 1.5, 0.0], (64, 3))
    d = rng.normal(size=(64, 3))
    with float64():
        arrays = geometry.scene_arrays(scene)
        batched = jax.jit(geometry.trace_rays)(arrays, jnp.asarray(o), jnp.asarray(d))
        one = jax.vmap(lambda a, b: geometry.trace_rays(arrays, a[None], b[None]))(
            jnp.asarray(o), jnp.asarray(d)
        )
    np.testing.assert_allclose(np.asarray(one.t)[:, 0], np.asarray(batched.t), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(batched.t), geometry.trace(scene, o, d).t, rtol=1e-14)


def test_occluded_matches_the_closest_hit(room: geometry.SceneGeometry) -> None:
    scene = room.compile()
    rng = np.random.default_rng(SEED + 4)
    o = rng.uniform([-2.4, 0.1, -2.2], [2.4, 2.9, 2.2], (3000, 3))
    d = rng.normal(size=(3000, 3))
    t = geometry.trace(scene, o, d).t
    limit = rng.uniform(0, 4, 3000)
    np.testing.assert_array_equal(geometry.occluded(scene, o, d, limit), t < limit)


def test_embree_agrees_on_the_default_room(room: geometry.SceneGeometry) -> None:
    """Embree traces triangles: the room and the crates (the spheres are exact in JAX and
    left out of both)."""
    compiled = room.compile()
    spheres = np.zeros(len(compiled.shape_names), bool)
    spheres[compiled.sphere_shape] = True
    scene = compiled.without(spheres)
    triangles, shape_of = scene.soup()
    tracer = geometry.EmbreeTracer(triangles)
    rng = np.random.default_rng(SEED + 5)
    o = rng.uniform([-2.4, 0.05, -2.2], [2.4, 2.95, 2.2], (50_000, 3))
    free = ~np.array(
        [
            any(geometry.shape_contains(s, p) for s in room.shapes if s.kind == "box")
            for p in o[:2000]
        ]
    )
    o, d = o[:2000][free], rng.normal(size=(int(free.sum()), 3))
    jax_hit = geometry.trace(scene, o, d)
    embree = tracer.closest(o, d)
    assert np.all(embree.hit) and np.all(jax_hit.shape >= 0)  # a closed room: every ray hits
    np.testing.assert_allclose(embree.t, jax_hit.t, rtol=T_TOLERANCE)
    other = shape_of[embree.primitive] != jax_hit.shape
    assert other.mean() <= EDGE_FRACTION, f"{other.sum()} of {len(o)} rays on another shape"


def test_tessellated_spheres_for_embree_approach_the_exact_ones(
    room: geometry.SceneGeometry,
) -> None:
    """``soup(sphere_segments)`` gives Embree the spheres as triangles, inscribed: rays at
    a ball meet the tessellation behind the sphere, by at most the sagitta of a
    triangle's diagonal (about 2 r (1 − cos(π / segments)) along the normal) over the
    cosine of incidence."""
    scene = room.compile()
    segments = 96
    triangles, shape_of = scene.soup(sphere_segments=segments)
    assert len(triangles) == len(scene.triangles) + len(scene.sphere_radius) * segments**2
    rng = np.random.default_rng(SEED + 6)
    ball = scene.shape_names.index("silver_ball")
    centre = scene.sphere_centre[scene.sphere_shape == ball][0]
    o = centre + np.array([0.0, 0.2, 0.6])  # in front of it, nothing between
    d = centre + rng.uniform(-0.15, 0.15, (500, 3)) - o
    exact = geometry.trace(scene, o, d)
    embree = geometry.EmbreeTracer(triangles).closest(np.broadcast_to(o, d.shape), d)
    on_ball = exact.shape == ball
    assert on_ball.all()
    np.testing.assert_array_equal(shape_of[embree.primitive[on_ball]], ball)
    sagitta = 0.3 * (1 - np.cos(np.pi / segments))
    length = np.linalg.norm(d[on_ball], axis=1)
    gap = (embree.t[on_ball] - exact.t[on_ball]) * length
    cosine = np.abs(np.einsum("ij,ij->i", exact.normal[on_ball], d[on_ball])) / length
    assert np.all(gap >= -1e-5) and np.all(gap <= 2 * sagitta / cosine + 1e-5)
