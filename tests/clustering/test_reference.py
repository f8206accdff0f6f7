"""The references of thesis III against each other and against closed forms: the
per-texel sum against Lambert's polygon irradiance in the constant-wall box, and the
irradiance traced with visibility against both, in a room without occluders and with
one."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from shadefit import clustering, geometry
from shadefit.reports import load_scene
from tests.conftest import SEED

from . import WALLS, numpy_solid_angle

DIFFUSE = clustering.Lobe("diffuse")


def _points(count: int, radius: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-radius, radius, size=(count, 3))
    n = rng.normal(size=(count, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return x, n


def _relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1)


@pytest.mark.parametrize(("size", "limit"), [(32, 1e-3), (64, 3e-4)])
def test_the_texel_sum_converges_to_the_polygon_irradiance(size: int, limit: float) -> None:
    """Per-texel Van Oosterom–Strackee against Lambert's closed form, shaded points up to
    0.9 of the way to the walls, every orientation (the error is the cosine at the
    texel centre and the texels the horizon cuts)."""
    x, n = _points(48, 0.9, 7)
    reference = clustering.texel_reference(clustering.box_texels(1.0, WALLS, size), DIFFUSE, x, n)
    exact = clustering.box_irradiance(1.0, WALLS, x, n)
    assert float(np.mean(_relative(reference, exact))) < limit


def test_the_polygon_irradiance_of_a_closed_uniform_box_is_pi_l() -> None:
    x, n = _points(5, 0.9, 2)
    np.testing.assert_allclose(
        clustering.box_irradiance(1.0, np.full((6, 3), 0.5), x, n), 0.5 * math.pi, rtol=1e-9
    )


SCENE = """name = "box"
effects = ["fresnel"]
[fresnel]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.gold]
metal = "Au"
[room]
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
surface = "xp"
[surfaces.xp]
kind = "emitter"
radiance = { pattern = "constant", colour = [1.0, 0.9, 0.8] }
[surfaces.xn]
kind = "emitter"
radiance = { pattern = "constant", colour = [0.2, 0.25, 0.3] }
[surfaces.yp]
kind = "emitter"
radiance = { pattern = "constant", colour = [0.9, 0.9, 1.0] }
[surfaces.yn]
kind = "emitter"
radiance = { pattern = "constant", colour = [0.3, 0.25, 0.2] }
[surfaces.zp]
kind = "emitter"
radiance = { pattern = "constant", colour = [0.6, 0.6, 0.6] }
[surfaces.zn]
kind = "emitter"
radiance = { pattern = "constant", colour = [0.1, 0.1, 0.1] }
"""


def _room(tmp_path, extra: str = ""):  # type: ignore[no-untyped-def]
    faces = 'left = "xn"\nright = "xp"\nfloor = "yn"\nceiling = "yp"\nback = "zn"\nfront = "zp"\n'
    text = SCENE.replace('surface = "xp"\n', f'surface = "xp"\n{faces}') + extra
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return load_scene(str(path)).geometry.compile()


def test_the_traced_irradiance_matches_the_closed_form_without_occluders(tmp_path) -> None:  # type: ignore[no-untyped-def]
    compiled = _room(tmp_path)
    x, n = _points(12, 0.8, 3)
    exact = clustering.box_irradiance(1.0, WALLS, x, n)
    coarse = float(np.mean(_relative(clustering.traced_irradiance(compiled, x, n, 32), exact)))
    fine = float(np.mean(_relative(clustering.traced_irradiance(compiled, x, n, 64), exact)))
    assert coarse < 1e-2  # the effect's resolution: 0.6 % measured
    assert fine < coarse  # converging (0.60 % at 32², 0.43 % at 64² measured)


def test_the_traced_irradiance_sees_an_occluder_the_cube_map_cannot(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A black slab between the shaded point and the +y wall: the traced irradiance
    drops; the per-texel sum from a point on the other side cannot know."""
    slab = """
[surfaces.black]
kind = "emitter"
radiance = { pattern = "constant", colour = [0.0, 0.0, 0.0] }
[[shapes]]
name = "slab"
kind = "box"
size = [1.2, 0.05, 1.2]
surface = "black"
transform = { translate = [0.0, 0.5, 0.0] }
"""
    compiled = _room(tmp_path, slab)
    x = np.array([[0.0, 0.2, 0.0]])
    n = np.array([[0.0, 1.0, 0.0]])
    traced = clustering.traced_irradiance(compiled, x, n, 32)
    open_room = clustering.box_irradiance(1.0, WALLS, x, n)
    assert np.all(traced[0] < 0.5 * open_room[0])
    with pytest.raises(ValueError, match="at most"):
        clustering.traced_irradiance(compiled, np.zeros((5000, 3)), np.ones((5000, 3)), 4)


