"""The texel sums' tiles (clustering/_tiles.py): what a tile holds, when a tile is behind a
plane, the k-d order; and that the sums that leave tiles out are still every term's
sum, against numpy implementations of the lobes written from the papers' formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from shadefit import clustering
from shadefit.clustering import _reference, _tiles
from shadefit.fresnel import float64
from tests.conftest import SEED

from . import numpy_solid_angle

F64 = NDArray[np.float64]


def _quads(count: int, seed: int) -> tuple[F64, F64]:
    """``count`` small squares on the sphere of radius 2 round the origin, each facing
    it, and their radiance (every seventh zero)."""
    rng = np.random.default_rng(seed)
    centre = rng.normal(size=(count, 3))
    centre *= 2.0 / np.linalg.norm(centre, axis=1, keepdims=True)
    u = np.cross(centre, [0.3, 0.2, 1.0])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(centre / 2.0, u)
    corners = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    quads = np.stack([centre + 0.03 * (a * u + b * w) for a, b in corners], 1)
    radiance = rng.uniform(0.1, 1.0, (count, 3))
    radiance[::7] = 0.0
    return quads, radiance


def test_a_sphere_wholly_behind_the_plane_is_behind_and_one_touching_it_is_not() -> None:
    x = np.zeros((1, 3))
    for scale in (1.0, 3.0):  # the plane's normal need not be unit
        plane = np.array([[0.0, 0.0, scale]])
        centre = np.array([[0.0, 0.0, -2.0], [0.0, 0.0, -2.0], [0.0, 0.0, -2.0], [0, 0, 2.0]])
        radius = np.array([1.0, 2.0, 2.5, 1.0])
        assert _tiles.behind(plane, x, centre, radius).tolist() == [[True, False, False, False]]
    # Within the margin of the plane: not behind.
    near = np.array([[0.0, 0.0, -1.0 - 1e-12]])
    assert not _tiles.behind(np.array([[0.0, 0.0, 1.0]]), x, near, np.array([1.0]))[0, 0]


def test_the_tiles_hold_every_lit_quad_once_and_pad_with_terms_of_zero() -> None:
    quads, radiance = _quads(1000, SEED)
    tiled = _tiles.tiles(quads, radiance)
    lit = np.any(radiance != 0, axis=1)
    assert tiled.occupied == -(-int(lit.sum()) // _tiles.TILE)
    flat_quads = tiled.quads.reshape(-1, 4, 3)
    flat_light = tiled.radiance.reshape(-1, 3)
    real = np.any(flat_light != 0, axis=1)
    assert real.sum() == lit.sum()

    def rows(a: F64) -> list[tuple[float, ...]]:
        return sorted(map(tuple, a.reshape(len(a), -1)))

    assert rows(flat_quads[real]) == rows(quads[lit])
    assert rows(flat_light[real]) == rows(radiance[lit])
    # Padding: four equal corners and no light, and the whole last tile.
    padding = flat_quads[~real]
    assert np.all(padding == padding[:, :1]) and not np.any(tiled.radiance[-1])
    # Every quad's centre is inside its tile's sphere.
    centres = tiled.centres[: tiled.occupied]
    inside = np.linalg.norm(centres - tiled.centre[:, None], axis=-1)
    mask = np.any(tiled.radiance[: tiled.occupied] != 0, axis=-1)
    assert np.all(inside[mask] <= tiled.radius[:, None].repeat(_tiles.TILE, 1)[mask] * (1 + 1e-12))
    np.testing.assert_array_equal(tiled.centres, tiled.quads.mean(axis=2))


def test_no_lit_quad_makes_no_tile() -> None:
    quads, radiance = _quads(10, SEED)
    assert _tiles.tiles(quads, np.zeros_like(radiance)).occupied == 0
    assert _tiles.tiles(np.zeros((0, 4, 3)), np.zeros((0, 3))).occupied == 0


def test_the_kd_order_keeps_each_octant_of_a_grid_together() -> None:
    """On a shuffled 4 × 4 × 4 grid each leaf of 8 is one 2 × 2 × 2 block; on a 40 × 40
    grid (no power of two) each tile of 64 is as compact as an 8 × 8 block."""
    grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    shuffled = grid[np.random.default_rng(SEED).permutation(len(grid))]
    order = _tiles.kd_order(shuffled, 8)
    assert sorted(order.tolist()) == list(range(len(grid)))
    walk = shuffled[order]
    for start in range(0, 64, 8):
        block = np.floor(walk[start : start + 8] / 2.0)
        assert len({tuple(b) for b in block}) == 1
    assert len(_tiles.kd_order(np.zeros((0, 3)), 8)) == 0
    assert _tiles.kd_order(np.zeros((5, 3)), 8).tolist() == [0, 1, 2, 3, 4]
    plane = np.stack(np.meshgrid(np.arange(40.0), np.arange(40.0), indexing="ij"), -1)
    points = np.column_stack([plane.reshape(-1, 2), np.zeros(1600)])
    tiled = points[_tiles.kd_order(points, 64)][: 1600 // 64 * 64].reshape(-1, 64, 3)
    reach = np.linalg.norm(tiled - tiled.mean(axis=1, keepdims=True), axis=-1).max(axis=1)
    assert np.all(reach <= 0.5 * math.hypot(8, 8) * 1.15)  # an 8 × 8 block's: 5.0


def _numpy_sum(lobe: clustering.Lobe, quads: F64, radiance: F64, x: F64, n: F64, v: F64) -> F64:
    """Every term's sum: the lobes of clustering/_lobes.py's docstring (Lafortune and
    Willems 1994; Walter et al. 2007 eqs. 33–34 with Heitz 2014's height-correlated
    Smith), widened for a 64² map's texels, at each quad's centre."""
    towards = quads.mean(axis=1)[None] - x[:, None]
    towards /= np.linalg.norm(towards, axis=-1, keepdims=True)
    omega = numpy_solid_angle(x, quads)
    cos_light = np.einsum("nc,nkc->nk", n, towards)
    widen = float(np.max(clustering.texel_solid_angles(64)))
    if lobe.kind == "phong":
        e = 1.0 / (1.0 / lobe.parameter + 0.36 * widen)
        r = 2.0 * np.sum(n * v, axis=1, keepdims=True) * n - v
        along = np.maximum(np.einsum("nc,nkc->nk", r, towards), 0.0)
        weight = (e + 2) / (2 * math.pi) * along**e * np.maximum(cos_light, 0.0)
    else:
        a2 = lobe.parameter**2 + 0.5 * widen
        h = towards + v[:, None]
        h /= np.linalg.norm(h, axis=-1, keepdims=True)
        cos_h = np.einsum("nc,nkc->nk", n, h)
        d = a2 / (math.pi * (cos_h**2 * (a2 - 1) + 1) ** 2)
        cos_view = np.sum(n * v, axis=1)[:, None]

        def smith(c: F64) -> F64:
            return (np.sqrt(1 + a2 * (1 - c * c) / (c * c)) - 1) / 2

        safe = np.where(cos_light > 0, cos_light, 1.0)
        g2 = 1 / (1 + smith(safe) + smith(cos_view))
        weight = np.where(cos_light > 0, d * g2 / (4 * cos_view), 0.0)
    return (weight * omega) @ radiance


@pytest.mark.parametrize("lobe", ["phong:64", "ggx:0.3"])
def test_a_sum_that_leaves_out_the_tiles_behind_is_every_terms_sum(
    lobe: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Points near the centre facing up, viewed from above: the tiles below their
    horizons (and, for Phong, behind their mirror directions) are left out (counted at
    the gather), and the sum is numpy's over every quad."""
    quads, radiance = _quads(12000, SEED + 1)
    rng = np.random.default_rng(SEED + 2)
    x = rng.uniform(-0.2, 0.2, (40, 3))
    n = np.tile([0.0, 0.0, 1.0], (40, 1)) + rng.normal(0.0, 0.05, (40, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = np.tile([0.6, 0.0, 0.8], (40, 1))
    gathered = []
    gather = _reference._gather

    def counted(index, *arrays):  # type: ignore[no-untyped-def]
        gathered.append(int(np.sum(np.asarray(index) < len(arrays[0]) - 1)))
        return gather(index, *arrays)

    monkeypatch.setattr(_reference, "_gather", counted)
    parsed = clustering.Lobe.parse(lobe)
    with float64():
        value = _reference.quad_sums(quads, radiance, 64, parsed, x, n, v, None)
    np.testing.assert_allclose(value, _numpy_sum(parsed, quads, radiance, x, n, v), rtol=1e-11)
    chunks = -(-len(x) // _reference.REFERENCE_CHUNK)
    every = chunks * _tiles.tiles(quads, radiance).occupied
    share = sum(gathered) / every
    # Without the tiles left out: 1. Every term's share that is not 0: 0.39 (Phong),
    # 0.50 (GGX); the tiles kept 0.57 and 0.65 when this test was written.
    assert share < (0.7 if parsed.kind == "phong" else 0.8)


def test_a_point_that_sees_every_quad_from_behind_sums_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A ceiling of 40 × 40 quads at z = 1 above points facing down: every tile is below
    their horizons, no program runs, and the sum is 0."""
    step = 0.05
    grid = np.stack(np.meshgrid(np.arange(40.0), np.arange(40.0), indexing="ij"), -1)
    low = grid.reshape(-1, 2) * step - 1.0
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    quads = np.stack(
        [np.column_stack([low + step * np.array(c), np.ones(len(low))]) for c in corners], 1
    )
    radiance = np.ones((len(quads), 3))
    calls = []
    monkeypatch.setattr(_reference, "_gather", lambda *a: calls.append(a))
    x = np.random.default_rng(SEED).uniform(-0.5, 0.5, (20, 3))
    with float64():
        value = _reference.quad_sums(
            quads,
            radiance,
            64,
            clustering.Lobe("diffuse"),
            x,
            np.tile([0.0, 0.0, -1.0], (20, 1)),
            None,
            None,
        )
    assert not calls and np.all(value == 0.0)
