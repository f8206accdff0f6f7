"""The float64 tracer is watertight (geometry/_watertight.py): a ray aimed at a point of
an edge or a corner that triangles share, from inside a closed surface (the room, a
rotated box, an icosphere mesh, both the direct and the accelerated way), meets that
surface no farther than the point it was aimed at. The reference needs no tracer: from
inside a closed surface every ray meets it, and a ray cannot pass a point of the surface
it was aimed at. Möller–Trumbore, which the tracer used before, lets some of these rays
through (a zero-radiance texel in a reference): the room's ceiling edge, seen from one
point of the default room, was one."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import geometry
from shadefit.geometry import _tracer
from tests.conftest import SEED

#: Where along each edge the rays are aimed (0 and 1: its corners).
FRACTIONS = (0.0, 0.125, 1 / 3, 0.5, 0.7, 1.0)
#: A hit may lie this much (relative) beyond the point aimed at: float64 rounding of the
#: direction and of the distance.
BEYOND = 1e-12
#: Corners whose sums round in float64 (0.1 + 0.6 is not 0.7), so faces built from a
#: corner plus edges would not meet to the bit.
LOW, HIGH = (-0.3, 0.1, -0.7), (1.1, 0.7, 0.3)
WALL = geometry.Surface("w", "emitter", geometry.Pattern("constant", ((1.0, 0.5, 0.25),)))


def _compiled(*shapes: geometry.Shape) -> geometry.CompiledScene:
    return geometry.SceneGeometry(LOW, HIGH, ("w",) * 6, {"w": WALL}, shapes=shapes).compile()


def _edge_points(triangles: np.ndarray) -> np.ndarray:
    """Points along every edge of every triangle, corners included: ``(M·3·F, 3)``."""
    starts, ends = triangles, triangles[:, [1, 2, 0]]
    s = np.asarray(FRACTIONS)[:, None, None, None]
    return (starts + s * (ends - starts)).reshape(-1, 3)


def _aimed(
    scene: geometry.CompiledScene | geometry.SceneArrays, origin: np.ndarray, targets: np.ndarray
) -> tuple[geometry.SceneHit, np.ndarray]:
    """Rays from ``origin`` at each target (unit directions) and each target's distance."""
    offset = targets - origin
    distance = np.linalg.norm(offset, axis=1)
    return geometry.trace(scene, origin, offset / distance[:, None]), distance


def _assert_met(hit: geometry.SceneHit, distance: np.ndarray, what: str) -> None:
    missed = ~np.isfinite(hit.t)
    assert not missed.any(), f"{what}: {missed.sum()} of {len(missed)} rays slipped through"
    beyond = hit.t > distance * (1 + BEYOND)
    assert not beyond.any(), f"{what}: {beyond.sum()} rays met the surface behind their point"


@pytest.mark.parametrize(
    "origin", [(0.2718, 0.4142, -0.1618), (0.4, 0.4, -0.2), (-0.29, 0.11, 0.29), (1.0, 0.6, -0.6)]
)
def test_rays_at_the_room_s_edges_and_corners_meet_it(origin: tuple[float, float, float]) -> None:
    scene = _compiled()
    hit, distance = _aimed(scene, np.asarray(origin), _edge_points(scene.triangles))
    _assert_met(hit, distance, f"the room from {origin}")
    # Nothing stands between: each ray meets the room at the point it was aimed at.
    np.testing.assert_allclose(hit.t, distance, rtol=BEYOND)


def test_rays_at_a_rotated_box_s_edges_meet_it_from_inside() -> None:
    """A box (its own faces, rotated by awkward angles, placed off centre) seen from a
    point inside it: every ray meets it, none passes its point."""
    box = geometry.Shape(
        "crate",
        "box",
        "w",
        geometry.Transform((0.41, 0.37, -0.23), (17.0, 29.0, 41.0), (1.3, 0.7, 0.9)),
        size=(0.3, 0.2, 0.25),
    )
    scene = _compiled(box)
    mine = scene.triangle_shape == scene.shape_names.index("crate")
    targets = _edge_points(scene.triangles[mine])
    for origin in ([0.41, 0.37, -0.23], [0.43, 0.36, -0.22]):
        hit, distance = _aimed(scene, np.asarray(origin), targets)
        _assert_met(hit, distance, f"the box from {origin}")
        assert np.all(hit.shape == scene.shape_names.index("crate"))


