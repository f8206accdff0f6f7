"""Dielectric Fresnel and the glass registry (issue 29) against independent references:
50-digit mpmath from the complex amplitudes, closed forms (normal incidence, Brewster,
the critical angle), energy conservation, and the glass makers' published n_d and V_d."""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import mpmath
import numpy as np
import pytest

from shadefit.fresnel import (
    DataError,
    RangeError,
    UnknownNameError,
    abbe_number,
    brewster_cosine,
    critical_cosine,
    dielectric_fresnel,
    dielectric_reflectance,
    glass_registry,
    load_glass,
    refraction_cosine,
)
from tests.conftest import SEED

#: Against the 50-digit reference, in float64 and float32.
FLOAT64_TOLERANCE = 1e-13
FLOAT32_TOLERANCE = 2e-6
#: |R + T − 1| in float64.
CONSERVATION_TOLERANCE = 1e-14
REFERENCE_DIGITS = 50
#: Relative indices of the tests: both sides of every glass one meets, and the extremes.
#: Each float32-representable, so that both precisions see the same input (near the
#: critical angle the coefficients are as steep as a square root).
ETAS = tuple(
    float(np.float32(eta)) for eta in (1 / 2.4, 1 / 1.5, 1 / 1.0001, 1.0001, 1.33, 1.5, 2.4, 10.0)
)


def mpmath_fresnel(c: float, eta: float) -> tuple[float, float, float, float]:
    """(Rs, Rp, Ts, Tp) from the angles themselves: θ_t = asin(sinθ / η) (Snell), the
    amplitudes of Born & Wolf §1.5.2 eq. 20–21 in the angle form (Fresnel's own:
    rs = −sin(θ−θt)/sin(θ+θt), rp = tan(θ−θt)/tan(θ+θt), ts = 2 sinθt cosθ / sin(θ+θt),
    tp = ts / cos(θ−θt)), and T = (η cosθt / cosθ) |t|²; past the critical angle, R = 1."""
    with mpmath.workdps(REFERENCE_DIGITS):
        c_, eta_ = mpmath.mpf(c), mpmath.mpf(eta)
        theta = mpmath.acos(c_)
        s_t = mpmath.sin(theta) / eta_
        if s_t >= 1:
            return 1.0, 1.0, 0.0, 0.0
        if c_ == 0:
            return 1.0, 1.0, 0.0, 0.0
        theta_t = mpmath.asin(s_t)
        if theta == 0:  # the normal: the limits of the angle forms
            r = (1 - eta_) / (1 + eta_)
            t2 = eta_ * (2 / (1 + eta_)) ** 2
            return float(r * r), float(r * r), float(t2), float(t2)
        plus, minus = theta + theta_t, theta - theta_t
        rs = -mpmath.sin(minus) / mpmath.sin(plus)
        rp = mpmath.tan(minus) / mpmath.tan(plus)
        ts = 2 * mpmath.sin(theta_t) * mpmath.cos(theta) / mpmath.sin(plus)
        tp = ts / mpmath.cos(minus)
        beam = eta_ * mpmath.cos(theta_t) / mpmath.cos(theta)
        return float(rs**2), float(rp**2), float(beam * ts**2), float(beam * tp**2)


def _cosines() -> np.ndarray:
    rng = np.random.default_rng(SEED)
    c = np.concatenate(
        [[0.0, 1e-12, 1e-7, 0.5, 1 - 1e-7, 1.0], rng.uniform(0, 1, 200), rng.uniform(0, 1e-3, 20)]
    )
    return c.astype(np.float32).astype(np.float64)  # the same inputs in both precisions


@pytest.fixture(scope="module")
def reference() -> dict[float, tuple[np.ndarray, np.ndarray]]:
    c = _cosines()
    return {eta: (c, np.array([mpmath_fresnel(float(x), eta) for x in c])) for eta in ETAS}


def test_float64_matches_mpmath(reference: dict[float, tuple[np.ndarray, np.ndarray]]) -> None:
    for eta, (c, want) in reference.items():
        got = np.stack(dielectric_fresnel(jnp.asarray(c, jnp.float64), jnp.float64(eta)), -1)
        assert got.dtype == np.float64
        error = np.abs(got - want)
        assert error.max() <= FLOAT64_TOLERANCE, (eta, c[np.argmax(error.max(1))], error.max())


def test_float32_matches_mpmath(reference: dict[float, tuple[np.ndarray, np.ndarray]]) -> None:
    for eta, (c, want) in reference.items():
        c32 = jnp.asarray(c, jnp.float32)
        got = np.stack(dielectric_fresnel(c32, jnp.float32(eta)), -1)
        assert got.dtype == np.float32
        assert np.all(np.isfinite(got))
        error = np.abs(got.astype(np.float64) - want)
        assert error.max() <= FLOAT32_TOLERANCE, (eta, error.max())


