"""Thesis IV at its extremes, against closed forms: a point light over a plane, a
rectangular light's direct light (Lambert's polygon formula), a VPL on the shaded point
or in its plane, lights behind surfaces, black and white surfaces; and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shadefit import vpl
from shadefit.geometry import Light, Transform, polygon_irradiance

from ..conftest import SEED

UP = np.array([[0.0, 1.0, 0.0]])
DOWN = -UP


def _floor(albedo: float, lights: tuple[Light, ...]) -> vpl.VplScene:
    """A 20 m square floor at y = 0 facing up, alone (light that leaves is lost)."""
    a, b, c, d = (
        np.array(p, float) for p in ([-10, 0, -10], [-10, 0, 10], [10, 0, 10], [10, 0, -10])
    )
    triangles = np.array([[a, b, c], [a, c, d]])
    return vpl.VplScene(triangles, np.full((2, 3), albedo), np.zeros(2, np.int32), lights)


def test_a_point_light_over_a_plane() -> None:
    """An isotropic VPL of power Φ at height h: L = ρ/π · Φ/(4π) · cos θ / d²."""
    x = np.array([[0.3, 0.0, -0.2]])
    y = np.array([[0.0, 2.0, 0.0]])
    d2 = float(((y - x) ** 2).sum())
    cos = 2.0 / math.sqrt(d2)
    c = vpl.pair_contributions(
        x, UP, np.full((1, 3), 0.5), y, np.zeros((1, 3)), np.ones((1, 3)), 0.0
    )
    np.testing.assert_allclose(c, 0.5 / math.pi * cos / (4 * math.pi * d2), rtol=1e-14)


def test_degenerate_pairs_send_nothing() -> None:
    albedo, power = np.ones((1, 3)), np.ones((1, 3))
    x = np.zeros((1, 3))
    for y, ny in (
        (x, UP),  # a VPL on the shaded point
        (np.array([[1.0, 0.0, 0.0]]), UP),  # x and y on one plane
        (np.array([[0.0, 1.0, 0.0]]), UP),  # a VPL facing away (a light behind a surface)
        (np.array([[0.0, -1.0, 0.0]]), UP),  # behind x
    ):
        for epsilon in (0.0, 0.01):
            c = vpl.pair_contributions(x, UP, albedo, y, ny, power, epsilon)
            assert np.all(c == 0.0)
    # Unclamped and very close: large, finite.
    near = vpl.pair_contributions(x, UP, albedo, np.array([[0.0, 1e-9, 0.0]]), DOWN, power, 0.0)
    assert np.all(np.isfinite(near)) and near.max() > 1e15
    with pytest.raises(ValueError, match="clamp"):
        vpl.pair_contributions(x, UP, albedo, x, UP, power, -1.0)


def test_a_rectangular_lights_direct_light_is_lamberts() -> None:
    """A rectangle of power Φ facing down over a black floor: the depth-0 VPLs and the
    path tracer both give ρ/π · L · E(polygon), L = Φ/(πA)."""
    light = Light(
        "panel", "rect", (10.0, 10.0, 10.0), size=(1.0, 0.5), transform=Transform((0.2, 1.5, 0.0))
    )
    scene = _floor(0.0, (light,))  # black floor: only the light's own VPLs carry light
    camera_points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [-2.0, 0.0, 1.0]])
    corners = np.array([[-0.3, 1.5, -0.25], [0.7, 1.5, -0.25], [0.7, 1.5, 0.25], [-0.3, 1.5, 0.25]])
    radiance = 10.0 / (math.pi * 0.5)
    albedo = 0.7
    expected = np.array(
        [
            albedo / math.pi * polygon_irradiance(p, [0, 1, 0], corners, radiance)
            for p in camera_points
        ]
    )
    gbuffer = vpl.GBuffer(camera_points, np.repeat(UP, 3, 0), np.full((3, 3), albedo), (3, 1))
    vpls = vpl.shoot(scene, 40000, SEED)
    assert np.all(vpls.depth == 0)  # the black floor leaves no VPL
    full = vpl.full_visibility(scene, gbuffer, vpls, 0.0, (len(vpls),))[len(vpls)]
    np.testing.assert_allclose(full.radiance[:, 0], expected, rtol=0.02)
    reference = vpl.path_traced(scene, gbuffer, 8192, SEED)
    np.testing.assert_allclose(reference.radiance[:, 0], expected, rtol=0.02)
    assert np.all(np.abs(reference.radiance[:, 0] - expected) < 5 * reference.standard_error[:, 0])


def test_a_light_below_the_floor_lights_nothing() -> None:
    light = Light("under", "point", (5.0, 5.0, 5.0), position=(0.0, -1.0, 0.0))
    scene = _floor(0.8, (light,))
    gbuffer = vpl.GBuffer(np.zeros((1, 3)), UP, np.full((1, 3), 0.8), (1, 1))
    vpls = vpl.shoot(scene, 200, SEED)
    full = vpl.full_visibility(scene, gbuffer, vpls, 0.0, (len(vpls),))[len(vpls)]
    # Surfaces are two-sided: the light's VPLs land on the floor's underside, in x's
    # plane up to Embree's float32 hit points (1e-7 m), so they send x next to nothing.
    assert full.radiance.max() < 1e-12
    assert vpl.path_traced(scene, gbuffer, 64, SEED).radiance.max() < 1e-12


@pytest.mark.parametrize("albedo", [0.0, 1.0])
def test_black_and_white_furnaces_stay_finite(albedo: float) -> None:
    """Albedo 0: only the emitters' VPLs, and no light reflected. Albedo 1: every path
    walks to the depth limit (L_e/(1 − a) is infinite; the sum is bounded by it)."""
    scene = vpl.furnace_scene(1.0, albedo, 1.0, segments=32)
    gbuffer = vpl.camera_gbuffer(scene, vpl.furnace_camera(), (4, 4))
    vpls = vpl.shoot(scene, 64, SEED)
    if albedo == 0.0:
        assert np.all(vpls.depth == 0) and len(vpls) == 64
        assert not gbuffer.valid.any()
    else:
        assert vpls.depth.max() == vpl.MAX_DEPTH
        assert len(vpls) == 64 * (vpl.MAX_DEPTH + 1)
    full = vpl.full_visibility(
        scene, gbuffer, vpls.first(min(len(vpls), 500)), 0.1, (500 if albedo else 64,)
    )
    image = next(iter(full.values())).radiance
    assert np.all(np.isfinite(image))
    reference = vpl.path_traced(scene, gbuffer, 4, SEED)
    assert np.all(np.isfinite(reference.radiance))
    if albedo == 0.0:
        assert np.all(image == 0.0) and np.all(reference.radiance == 0.0)
    else:  # about MAX_DEPTH bounces of L_e each
        assert 0.5 * vpl.MAX_DEPTH < reference.radiance.mean() < 1.5 * vpl.MAX_DEPTH


def test_bad_input_is_refused_with_its_name() -> None:
    for kwargs, match in (
        ({"tau": 1.5, "epsilon": 0.0}, "τ"),
        ({"tau": 0.1, "epsilon": -1.0}, "ε"),
        ({"tau": 0.1, "epsilon": float("nan")}, "ε"),
        ({"tau": 0.1, "epsilon": 0.0, "mode": "maybe"}, "mode"),
        ({"tau": 0.1, "epsilon": 0.0, "mode": "skip", "p": 2.0}, "p"),
        ({"tau": 0.1, "epsilon": 0.0, "mode": "ratio", "stride": 0}, "stride"),
    ):
        with pytest.raises(ValueError, match=match):
            vpl.Settings(**kwargs)
    scene = vpl.furnace_scene(1.0, 0.5, 1.0, segments=16)
    with pytest.raises(ValueError, match="light paths"):
        vpl.shoot(scene, 0, SEED)
    with pytest.raises(ValueError, match="light paths"):
        vpl.shoot(scene, vpl.MAX_PATHS + 1, SEED)
    with pytest.raises(ValueError, match="pixels"):
        vpl.camera_gbuffer(scene, vpl.furnace_camera(), (1024, 1024))
    with pytest.raises(ValueError, match="samples"):
        vpl.path_traced(scene, vpl.camera_gbuffer(scene, vpl.furnace_camera(), (2, 2)), 0, SEED)
    with pytest.raises(ValueError, match="positive"):
        vpl.shoot(scene, 10, SEED).first(0)
    dark = vpl.VplScene(scene.triangles, scene.albedo, scene.shape)
    with pytest.raises(ValueError, match="no lights"):
        vpl.shoot(dark, 10, SEED)
    with pytest.raises(ValueError, match="albedo"):
        vpl.VplScene(scene.triangles, scene.albedo + 1, scene.shape)
