"""The candidate sweep (vpl.sweep) against vpl.render, setting by setting: the second
algorithm here is render itself, which marks, traces and sums each setting on its own;
the sweep shares the marks, the contributions and the shadow rays between settings, and
reads the rays full visibility kept. Equal to the last bit on the shipped box (every
batch under PAIR_CHUNK pairs), with the same rays counted."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from shadefit import vpl

from ..conftest import SEED
from . import cornell

EPSILON = 0.01
SETTINGS = (
    vpl.Settings(0.0, EPSILON),
    vpl.Settings(0.005, EPSILON),
    vpl.Settings(0.005, EPSILON, "skip", 0.5),
    vpl.Settings(0.005, EPSILON, "ratio", stride=6),
    vpl.Settings(0.02, EPSILON, "ratio", stride=8),
    vpl.Settings(0.02, EPSILON, "ward"),
    vpl.Settings(0.02, EPSILON, "drop"),
    vpl.Settings(0.02, EPSILON, "skip", 1.0),
    vpl.Settings(1.0, EPSILON),
)


@pytest.fixture(scope="module")
def setup() -> tuple[vpl.VplScene, vpl.GBuffer, vpl.Vpls]:
    scene, gbuffer = cornell()
    return scene, gbuffer, vpl.shoot(scene, 2000, SEED).first(300)


@pytest.mark.gl
def test_every_image_is_renders(setup: tuple) -> None:
    scene, gbuffer, vpls = setup
    swept = vpl.sweep(scene, gbuffer, vpls, SETTINGS, seed=SEED)
    assert len(swept.images) == len(SETTINGS)
    for settings, image in zip(SETTINGS, swept.images, strict=True):
        alone = vpl.render(scene, gbuffer, vpls, settings, seed=SEED)
        np.testing.assert_array_equal(image.traced, alone.traced, err_msg=settings.label)
        np.testing.assert_array_equal(image.radiance, alone.radiance, err_msg=settings.label)
        np.testing.assert_array_equal(image.unmarked, alone.unmarked, err_msg=settings.label)
        assert image.pairs == alone.pairs
        assert np.isnan(image.wall_seconds)
    assert swept.images[0].rays == swept.images[0].pairs  # τ = 0: every pair
    assert swept.images[-1].rays == 0  # τ = 1: none
    assert swept.wall_seconds >= swept.cpu_seconds >= 0


@pytest.mark.gl
def test_the_kept_rays_are_read_not_traced(setup: tuple) -> None:
    scene, gbuffer, vpls = setup
    small = vpls.first(120)
    visibility = vpl.Visibility.of(gbuffer, vpls)
    full = vpl.full_visibility(scene, gbuffer, vpls, EPSILON, (len(vpls),), visibility)
    assert visibility.traced == full[len(vpls)].rays
    # A prefix's sweep reads every ray it needs from the table: it traces none.
    traced = visibility.traced
    read = vpl.sweep(scene, gbuffer, small, SETTINGS, seed=SEED, visibility=visibility)
    assert visibility.traced == traced
    fresh = vpl.sweep(scene, gbuffer, small, SETTINGS, seed=SEED)
    for a, b in zip(read.images, fresh.images, strict=True):
        np.testing.assert_array_equal(a.radiance, b.radiance)
        np.testing.assert_array_equal(a.traced, b.traced)
    # What the table holds (every pair that contributes) is what a fresh trace says.
    pixels = np.flatnonzero(gbuffer.valid)[::7]
    columns = np.arange(0, len(vpls), 11)
    known = visibility.state[columns][:, pixels] != 0
    assert known.mean() > 0.5
    kept = visibility.block(scene, pixels, columns, known)
    x = np.tile(gbuffer.position[pixels], (len(columns), 1))
    y = np.repeat(vpls.position[columns], len(pixels), axis=0)
    fresh = vpl.shadow_rays(scene, x, y).reshape(known.shape)
    np.testing.assert_array_equal(kept[known], fresh[known])
    assert visibility.traced == traced


@pytest.mark.gl
def test_an_empty_table_traces_and_keeps(setup: tuple) -> None:
    scene, gbuffer, vpls = setup
    small = vpls.first(60)
    visibility = vpl.Visibility.of(gbuffer, small)
    first = vpl.sweep(scene, gbuffer, small, SETTINGS[:2], seed=SEED, visibility=visibility)
    assert visibility.traced == first.images[0].pairs  # τ = 0 asked for every pair
    again = vpl.sweep(scene, gbuffer, small, SETTINGS[:2], seed=SEED, visibility=visibility)
    assert visibility.traced == first.images[0].pairs
    np.testing.assert_array_equal(first.images[1].radiance, again.images[1].radiance)


def test_a_table_of_other_points_is_refused(setup: tuple) -> None:
    scene, gbuffer, vpls = setup
    visibility = vpl.Visibility.of(gbuffer, vpls.first(50))
    with pytest.raises(ValueError, match="not the visibility table's set nor a prefix"):
        vpl.sweep(scene, gbuffer, vpls, SETTINGS[:1], visibility=visibility)
    other = vpl.Visibility.of(gbuffer, vpls)
    other.vpl_position[0] += 1.0
    with pytest.raises(ValueError, match="not the visibility table's set nor a prefix"):
        vpl.full_visibility(scene, gbuffer, vpls, EPSILON, (len(vpls),), other)
    moved = vpl.GBuffer(gbuffer.position + 1.0, gbuffer.normal, gbuffer.albedo, gbuffer.size)
    with pytest.raises(ValueError, match="of another G-buffer"):
        vpl.sweep(scene, moved, vpls, SETTINGS[:1], visibility=visibility)


def test_settings_share_one_epsilon_and_the_table_is_bounded(setup: tuple) -> None:
    scene, gbuffer, vpls = setup
    with pytest.raises(ValueError, match="share one ε"):
        vpl.sweep(scene, gbuffer, vpls, (vpl.Settings(0.0, 0.01), vpl.Settings(0.0, 0.02)))
    with pytest.raises(ValueError, match="at least one setting"):
        vpl.sweep(scene, gbuffer, vpls, ())
    size = vpl.MAX_VISIBILITY_PAIRS // len(vpls) + 1
    big = vpl.GBuffer(np.zeros((size, 3)), np.zeros((size, 3)), np.zeros((size, 3)), (size, 1))
    with pytest.raises(ValueError, match="pairs: fewer pixels or VPLs"):
        vpl.Visibility.of(big, vpls)


@pytest.mark.gl
def test_an_interrupt_runs_no_queued_batch(setup: tuple, monkeypatch: pytest.MonkeyPatch) -> None:
    from shadefit.vpl import _sweep

    scene, gbuffer, vpls = setup
    marked, summed = [], []
    real_mark, real_batch = _sweep.mark_pass, _sweep._batch

    def mark(*args: object) -> object:
        if len(marked) == 3:
            raise KeyboardInterrupt
        marked.append(1)
        return real_mark(*args)  # type: ignore[arg-type]

    def batch(*args: object) -> object:  # slower than the GPU: batches queue up
        summed.append(1)
        time.sleep(1.0)
        return real_batch(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(_sweep, "mark_pass", mark)
    monkeypatch.setattr(_sweep, "_batch", batch)
    with pytest.raises(KeyboardInterrupt):
        vpl.sweep(scene, gbuffer, vpls, SETTINGS[1:2], seed=SEED)
    # Three were queued when it came; the one being summed ends, the others never start.
    assert len(summed) == 1
    assert len(vpls) > 5 * vpl.BATCH


@pytest.mark.gl
def test_full_visibility_and_the_sweep_report_their_fraction_done(setup: tuple) -> None:
    from shadefit._progress import fractions

    scene, gbuffer, vpls = setup
    small = vpls.first(80)
    for run in (
        lambda: vpl.full_visibility(scene, gbuffer, small, EPSILON, (len(small),)),
        lambda: vpl.sweep(scene, gbuffer, small, SETTINGS[:2], seed=SEED),
    ):
        shares: list[float] = []
        with fractions(shares.append):
            run()
        assert shares and shares[-1] == 1.0
        assert all(0 < a <= b for a, b in itertools.pairwise(shares))