@pytest.mark.parametrize("eta", ETAS)
def test_energy_is_conserved(eta: float) -> None:
    """R + T = 1 per polarisation: T comes from the transmitted amplitude, not 1 − R."""
    c = jnp.linspace(0.0, 1.0, 4097, dtype=jnp.float64)
    f = dielectric_fresnel(c, jnp.float64(eta))
    for r, t in ((f.rs, f.ts), (f.rp, f.tp)):
        assert np.abs(np.asarray(r + t) - 1).max() <= CONSERVATION_TOLERANCE
    assert np.all(np.asarray(f.rs) >= np.asarray(f.rp) - 1e-16)  # Rs ≥ Rp at every angle


def test_normal_incidence_closed_form() -> None:
    for eta in ETAS:
        f = dielectric_fresnel(jnp.float64(1.0), jnp.float64(eta))
        want = ((eta - 1) / (eta + 1)) ** 2
        assert float(f.rs) == pytest.approx(want, rel=1e-15, abs=1e-16)
        assert float(f.rp) == pytest.approx(want, rel=1e-15, abs=1e-16)
        assert float(f.transmittance) == pytest.approx(4 * eta / (1 + eta) ** 2, abs=1e-15)


@pytest.mark.parametrize("eta", [1 / 1.5, 1.33, 1.5, 2.4])
def test_brewster_angle(eta: float) -> None:
    """tan θ_B = η: Rp vanishes there, on either side of the interface, and not nearby."""
    c = brewster_cosine(jnp.float64(eta))
    assert float(c) == pytest.approx(math.cos(math.atan(eta)), abs=1e-15)
    f = dielectric_fresnel(c, jnp.float64(eta))
    assert float(f.rp) <= 1e-30
    assert float(f.tp) == pytest.approx(1.0, abs=1e-15)
    for step in (-1e-3, 1e-3):
        assert float(dielectric_fresnel(c + step, jnp.float64(eta)).rp) > 1e-8


@pytest.mark.parametrize("n", [1.33, 1.5, 1.7682, 2.4])
def test_total_internal_reflection_past_the_critical_angle(n: float) -> None:
    eta = 1 / n
    c_crit = float(critical_cosine(jnp.float64(eta)))
    assert c_crit == pytest.approx(math.cos(math.asin(eta)), abs=1e-15)
    beyond = jnp.linspace(0.0, c_crit * (1 - 1e-9), 257, dtype=jnp.float64)
    f = dielectric_fresnel(beyond, jnp.float64(eta))
    np.testing.assert_array_equal(np.asarray(f.rs), 1.0)
    np.testing.assert_array_equal(np.asarray(f.rp), 1.0)
    np.testing.assert_array_equal(np.asarray(f.transmittance), 0.0)
    np.testing.assert_array_equal(np.asarray(refraction_cosine(beyond, eta)), 0.0)
    # Just inside the critical angle light gets out, and T rises continuously from 0.
    inside = dielectric_fresnel(jnp.float64(c_crit * (1 + 1e-6)), jnp.float64(eta))
    assert 0 < float(inside.transmittance) < 0.05
    assert critical_cosine(jnp.float64(n)) == 0.0  # from the thin side: no critical angle


def test_snell_against_mpmath() -> None:
    c = _cosines()
    for eta in ETAS:
        got = np.asarray(refraction_cosine(jnp.asarray(c, jnp.float64), jnp.float64(eta)))
        with mpmath.workdps(REFERENCE_DIGITS):
            want = [
                float(mpmath.sqrt(1 - s2)) if s2 < 1 else 0.0
                for s2 in ((1 - mpmath.mpf(x) ** 2) / mpmath.mpf(eta) ** 2 for x in c)
            ]
        assert np.abs(got - want).max() <= FLOAT64_TOLERANCE


def test_agrees_with_the_conductor_formulation_at_k_zero() -> None:
    """A second algorithm: the complex-IOR conductor formula at k = 0 (thesis I's)."""
    c = jnp.asarray(_cosines(), jnp.float64)
    for eta in ETAS:
        mine = np.asarray(dielectric_fresnel(c, jnp.float64(eta)).reflectance)
        theirs = np.asarray(dielectric_reflectance(c, jnp.float64(eta)))
        assert np.abs(mine - theirs).max() <= 1e-13


def test_extremes_stay_finite() -> None:
    c = jnp.asarray([-0.5, 0.0, 1e-30, 0.5, 1.0, 1.5], jnp.float64)
    for eta in (1e-6, 1.0, 1e6):
        f = dielectric_fresnel(c, jnp.float64(eta))
        for value in f:
            v = np.asarray(value)
            assert np.all(np.isfinite(v)) and np.all((v >= 0) & (v <= 1))
    same = dielectric_fresnel(jnp.asarray([1e-3, 0.5, 1.0], jnp.float64), 1.0)
    np.testing.assert_allclose(np.asarray(same.transmittance), 1.0, atol=1e-15)


