"""Thesis IV in the shipped Cornell box: the threshold's bias bounded per pixel by the
unmarked sum, the limits τ = 0 and τ = 1, the parallel path equal to the serial one,
the skip variant's limits, prefixes of the VPL set, and the VPL image against the path
tracer (two unbiased estimators of the same light)."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import vpl

from ..conftest import SEED
from . import cornell

EPSILON = 0.01
#: float32 sums on the GPU against float64 ones (relative to the pixel's total).
FLOAT32 = 1e-5


@pytest.fixture(scope="module")
def setup() -> tuple[vpl.VplScene, vpl.GBuffer, vpl.Vpls, vpl.VplImage]:
    scene, gbuffer = cornell()
    vpls = vpl.shoot(scene, 2000, SEED).first(400)
    full = vpl.full_visibility(scene, gbuffer, vpls, EPSILON, (len(vpls),))[len(vpls)]
    return scene, gbuffer, vpls, full


def _slack(image: vpl.VplImage) -> np.ndarray:
    return FLOAT32 * (image.radiance + image.unmarked) + 1e-12


@pytest.mark.gl
@pytest.mark.parametrize("tau", [0.0005, 0.002, 0.01])
def test_the_bias_is_bounded_by_the_unmarked_sum(setup: tuple, tau: float) -> None:
    scene, gbuffer, vpls, full = setup
    images = {
        mode: vpl.render(scene, gbuffer, vpls, vpl.Settings(tau, EPSILON, mode, stride=3))
        for mode in ("unoccluded", "ward", "drop", "ratio")
    }
    bright, dark = images["unoccluded"], images["drop"]
    assert bright.rays == dark.rays > 0 and bright.saved > 0
    # unoccluded adds the unmarked pairs unseen: 0 ≤ it − full ≤ unmarked, per pixel.
    excess = bright.radiance - full.radiance
    assert np.all(excess >= -_slack(bright))
    assert np.all(excess <= bright.unmarked + _slack(bright))
    # drop leaves them out: 0 ≤ full − it ≤ unmarked.
    lack = full.radiance - dark.radiance
    assert np.all(lack >= -_slack(dark)) and np.all(lack <= dark.unmarked + _slack(dark))
    # Ward's estimate and the sampled ratio lie between the two; the ratio traces a
    # third of the unmarked pairs besides.
    for mode in ("ward", "ratio"):
        estimate = images[mode].radiance
        assert np.all(estimate >= dark.radiance - _slack(dark)), mode
        assert np.all(estimate <= bright.radiance + _slack(bright)), mode
    assert images["ward"].rays == bright.rays < images["ratio"].rays < full.rays
    unmarked_pairs = full.rays - bright.rays
    assert images["ratio"].rays - bright.rays == pytest.approx(unmarked_pairs / 3, rel=0.05)
    # The ratio keeps the shadows that unoccluded fills in.
    error = {m: np.abs(images[m].radiance - full.radiance).mean() for m in images}
    assert error["ratio"] < error["unoccluded"]
    assert bright.pairs == full.pairs


@pytest.mark.gl
def test_tau_zero_traces_every_pair_and_tau_one_none(setup: tuple) -> None:
    scene, gbuffer, vpls, full = setup
    every = vpl.render(scene, gbuffer, vpls, vpl.Settings(0.0, EPSILON))
    assert every.rays == full.rays == full.pairs and every.saved == 0.0
    np.testing.assert_allclose(every.radiance, full.radiance, rtol=1e-12, atol=1e-15)
    assert np.all(every.unmarked == 0)
    none = vpl.render(scene, gbuffer, vpls, vpl.Settings(1.0, EPSILON))
    assert none.rays == 0 and none.saved == 1.0
    unoccluded = vpl.unoccluded(gbuffer, vpls, EPSILON, np.arange(len(gbuffer.position)))
    np.testing.assert_allclose(none.radiance, unoccluded, rtol=FLOAT32, atol=1e-12)
    assert np.all(none.radiance >= full.radiance - _slack(none))
    for image in (every, none):
        assert np.all(np.isfinite(image.radiance))


@pytest.mark.gl
def test_the_parallel_path_gives_the_serial_image(setup: tuple) -> None:
    scene, gbuffer, vpls, _ = setup
    for settings in (
        vpl.Settings(0.002, EPSILON),
        vpl.Settings(0.002, EPSILON, "skip", 0.5),
        vpl.Settings(0.002, EPSILON, "ratio", stride=4),
    ):
        parallel = vpl.render(scene, gbuffer, vpls, settings, seed=3)
        serial = vpl.render(scene, gbuffer, vpls, settings, seed=3, parallel=False)
        np.testing.assert_array_equal(parallel.radiance, serial.radiance)
        np.testing.assert_array_equal(parallel.traced, serial.traced)


@pytest.mark.gl
def test_skip_is_full_visibility_at_p_zero_and_drop_at_p_one(setup: tuple) -> None:
    scene, gbuffer, vpls, full = setup
    tau = 0.002
    zero = vpl.render(scene, gbuffer, vpls, vpl.Settings(tau, EPSILON, "skip", 0.0))
    np.testing.assert_allclose(zero.radiance, full.radiance, rtol=1e-12, atol=1e-15)
    assert zero.rays == full.rays
    one = vpl.render(scene, gbuffer, vpls, vpl.Settings(tau, EPSILON, "skip", 1.0))
    drop = vpl.render(scene, gbuffer, vpls, vpl.Settings(tau, EPSILON, "drop"))
    np.testing.assert_array_equal(one.radiance, drop.radiance)
    # In between it traces some of the unmarked pairs, and is unbiased: the image mean
    # over seeds comes back to full visibility's.
    half = [
        vpl.render(scene, gbuffer, vpls, vpl.Settings(tau, EPSILON, "skip", 0.5), seed=s)
        for s in range(4)
    ]
    assert drop.rays < half[0].rays < full.rays
    means = [h.radiance[gbuffer.valid].mean() for h in half]
    assert np.mean(means) == pytest.approx(full.radiance[gbuffer.valid].mean(), rel=0.01)


@pytest.mark.gl
def test_ratio_with_stride_one_is_full_visibility(setup: tuple) -> None:
    """Every unmarked pair sampled: nothing is left to estimate."""
    scene, gbuffer, vpls, full = setup
    every = vpl.render(scene, gbuffer, vpls, vpl.Settings(0.005, EPSILON, "ratio", stride=1))
    assert every.rays == full.rays
    np.testing.assert_allclose(every.radiance, full.radiance, rtol=FLOAT32, atol=1e-12)


def test_prefixes_are_the_first_vpls(setup: tuple) -> None:
    scene, gbuffer, vpls, _ = setup
    small = vpls.first(100)
    images = vpl.full_visibility(scene, gbuffer, vpls, EPSILON, (len(small), len(vpls)))
    alone = vpl.full_visibility(scene, gbuffer, small, EPSILON, (len(small),))[len(small)]
    scale = small.paths / vpls.paths
    np.testing.assert_allclose(images[len(small)].radiance, alone.radiance * scale, rtol=1e-12)
    assert images[len(small)].rays == alone.rays


def test_vpl_sets_are_whole_paths_rescaled() -> None:
    scene, _ = cornell()
    vpls = vpl.shoot(scene, 500, SEED)
    assert np.all(np.diff(vpls.path) >= 0)
    part = vpls.first(50)
    assert len(part) >= 50 and part.paths == part.path[-1] + 1
    assert len(vpls.first(49)) <= len(part)
    np.testing.assert_allclose(part.power, vpls.power[: len(part)] * vpls.paths / part.paths)
    # The light's power is carried by the depth-0 VPLs (one a path, on the light).
    light = vpls.power[vpls.depth == 0].sum(axis=0)
    np.testing.assert_allclose(light, scene.lights[0].power, rtol=1e-12)
    # Repeatable, and another seed gives other paths.
    again = vpl.shoot(scene, 500, SEED)
    np.testing.assert_array_equal(again.position, vpls.position)
    assert not np.array_equal(vpl.shoot(scene, 500, SEED + 1).position[:5], vpls.position[:5])
    dropped = vpls.dropped(0.5)
    assert 0 < len(dropped) < len(vpls)
    assert np.all(dropped.power.mean(axis=1) > 0.5 * vpls.power.mean(axis=1).max())


def test_full_visibility_agrees_with_the_path_tracer() -> None:
    """Two unbiased estimators (ε = 0) of the light the diffuse walls reflect: the VPL
    image with every shadow ray and the path tracer agree over the image."""
    scene, gbuffer = cornell()
    vpls = vpl.shoot(scene, 3000, SEED)
    full = vpl.full_visibility(scene, gbuffer, vpls, 0.0, (len(vpls),))[len(vpls)]
    reference = vpl.path_traced(scene, gbuffer, 256, SEED)
    valid = gbuffer.valid
    for channel in range(3):
        ours = full.radiance[valid, channel].mean()
        theirs = reference.radiance[valid, channel].mean()
        assert ours == pytest.approx(theirs, rel=0.03)
    # Per pixel they are close where the reference has converged (its standard error).
    relative = np.abs(full.radiance - reference.radiance)[valid].mean()
    assert relative < 0.2 * reference.radiance[valid].mean()