def test_texel_quads_tile_the_walls() -> None:
    """In the box seen from its centre every texel's quad lies on its wall and the quads
    of a face cover it: their areas sum to the wall's 4."""
    texels = clustering.box_texels(1.0, WALLS, 16)
    quads = clustering.texel_quads(texels).reshape(6, 16 * 16, 4, 3)
    for face in range(6):
        axis = face // 2
        np.testing.assert_allclose(np.abs(quads[face, :, :, axis]), 1.0, atol=1e-12)
        a, b, c, d = (quads[face, :, i] for i in range(4))
        area = 0.5 * np.linalg.norm(np.cross(c - a, d - b), axis=1)
        assert float(area.sum()) == pytest.approx(4.0, rel=1e-12)
    assert geometry.CUBE_FACES[0] == "+x"


def _constant_room() -> tuple[geometry.CompiledScene, dict[str, list[float]], NDArray[np.float64]]:
    """A room of six constant walls, not a cube, with its reference point off centre:
    the room's edges cut through texels of every face."""
    radiance = {
        "left": [0.9, 0.2, 0.1],
        "right": [0.1, 0.8, 0.3],
        "floor": [0.3, 0.3, 0.3],
        "ceiling": [1.0, 1.0, 0.9],
        "back": [0.2, 0.4, 0.9],
        "front": [0.6, 0.5, 0.2],
    }
    low, high = [-1.5, 0.0, -1.0], [1.5, 2.4, 1.3]
    scene = {
        "effects": [],
        "room": {"min": low, "max": high, "surface": "left", **{k: k for k in radiance}},
        "surfaces": {
            k: {"kind": "emitter", "radiance": {"pattern": "constant", "colour": v}}
            for k, v in radiance.items()
        },
        "points": {"p": {"position": [0.3, 1.1, -0.2], "cube_size": 32}},
    }
    loaded = load_scene(scene).geometry
    assert loaded is not None
    return loaded.compile(), radiance, np.array([0.3, 1.1, -0.2])