# Published glass data: n_d to 5 decimals and V_d to 2, from SCHOTT's data sheets (N-BK7:
# 1.51680, 64.17; N-SF11: 1.78472, 25.68), Malitson 1965 for fused silica (1.45846,
# V_d 67.8) and Malitson & Dodge 1972 for sapphire's ordinary ray (1.76820, V_d 72.2).
PUBLISHED = {
    "BK7": (1.51680, 64.17, 0.01),
    "SF11": (1.78472, 25.68, 0.01),
    "SiO2": (1.45846, 67.8, 0.05),
    "Al2O3": (1.76820, 72.2, 0.2),
}


@pytest.mark.parametrize("key", sorted(PUBLISHED))
def test_glasses_match_their_published_index_and_abbe_number(key: str) -> None:
    n_d, v_d, v_tolerance = PUBLISHED[key]
    glass = load_glass(key)
    assert float(glass.index([587.5618])[0]) == pytest.approx(n_d, abs=6e-5)
    assert glass.abbe_number == pytest.approx(v_d, abs=v_tolerance)
    assert abbe_number(glass.constants) == glass.abbe_number
    n = glass.index(np.linspace(380, 780, 41))
    assert np.all(np.diff(n) < 0)  # normal dispersion across the visible
    assert glass.constants.citation and glass.constants.source


def test_glasses_are_found_by_key_or_name_and_unknown_ones_are_refused() -> None:
    assert load_glass("sapphire").key == "Al2O3"
    assert load_glass("bk7").key == "BK7"
    assert set(glass_registry()) == {"BK7", "SiO2", "Al2O3", "SF11"}
    with pytest.raises(UnknownNameError, match="BK7"):
        load_glass("BK8")


def _csv(tmp_path: Path, name: str, rows: list[tuple[float, float, float]]) -> str:
    path = tmp_path / name
    path.write_text(
        "wavelength_nm,n,k\n" + "".join(f"{w},{n},{k}\n" for w, n, k in rows), encoding="utf-8"
    )
    return str(path)


def test_a_users_glass_file(tmp_path: Path) -> None:
    good = _csv(tmp_path, "crown.csv", [(350, 1.53, 0.0), (800, 1.51, 1e-9)])
    glass = load_glass(good)
    assert glass.key == "crown"
    assert float(glass.index([575])[0]) == pytest.approx(1.52)


@pytest.mark.parametrize(
    ("rows", "error", "message"),
    [
        ([(350, 1.5, 0.0), (800, 1.5, 1e-6)], DataError, r"absorbs .* over 1 cm"),
        ([(400, 1.5, 0.0), (800, 1.5, 0.0)], RangeError, "400-800 nm, but the visible 380-780"),
        ([(350, 0.9, 0.0), (800, 0.9, 0.0)], DataError, "not a glass"),
    ],
)
def test_a_glass_file_that_absorbs_is_short_or_is_not_a_glass_is_refused(
    tmp_path: Path, rows: list[tuple[float, float, float]], error: type, message: str
) -> None:
    path = _csv(tmp_path, "bad.csv", rows)
    with pytest.raises(error, match=message) as raised:
        load_glass(path)
    assert "bad.csv" in str(raised.value)


@pytest.mark.parametrize("n", [1.33, 1.5, 2.4])
def test_reflectance_is_reciprocal(n: float) -> None:
    """Stokes: the reflectance from inside at θ_t equals the one from outside at θ_i
    (Born & Wolf §1.6.4), which also makes Schlick on the transmitted cosine exactly as
    wrong inside as outside."""
    c = jnp.linspace(1e-3, 1.0, 1025, dtype=jnp.float64)
    ct = refraction_cosine(c, jnp.float64(n))
    outside = dielectric_fresnel(c, jnp.float64(n))
    inside = dielectric_fresnel(ct, jnp.float64(1 / n))
    # Near grazing outside, inside sits at its critical angle, where R is as steep as a
    # square root of c_t: the rounding of c_t (1e-16) is amplified there.
    for a, b in ((outside.rs, inside.rs), (outside.rp, inside.rp)):
        assert np.abs(np.asarray(a) - np.asarray(b)).max() <= 1e-11


def test_thesis_one_fits_a_glass_as_it_fits_a_metal() -> None:
    """A glass's constants (k = 0) go through thesis I's fits unchanged: Schlick's error
    is the dielectric's own (the module's table: 0.035 for BK7 at n_d; here on the RGB
    projection), and the metals' correction term takes part of it away."""
    from shadefit import fits
    from shadefit.fresnel import Metal

    glass = load_glass("BK7")
    fitted = {
        r.model: r.errors.worst
        for r in fits.fit_models(
            Metal(glass.key, "registry", glass.constants, True), ["schlick", "lazanyi"]
        )
    }
    assert 0.03 < fitted["schlick"] < 0.04
    assert fitted["lazanyi"] < 0.8 * fitted["schlick"]