def _ball(subdivisions: int) -> geometry.Shape:
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=0.2)
    return geometry.Shape(
        "ball",
        "mesh",
        "w",
        geometry.Transform((0.43, 0.39, -0.21), (11.0, 23.0, 7.0), (1.1, 0.9, 1.3)),
        triangles=np.asarray(sphere.vertices, np.float64)[np.asarray(sphere.faces)],
    )


@pytest.mark.parametrize("subdivisions", [2, 4], ids=["direct", "accelerated"])
def test_rays_at_a_mesh_s_edges_and_vertices_meet_it_from_inside(subdivisions: int) -> None:
    """An icosphere mesh (320 triangles: every one tested; 5120: Embree's candidates
    tested again in float64), rotated and scaled unevenly, seen from inside."""
    scene = _compiled(_ball(subdivisions))
    arrays = geometry.scene_arrays(scene)
    assert _tracer.accelerated(arrays) == (subdivisions == 4)
    mine = scene.triangle_shape == scene.shape_names.index("ball")
    targets = _edge_points(scene.triangles[mine])
    rng = np.random.default_rng(SEED)
    for origin in np.array([0.43, 0.39, -0.21]) + rng.uniform(-0.05, 0.05, (2, 3)):
        hit, distance = _aimed(arrays, origin, targets)
        _assert_met(hit, distance, f"the ball of {len(targets) // 18} triangles from {origin}")
        assert np.all(hit.shape == scene.shape_names.index("ball"))


def test_the_faces_that_meet_share_their_corners_to_the_bit() -> None:
    """The compiled room and box: every corner of a triangle equals, bit for bit, a
    corner of the room or of the box (so the edges the faces share are the same)."""
    box = geometry.Shape(
        "crate",
        "box",
        "w",
        geometry.Transform((0.4, 0.4, -0.2), (10.0, 20.0, 30.0)),
        size=(0.3, 0.2, 0.1),
    )
    scene = _compiled(box)
    for shape, count in (("room.floor", 8), ("crate", 8)):
        ids = [
            i for i, name in enumerate(scene.shape_names) if name.startswith(shape.split(".")[0])
        ]
        corners = scene.triangles[np.isin(scene.triangle_shape, ids)].reshape(-1, 3)
        assert len(np.unique(corners, axis=0)) == count, shape


def test_the_orientation_s_sign_is_exact_where_the_rounded_products_tie() -> None:
    """``b_x c_y − b_y c_x`` for inputs whose two products round to the same float64
    (and for generic ones), against exact rational arithmetic."""
    from fractions import Fraction

    import jax.numpy as jnp

    from shadefit.fresnel import float64
    from shadefit.geometry._watertight import orientation

    rng = np.random.default_rng(SEED)
    bx = rng.uniform(-2, 2, 4000)
    cy = rng.uniform(-2, 2, 4000)
    cx = rng.uniform(-2, 2, 4000)
    # b_y so that b_y c_x is b_x c_y to within a few units in the last place: ties.
    by = (bx * cy / cx) * (1 + rng.integers(-3, 4, 4000) * np.finfo(float).eps)
    by[:500] = rng.uniform(-2, 2, 500)  # generic ones
    with float64():
        value = np.asarray(
            orientation(jnp.asarray(bx), jnp.asarray(by), jnp.asarray(cx), jnp.asarray(cy))
        )
    exact = [
        Fraction(a) * Fraction(d) - Fraction(b) * Fraction(c)
        for a, b, c, d in zip(bx, by, cx, cy, strict=True)
    ]
    expected = np.sign([float(np.sign(float(e))) if e != 0 else 0.0 for e in exact])
    ties = (bx * cy == by * cx) & (np.asarray(exact) != 0)
    assert ties.sum() > 100  # the case the error terms are for
    np.testing.assert_array_equal(np.sign(value), expected)
