"""The cheap models (thesis I): closed forms, limits, the dispatcher and the GLSL twins."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fresnel
from shadefit.fresnel import (
    F82_COS,
    exact_rgb,
    f82,
    f82_a,
    f82_a_from_tint,
    f82_tint,
    gulbrandsen,
    gulbrandsen_from_nk,
    gulbrandsen_to_nk,
    lazanyi,
    lazanyi_int,
    schlick,
    whole_power,
)

C = np.linspace(0, 1, 101)


def test_schlick_and_lazanyi_closed_forms() -> None:
    np.testing.assert_allclose(np.asarray(schlick(C, 0.04)), 0.04 + 0.96 * (1 - C) ** 5, rtol=1e-12)
    expected = 0.9 + 0.1 * (1 - C) ** 5 - 0.2 * C * (1 - C) ** 3.7
    np.testing.assert_allclose(np.asarray(lazanyi(C, 0.9, 0.2, 3.7)), expected, atol=1e-13)


def test_lazanyi_ends_and_small_alpha() -> None:
    # F0 at normal incidence, 1 at grazing, for any a and α: the correction vanishes there.
    assert float(lazanyi(1.0, 0.5, 0.3, 0.5)) == 0.5 and float(lazanyi(0.0, 0.5, 0.3, 0.5)) == 1.0
    assert np.all(np.isfinite(np.asarray(lazanyi(C, 0.5, 0.3, 1e-3))))
    # Clamping: outside [0, 1] the ends hold.
    assert float(lazanyi(1.5, 0.5, 0.3, 2.0)) == 0.5 and float(lazanyi(-1, 0.5, 0.3, 2.0)) == 1.0


@pytest.mark.parametrize("exponent", [0, 1, 2, 5, 6, 13, 32, 63])
def test_whole_power_is_repeated_multiplication(exponent: int) -> None:
    base = np.linspace(0, 1, 17)
    expected = np.ones_like(base)
    for _ in range(exponent):
        expected = expected * base
    np.testing.assert_allclose(np.asarray(whole_power(base, exponent)), expected, rtol=1e-13)


def test_lazanyi_int_per_channel_matches_real_alpha() -> None:
    alpha = np.array([3, 8, 21])
    f0, a = np.array([0.9, 0.6, 0.3]), np.array([0.2, -0.1, 0.5])
    np.testing.assert_allclose(
        np.asarray(lazanyi_int(C[:, None], f0, a, alpha)),
        np.asarray(lazanyi(C[:, None], f0, a, alpha.astype(float))),
        atol=1e-13,
    )
    with pytest.raises(ValueError, match=r"`alpha` must hold whole numbers"):
        lazanyi_int(C, 0.5, 0.3, 2.5)
    with pytest.raises(ValueError, match=r"`alpha` must lie in \[0, 63\]"):
        lazanyi_int(C, 0.5, 0.3, np.array([64]))


def test_f82_meets_the_exact_curve_at_one_seventh() -> None:
    n, k = np.array([0.18, 1.4, 2.9]), np.array([3.4, 7.6, 3.1])
    f0 = np.asarray(fresnel.normal_incidence_reflectance(n, k))
    exact = np.asarray(fresnel.conductor_reflectance(F82_COS, n, k))
    a = np.asarray(f82_a(f0, exact))
    np.testing.assert_allclose(np.asarray(f82(F82_COS, f0, a)), exact, atol=1e-14)
    np.testing.assert_allclose(np.asarray(f82(C[:, None], f0, a)), lazanyi(C[:, None], f0, a, 6.0))
    tint = np.asarray(f82_tint(f0, exact))
    np.testing.assert_allclose(np.asarray(f82_a_from_tint(f0, tint)), a, rtol=1e-12)


def test_gulbrandsen_round_trip_and_limits() -> None:
    n = np.array([0.18, 0.27, 1.2, 2.9])
    k = np.array([3.4, 2.8, 7.0, 3.1])
    r, g = gulbrandsen_from_nk(n, k)
    n2, k2 = gulbrandsen_to_nk(r, g)
    np.testing.assert_allclose(np.asarray(n2), n, rtol=1e-6)
    np.testing.assert_allclose(np.asarray(k2), k, rtol=1e-6)
    # Normal incidence reproduces r for any g (Gulbrandsen 2014, §3).
    for edge in (0.0, 0.4, 1.0):
        np.testing.assert_allclose(np.asarray(gulbrandsen(1.0, r, edge)), r, rtol=1e-12)
    # g = 0: a dielectric (k = 0) with that r.
    n0, k0 = gulbrandsen_to_nk(0.04, 0.0)
    assert float(k0) == pytest.approx(0.0, abs=1e-7) and float(n0) == pytest.approx(1.5)


def test_exact_rgb_is_the_conductor() -> None:
    np.testing.assert_array_equal(
        np.asarray(exact_rgb(C, 0.2, 3.0)), np.asarray(fresnel.conductor_reflectance(C, 0.2, 3.0))
    )


def test_glsl_sources_resolve_dependencies_once() -> None:
    text = fresnel.glsl_source(["sf_gulbrandsen", "sf_exact_rgb", "sf_lazanyi", "sf_f82"])
    for function in ("sf_conductor", "sf_schlick"):
        assert text.count(f"vec3 {function}(") == 1
    assert text.index("vec3 sf_conductor(") < text.index("vec3 sf_gulbrandsen(")
    assert text.index("vec3 sf_schlick(") < text.index("vec3 sf_lazanyi(")
    assert "// requires:" not in text
    with pytest.raises(ValueError, match="not a GLSL function name"):
        fresnel.glsl_source(["../evil"])