def test_the_refined_reference_meets_lamberts_closed_form() -> None:
    """The per-texel sum carries the map's discretisation (a texel across a room edge
    takes one wall's plane); refined at the edge texels it converges to the exact polygon
    irradiance (Lambert), which shares nothing with the map."""
    from shadefit.geometry._scene import room_faces

    compiled, radiance, origin = _constant_room()
    views = geometry.ViewSet("cube", tuple(geometry.cube_views(tuple(origin), 32)), compiled)  # type: ignore[arg-type]
    texels = clustering.cube_texels(geometry.traced_set(views), origin)
    rng = np.random.default_rng(SEED)
    x = origin + rng.uniform(-0.4, 0.4, size=(48, 3))
    n = rng.normal(size=(48, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    exact = np.zeros((48, 3))
    low, high = np.array([-1.5, 0.0, -1.0]), np.array([1.5, 2.4, 1.3])
    for name, corner, eu, ev in room_faces(low, high):
        polygon = np.array([corner, corner + eu, corner + eu + ev, corner + ev])
        for i in range(48):
            exact[i] += np.array(radiance[name]) * geometry.polygon_irradiance(x[i], n[i], polygon)

    def error(value: NDArray[np.float64]) -> float:
        return float(np.mean(np.linalg.norm(value - exact, axis=1) / np.linalg.norm(exact, axis=1)))

    lobe = clustering.Lobe("diffuse")
    per_texel = error(clustering.texel_reference(texels, lobe, x, n))
    assert per_texel > 2e-3  # the map's own discretisation, at 32²
    edge = clustering.edge_texels(compiled, texels)
    assert 0.02 < edge.mean() < 0.2  # only the texels across the room's edges
    refined = [
        error(clustering.refined_reference(compiled, texels, f, lobe, x, n)) for f in (2, 4, 8)
    ]
    assert refined[0] < per_texel and refined[2] < 1e-3 and refined[2] < per_texel / 5
    converged = clustering.converged_reference(
        compiled,
        texels,
        lobe,
        x,
        n,
        None,
        None,
        lambda a, b: float(np.mean(np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1))),
        1e-3,
    )
    assert converged.factor in (4, 8) and converged.convergence <= 2e-3


#: The leaves' solid angles from the map's centre against the edge texels' closed form.
TILING_TOLERANCE = 1e-12


def test_the_refinement_cells_tile_the_edge_texels_and_split_only_at_edges() -> None:
    """The quadtree's leaves seen from the map's centre cover exactly the edge texels
    (their solid angles sum to the texels' closed-form ones: no gap, no overlap, at
    every depth), and a cell is split again only where it straddles an edge: far fewer
    cells than splitting every edge texel into factor² (the uniform refinement)."""
    from shadefit.geometry._solid_angle import quad_solid_angle

    compiled, _, _ = _constant_room()
    # Off the room's rational proportions: from (0.3, 1.1, -0.2), one 256² cell's centre
    # ray runs exactly along the ceiling's edge, where Möller–Trumbore misses both walls.
    origin = np.array([0.2718, 1.0314, -0.1618])
    views = geometry.ViewSet("cube", tuple(geometry.cube_views(tuple(origin), 32)), compiled)  # type: ignore[arg-type]
    texels = clustering.cube_texels(geometry.traced_set(views), origin)
    edge = clustering.edge_texels(compiled, texels)
    expected = float(edge.sum(axis=0).ravel() @ clustering.texel_solid_angles(32).ravel())
    counts = []
    for factor in (2, 4, 8):
        quads, radiance = clustering.refinement_cells(compiled, texels, factor)
        assert quads.shape == (len(radiance), 4, 3) and np.all(radiance.max(axis=1) > 0)
        omega = np.abs(np.asarray(quad_solid_angle(origin, *(quads[:, i] for i in range(4)))))
        assert abs(float(omega.sum()) - expected) <= TILING_TOLERANCE * expected
        counts.append(len(quads))
    assert counts[0] == 4 * edge.sum()  # every edge texel is split once
    assert counts[1] < 0.75 * 16 * edge.sum() and counts[2] < 0.5 * 64 * edge.sum()
    with pytest.raises(ValueError, match="power of two"):
        clustering.refinement_cells(compiled, texels, 3)


def _scattered_quads(count: int, seed: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``count`` small square quads around the origin at 1–3 m, facing every way, and
    their radiance (every fifth zero: texels that see nothing)."""
    rng = np.random.default_rng(seed)
    centre = rng.normal(size=(count, 3))
    centre *= rng.uniform(1.0, 3.0, (count, 1)) / np.linalg.norm(centre, axis=1, keepdims=True)
    u = np.cross(centre, [0.3, 0.2, 1.0])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(centre / np.linalg.norm(centre, axis=1, keepdims=True), u)
    corners = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    quads = np.stack([centre + 0.04 * (a * u + b * w) for a, b in corners], 1)
    radiance = rng.uniform(0.0, 1.0, (count, 3))
    radiance[::5] = 0.0
    return quads, radiance


def _numpy_diffuse_sum(
    quads: NDArray[np.float64], radiance: NDArray[np.float64], x: np.ndarray, n: np.ndarray
) -> NDArray[np.float64]:
    towards = quads.mean(axis=1)[None] - x[:, None]
    towards /= np.linalg.norm(towards, axis=-1, keepdims=True)
    cos = np.maximum(np.einsum("nc,nkc->nk", n, towards), 0.0)
    return (cos * numpy_solid_angle(x, quads)) @ radiance


def test_the_quad_sum_is_numpys_own_diffuse_sum() -> None:
    """quad_sums (JAX, batched) against a second implementation in numpy: the
    irradiance Σ max(0, n·ω) Ω L over quads that some points see from behind."""
    from shadefit.clustering._reference import quad_sums
    from shadefit.fresnel import float64

    quads, radiance = _scattered_quads(2000, SEED)
    x, n = _points(40, 0.3, SEED + 1)
    with float64():
        value = quad_sums(quads, radiance, 64, DIFFUSE, x, n, None, None)
    direct = _numpy_diffuse_sum(quads, radiance, x, n)
    np.testing.assert_allclose(value, direct, rtol=1e-10, atol=1e-13)


def test_the_quad_sum_over_many_batches_is_numpys_and_shares_three_programs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """With batches of 2, 4 and 8 tiles, 2000 quads (25 tiles of those with light) are
    summed in several batches, the last padded, and the sum is still numpy's (the
    padding adds exactly nothing); other quad counts, and a point count that is not a
    multiple of the chunk, run the programs compiled for the first (one per batch size,
    not per count)."""
    from shadefit.clustering import _reference
    from shadefit.fresnel import float64

    monkeypatch.setattr(_reference, "TILE_BATCHES", (2, 4, 8))
    quads, radiance = _scattered_quads(2000, SEED + 2)
    x, n = _points(37, 0.3, SEED + 3)
    with float64():
        before = _reference._texel_sum._cache_size()
        value = _reference.quad_sums(quads, radiance, 64, DIFFUSE, x, n, None, None)
        np.testing.assert_allclose(
            value, _numpy_diffuse_sum(quads, radiance, x, n), rtol=1e-10, atol=1e-13
        )
        for count in (1990, 1560, 1537, 70):
            again = _reference.quad_sums(
                quads[:count], radiance[:count], 64, DIFFUSE, x[:20], n[:20], None, None
            )
            np.testing.assert_allclose(
                again,
                _numpy_diffuse_sum(quads[:count], radiance[:count], x[:20], n[:20]),
                rtol=1e-10,
                atol=1e-13,
            )
    assert _reference._texel_sum._cache_size() - before <= 3
