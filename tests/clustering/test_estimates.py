"""The four solid-angle variants and the lobes (thesis III) against closed forms: at the
reference point the localized variants are the classical one; in the prototype's box
of constant walls the orientation-corrected variant meets the 2 % target up to s = 0.85
against Lambert's polygon irradiance; the extremes stay finite."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shadefit import clustering

from . import WALLS

DIFFUSE = clustering.Lobe("diffuse")
#: The issue's target: mean relative diffuse irradiance error up to s = 0.85.
TARGET = 0.02


def _random(count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    n = rng.normal(size=(count, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return u, n


def _relative(estimate: np.ndarray, exact: np.ndarray) -> float:
    return float(np.mean(np.linalg.norm(estimate - exact, axis=1) / np.linalg.norm(exact, axis=1)))


@pytest.fixture(scope="module")
def box() -> clustering.CubeTexels:
    return clustering.box_texels(1.0, WALLS, 64)


def test_at_the_reference_point_every_variant_is_the_classical_one(
    box: clustering.CubeTexels,
) -> None:
    clusters = clustering.reduce(box, 4)
    x = np.zeros((5, 3))
    _, n = _random(5, 1)
    direction, omega = clustering.solid_angles("classical", clusters, x)
    for variant in ("point", "disc", "oriented"):
        d, w = clustering.solid_angles(variant, clusters, x)
        np.testing.assert_allclose(d, direction, atol=1e-12)
        np.testing.assert_allclose(w, omega, rtol=1e-9)
    values = [clustering.shade(v, DIFFUSE, clusters, x, n) for v in clustering.VARIANTS]
    for value in values[1:]:
        np.testing.assert_allclose(value, values[0], rtol=1e-9)


def test_the_disc_is_bounded_by_a_hemisphere_and_the_point_grows_without_bound(
    box: clustering.CubeTexels,
) -> None:
    clusters = clustering.reduce(box, 1)
    wall = np.asarray(clusters.position)[0]  # the +x wall's centre
    x = wall[None] * np.array([[1 - 1e-3], [1 - 1e-6], [1 - 1e-8]])
    _, disc = clustering.solid_angles("disc", clusters, x)
    _, point = clustering.solid_angles("point", clusters, x)
    assert np.all(disc[:, 0] <= 2 * math.pi + 1e-12)
    assert disc[2, 0] == pytest.approx(2 * math.pi, rel=1e-6)
    assert np.all(point[:, 0] == 2 * math.pi)  # r²/r'² huge: bounded by 2π too
    assert np.all(np.isfinite(disc)) and np.all(np.isfinite(point))


@pytest.mark.parametrize("variant", clustering.VARIANTS)
def test_extremes_stay_finite(variant: str, box: clustering.CubeTexels) -> None:
    """x on a wall, on a cluster's own point, at the reference point; M = 1 and M = n;
    normals facing every way; glossy lobes at α → 0, e → ∞ and grazing views."""
    for side in (1, 64):
        clusters = clustering.reduce(box, side)
        on_cluster = np.asarray(clusters.position)[:3]
        x = np.concatenate(
            [on_cluster, [[1.0, 0.3, -0.2], [0.0, 0.0, 0.0], [0.999999, 0.999999, 0.0]]]
        )
        n = np.tile(np.array([[-1.0, 0.0, 0.0]]), (len(x), 1))
        v = np.tile(np.array([[0.0, 1.0, 0.0]]), (len(x), 1))  # grazing: n·v = 0
        for lobe in ("diffuse", "ggx:1e-9", "ggx:1", "phong:0", "phong:1000000"):
            value = clustering.shade(variant, clustering.Lobe.parse(lobe), clusters, x, n, v)
            assert np.all(np.isfinite(value)), (variant, side, lobe)
            assert np.all(value >= 0)


def test_clusters_behind_the_surface_send_nothing(box: clustering.CubeTexels) -> None:
    """At a point on the +x wall facing +x (into the wall), nothing of the room is in
    front of it: the localized variants give zero."""
    clusters = clustering.reduce(box, 8)
    x = np.array([[1.0 - 1e-12, 0.2, -0.1]])
    n = np.array([[1.0, 0.0, 0.0]])
    for variant in ("point", "disc", "oriented"):
        value = clustering.shade(variant, DIFFUSE, clusters, x, n)
        assert np.all(value <= 1e-9 * np.max(WALLS)), variant


@pytest.mark.slow
def test_the_oriented_variant_meets_the_target_in_the_prototypes_box() -> None:
    """The issue's target against the closed form: ≤ 2 % mean relative irradiance error
    up to s = 0.85 with 8 × 8 clusters a face, where the thesis's variants and the
    classical map are far off (the prototype's ordering)."""
    texels = clustering.box_texels(1.0, WALLS, 128)
    clusters = clustering.reduce(texels, 8)
    for s in (0.3, 0.6, 0.85):
        u, n = _random(128, int(100 * s))
        exact = clustering.box_irradiance(1.0, WALLS, s * u, n)
        error = {
            v: _relative(clustering.shade(v, DIFFUSE, clusters, s * u, n), exact)
            for v in clustering.VARIANTS
        }
        assert error["oriented"] <= TARGET, (s, error)
        assert error["classical"] > 3 * error["oriented"], (s, error)
        assert error["point"] < error["classical"] or s > 0.6, (s, error)
    # at s = 0.85 point to point is worse than no correction at all (prototype: 24–29 %)
    assert error["point"] > error["classical"]


def test_the_sh_baseline_is_exact_for_a_uniform_environment() -> None:
    """A uniform environment of radiance L gives E = πL at every normal (the cosine
    lobe's integral), which nine harmonics hold exactly."""
    texels = clustering.box_texels(1.0, np.full((6, 3), 0.7), 16)
    _, n = _random(7, 3)
    np.testing.assert_allclose(clustering.sh_irradiance(texels, n), math.pi * 0.7, rtol=1e-9)


def test_the_classical_sum_at_full_resolution_is_the_texel_sum(box: clustering.CubeTexels) -> None:
    """One texel a cluster, classical: Σ L_t max(0, n·d_t) Δω_t, written out directly."""
    clusters = clustering.reduce(box, 64)
    _, n = _random(4, 5)
    d = box.position.reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    omega = np.tile(clustering.texel_solid_angles(64).reshape(-1), 6)
    direct = (np.maximum(n @ d.T, 0.0) * omega) @ box.radiance.reshape(-1, 3)
    value = clustering.shade("classical", DIFFUSE, clusters, np.zeros((4, 3)), n)
    np.testing.assert_allclose(value, direct, rtol=1e-10)
