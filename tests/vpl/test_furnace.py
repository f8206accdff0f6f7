"""Thesis IV against the furnace's closed forms: inside a closed diffuse sphere of
radius ρ, albedo a and emitted radiance L_e, L = L_e / (1 − a) everywhere, and a clamp ε
scales the gathered part by 1 − ε/(8ρ²). The VPL sum (CPU and GPU) and the path tracer
must converge to them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shadefit import vpl

from ..conftest import SEED

RADIUS, ALBEDO, EMITTED = 1.0, 0.6, 1.0
EXACT = EMITTED / (1 - ALBEDO)
#: The tessellated sphere's G departs from 1/(4ρ²) (128 segments: 3.9e-3 measured at a
#: pixel near a pole, where the triangles are thinnest).
TESSELLATION = 5e-3
#: Standard errors a statistical check allows.
SIGMAS = 4.0


@pytest.fixture(scope="module")
def furnace() -> tuple[vpl.VplScene, vpl.GBuffer, vpl.Vpls]:
    scene = vpl.furnace_scene(RADIUS, ALBEDO, EMITTED)
    gbuffer = vpl.camera_gbuffer(scene, vpl.furnace_camera(), (8, 8))
    return scene, gbuffer, vpl.shoot(scene, 20000, SEED)


def test_closed_forms_are_the_issues_numbers() -> None:
    for epsilon, change in ((0.1, -0.0075), (0.5, -0.0375)):
        factor = vpl.furnace_clamp_factor(RADIUS, epsilon)
        assert -ALBEDO * (1 - factor) == pytest.approx(change, abs=1e-12)
    # Continuous where the clamp covers every pair (ε = 4ρ²), and 2ρ²/ε beyond.
    assert vpl.furnace_clamp_factor(1.0, 4.0) == pytest.approx(0.5)
    assert vpl.furnace_clamp_factor(1.0, 8.0) == pytest.approx(0.25)
    assert vpl.furnace_radiance(1.0, 0.6) == pytest.approx(2.5)
    with pytest.raises(ValueError, match="albedo"):
        vpl.furnace_radiance(1.0, 1.0)


def test_the_vpls_carry_the_furnaces_power(furnace: tuple) -> None:
    """Each path leaves 1/(1 − a) VPLs of its power on average (variance a/(1 − a)²)."""
    scene, _, vpls = furnace
    ratio = vpls.power[:, 0].sum() / scene.emitters.power[:, 0].sum()
    sigma = math.sqrt(ALBEDO / (1 - ALBEDO) ** 2 / vpls.paths)
    assert abs(ratio - EXACT) < SIGMAS * sigma


def test_gathered_g_is_a_quarter_over_rho_squared(furnace: tuple) -> None:
    """Given the VPLs, every pixel gathers a/π² · ΣΦ/(4ρ²): G is the same for all pairs."""
    scene, gbuffer, vpls = furnace
    full = vpl.full_visibility(scene, gbuffer, vpls, 0.0, (len(vpls),))[len(vpls)]
    expected = ALBEDO / math.pi**2 * vpls.power[:, 0].sum() / (4 * RADIUS**2)
    np.testing.assert_allclose(full.radiance[:, 0], expected, rtol=TESSELLATION)
    # Every pair contributes but a VPL on the pixel's own facet (cos θ = 0), and every
    # contributing pair is traced.
    assert full.rays == full.pairs
    assert full.pairs > 0.99 * len(vpls) * gbuffer.valid.sum()


@pytest.mark.parametrize("epsilon", [0.1, 0.5, 2.0, 6.0])
def test_clamping_scales_the_gather_by_the_closed_form(furnace: tuple, epsilon: float) -> None:
    scene, gbuffer, vpls = furnace
    images = [
        vpl.full_visibility(scene, gbuffer, vpls, e, (len(vpls),))[len(vpls)].radiance
        for e in (0.0, epsilon)
    ]
    ratio = images[1].mean() / images[0].mean()
    # |x − y|² of the VPLs (uniform on the sphere) from 64 points: the ratio's noise.
    assert ratio == pytest.approx(vpl.furnace_clamp_factor(RADIUS, epsilon), abs=0.004)


def test_the_vpl_sum_converges_to_the_furnace(furnace: tuple) -> None:
    scene, gbuffer, vpls = furnace
    full = vpl.full_visibility(scene, gbuffer, vpls, 0.0, (len(vpls),))[len(vpls)]
    radiance = EMITTED + full.radiance.mean()
    sigma = ALBEDO * math.sqrt(ALBEDO / (1 - ALBEDO) ** 2 / vpls.paths)
    assert abs(radiance - EXACT) < SIGMAS * sigma + TESSELLATION * EXACT


def test_the_path_tracer_converges_to_the_furnace(furnace: tuple) -> None:
    scene, gbuffer, _ = furnace
    reference = vpl.path_traced(scene, gbuffer, 512, SEED)
    radiance = EMITTED + reference.radiance.mean()
    sigma = math.sqrt((reference.standard_error**2).mean() / reference.radiance.size)
    assert abs(radiance - EXACT) < SIGMAS * sigma + TESSELLATION * EXACT
    assert reference.standard_error.max() < 0.1 * EXACT


@pytest.mark.gl
def test_the_gpu_gathers_what_the_cpu_does(furnace: tuple) -> None:
    """τ = 0 traces every pair: the GPU's marks and the CPU's sums give the full image."""
    scene, gbuffer, vpls = furnace
    some = vpls.first(300)
    full = vpl.full_visibility(scene, gbuffer, some, 0.1, (len(some),))[len(some)]
    image = vpl.render(scene, gbuffer, some, vpl.Settings(0.0, 0.1))
    assert image.rays == full.rays
    np.testing.assert_allclose(image.radiance, full.radiance, rtol=1e-12)
    # τ = 1 marks nothing: the GPU's float32 unoccluded sum is the image.
    unoccluded = vpl.render(scene, gbuffer, some, vpl.Settings(1.0, 0.1))
    assert unoccluded.rays == 0
    np.testing.assert_allclose(unoccluded.radiance, full.radiance, rtol=1e-5)
