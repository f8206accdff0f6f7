"""Exact conductor Fresnel against independent references (mpmath, closed forms)."""

from __future__ import annotations

import itertools
import math

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shadefit.fresnel import (
    conductor_reflectance,
    conductor_reflectance_sp,
    dielectric_reflectance,
    normal_incidence_reflectance,
)
from tests.conftest import SEED

#: Issue 2's accuracy budgets against the 50-digit reference.
FLOAT64_TOLERANCE = 1e-12
FLOAT32_TOLERANCE = 2e-6
#: Digits of the mpmath reference.
REFERENCE_DIGITS = 50
SAMPLES = 10_000


def mpmath_reflectance(c: float, n: float, k: float) -> tuple[float, float]:
    """(Rs, Rp) from complex amplitudes (Born & Wolf §1.5.2 with ε = (n + ik)²).

    ``η cosθt = sqrt(η² − sin²θ)`` on the principal branch (Im ≥ 0: the transmitted wave
    decays), ``rs = (cosθ − η cosθt)/(cosθ + η cosθt)``,
    ``rp = (η² cosθ − η cosθt)/(η² cosθ + η cosθt)``.
    """
    with mpmath.workdps(REFERENCE_DIGITS):
        c_ = mpmath.mpf(c)
        eta = mpmath.mpc(n, k)
        root = mpmath.sqrt(eta * eta - (1 - c_) * (1 + c_))
        rs = (c_ - root) / (c_ + root)
        rp = (eta * eta * c_ - root) / (eta * eta * c_ + root)
        return float(abs(rs) ** 2), float(abs(rp) ** 2)


def _samples() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(SEED)
    c = rng.uniform(0, 1, SAMPLES)
    c[:100] = 0.0
    c[100:200] = 1.0
    c[200:400] = rng.uniform(0, 1e-7, 200)
    c[400:600] = 1 - rng.uniform(0, 1e-7, 200)
    n = np.exp(rng.uniform(math.log(0.01), math.log(10), SAMPLES))
    k = np.exp(rng.uniform(math.log(1e-6), math.log(100), SAMPLES))
    k[rng.uniform(size=SAMPLES) < 0.1] = 0.0
    # Every value exactly representable in float32, so both precisions see the same input.
    return tuple(np.asarray(v, dtype=np.float32) for v in (c, n, k))  # type: ignore[return-value]


@pytest.fixture(scope="module")
def reference() -> tuple[np.ndarray, ...]:
    c, n, k = _samples()
    pairs = np.array([mpmath_reflectance(*map(float, row)) for row in zip(c, n, k, strict=True)])
    return c, n, k, pairs[:, 0], pairs[:, 1]


def test_float64_matches_mpmath(reference: tuple[np.ndarray, ...]) -> None:
    c, n, k, rs, rp = reference
    got_s, got_p = conductor_reflectance_sp(*(jnp.asarray(v, dtype=jnp.float64) for v in (c, n, k)))
    assert got_s.dtype == jnp.float64
    assert np.max(np.abs(np.asarray(got_s) - rs)) <= FLOAT64_TOLERANCE
    assert np.max(np.abs(np.asarray(got_p) - rp)) <= FLOAT64_TOLERANCE
    unpolarised = conductor_reflectance(*(jnp.asarray(v, dtype=jnp.float64) for v in (c, n, k)))
    assert np.max(np.abs(np.asarray(unpolarised) - (rs + rp) / 2)) <= FLOAT64_TOLERANCE


def test_float32_matches_mpmath(reference: tuple[np.ndarray, ...]) -> None:
    c, n, k, rs, rp = reference
    got = jax.jit(conductor_reflectance)(c, n, k)
    assert got.dtype == jnp.float32
    error = np.abs(np.asarray(got, dtype=np.float64) - (rs + rp) / 2)
    assert np.max(error) <= FLOAT32_TOLERANCE, f"max error {np.max(error):.3g}"


def _textbook_cancelling_form(c: np.ndarray, n: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The textbook float32 form (a² = (S + t0)/2, b² = (S − t0)/2 and Rs = (S + c² − 2ac)/…)."""
    c, n, k = (np.asarray(v, dtype=np.float32) for v in (c, n, k))
    s2 = 1 - c * c
    t0 = n * n - k * k - s2
    S = np.sqrt(t0 * t0 + 4 * n * n * k * k)
    a = np.sqrt(np.maximum((S + t0) / 2, 0))
    rs = (S + c * c - 2 * a * c) / (S + c * c + 2 * a * c)
    t1 = S * c * c + s2 * s2
    rp = rs * (t1 - 2 * a * c * s2) / (t1 + 2 * a * c * s2)
    return (rs + rp) / 2


def test_textbook_form_is_measurably_worse(reference: tuple[np.ndarray, ...]) -> None:
    """The test set is hard enough to separate a cancelling float32 form from ours."""
    c, n, k, rs, rp = reference
    with np.errstate(all="ignore"):
        textbook = _textbook_cancelling_form(c, n, k)
    error = np.nanmax(np.abs(textbook.astype(np.float64) - (rs + rp) / 2))
    assert error > 10 * FLOAT32_TOLERANCE


def fresnel_angle_form(theta_i: float, eta: float) -> tuple[float, float]:
    """Dielectric (Rs, Rp) from Fresnel's sine and tangent laws (Born & Wolf §1.5.2, eq. 21)."""
    if theta_i == 0:
        r = ((eta - 1) / (eta + 1)) ** 2
        return r, r
    theta_t = math.asin(math.sin(theta_i) / eta)
    rs = (math.sin(theta_i - theta_t) / math.sin(theta_i + theta_t)) ** 2
    rp = (math.tan(theta_i - theta_t) / math.tan(theta_i + theta_t)) ** 2
    return rs, rp


@pytest.mark.parametrize("eta", [1.33, 1.5, 2.4, 4.0])
@pytest.mark.parametrize("theta_deg", [0, 10, 30, 45, 60, 75, 85, 89])
def test_dielectric_matches_angle_form(eta: float, theta_deg: float) -> None:
    theta = math.radians(theta_deg)
    expected = fresnel_angle_form(theta, eta)
    got = conductor_reflectance_sp(jnp.float64(math.cos(theta)), jnp.float64(eta), jnp.float64(0))
    np.testing.assert_allclose([float(g) for g in got], expected, rtol=1e-12, atol=1e-15)


def test_glass_spot_values() -> None:
    """Crown glass n = 1.5: 4.0 % at normal incidence (Hecht, *Optics*, 5th ed., §4.6.2),
    and Rp = 0 at Brewster's angle tan θB = n (ibid., §4.6.3)."""
    assert float(dielectric_reflectance(jnp.float64(1.0), 1.5)) == pytest.approx(0.04, abs=1e-15)
    cos_brewster = 1 / math.sqrt(1 + 1.5**2)
    _, rp = conductor_reflectance_sp(jnp.float64(cos_brewster), 1.5, 0.0)
    assert float(rp) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("eta", [0.5, 1 / 1.5, 0.9])
def test_total_internal_reflection(eta: float) -> None:
    critical_sin = eta
    sin_theta = np.linspace(critical_sin + 1e-6, 1.0, 50)
    cos_theta = np.sqrt(1 - sin_theta**2)
    np.testing.assert_array_equal(np.asarray(dielectric_reflectance(cos_theta, eta)), 1.0)
    below = dielectric_reflectance(np.sqrt(1 - (0.5 * critical_sin) ** 2), eta)
    assert 0 < float(below) < 1


LIMIT_CASES = [(n, k) for n in (0.01, 0.2, 1.0, 1.5, 10.0) for k in (0.0, 1e-4, 0.5, 3.0, 100.0)]


@pytest.mark.parametrize(("n", "k"), LIMIT_CASES)
def test_exact_limits(n: float, k: float) -> None:
    f0 = float(conductor_reflectance(jnp.float64(1.0), n, k))
    assert f0 == pytest.approx(((n - 1) ** 2 + k**2) / ((n + 1) ** 2 + k**2), rel=1e-14, abs=1e-300)
    assert float(normal_incidence_reflectance(n, k)) == pytest.approx(f0, rel=1e-14, abs=1e-300)
    if (n, k) != (1.0, 0.0):
        assert float(conductor_reflectance(jnp.float64(0.0), n, k)) == 1.0


def test_identical_media_reflect_nothing() -> None:
    c = np.linspace(0, 1, 101)
    np.testing.assert_array_equal(np.asarray(conductor_reflectance(c, 1.0, 0.0)), 0.0)


EXTREMES = [-np.inf, -1e30, -1.0, 0.0, 1e-38, 1e-7, 0.5, 1.0, 1 + 1e-7, 2.0, 1e30, np.inf]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_no_nan_or_inf_for_any_finite_input(dtype: type) -> None:
    values = [v for v in EXTREMES if np.isfinite(v)]
    positive = [v for v in values if v >= 0]
    grid = np.array(list(itertools.product(values, positive, positive)), dtype=dtype)
    with np.errstate(over="ignore"):
        got = np.asarray(conductor_reflectance(grid[:, 0], grid[:, 1], grid[:, 2]))
    assert np.all(np.isfinite(got))
    assert np.all((got >= 0) & (got <= 1))


def test_cos_outside_unit_interval_is_clamped() -> None:
    n, k = 0.2, 3.0
    assert float(conductor_reflectance(-0.5, n, k)) == float(conductor_reflectance(0.0, n, k))
    assert float(conductor_reflectance(1.5, n, k)) == float(conductor_reflectance(1.0, n, k))


def test_jit_vmap_grad_broadcast() -> None:
    c = jnp.linspace(0.0, 1.0, 33)
    n = jnp.array([0.2, 1.0, 1.5])[:, None]
    k = jnp.array([3.0, 0.0, 0.0])[:, None]
    direct = conductor_reflectance(c, n, k)
    assert direct.shape == (3, 33)
    mapped = jax.vmap(lambda nn, kk: conductor_reflectance(c, nn, kk))(n[:, 0], k[:, 0])
    np.testing.assert_allclose(np.asarray(mapped), np.asarray(direct), rtol=0, atol=1e-15)
    jitted = jax.jit(conductor_reflectance)(c, n, k)
    np.testing.assert_allclose(np.asarray(jitted), np.asarray(direct), rtol=0, atol=1e-15)
    grad = jax.grad(lambda args: conductor_reflectance(*args).sum())
    for point in [
        (0.5, 0.2, 3.0),
        (0.0, 1.0, 0.0),
        (1.0, 0.0, 0.0),
        (0.3, 0.5, 0.0),
        (1.0, 1.0, 0.0),
    ]:
        g = grad(tuple(jnp.float64(p) for p in point))
        assert all(np.isfinite(float(x)) for x in g), point


def test_gradient_matches_finite_differences() -> None:
    point = (0.6, 0.3, 2.5)
    g = jax.grad(lambda c, n, k: conductor_reflectance(c, n, k), argnums=(0, 1, 2))(
        *(jnp.float64(p) for p in point)
    )
    h = 1e-6
    for index in range(3):
        up = list(point)
        down = list(point)
        up[index] += h
        down[index] -= h
        fd = (mpmath_sum(up) - mpmath_sum(down)) / (2 * h)
        assert float(g[index]) == pytest.approx(fd, rel=1e-6)


def mpmath_sum(point: list[float]) -> float:
    rs, rp = mpmath_reflectance(*point)
    return (rs + rp) / 2


@settings(max_examples=300, deadline=None)
@given(
    c=st.floats(0, 1),
    n=st.floats(1e-3, 50),
    k=st.floats(0, 500),
)
def test_property_bounds(c: float, n: float, k: float) -> None:
    rs, rp = (float(v) for v in conductor_reflectance_sp(jnp.float64(c), n, k))
    assert 0 <= rs <= 1 and 0 <= rp <= 1
    # At normal incidence the polarisations coincide; at grazing both reflect fully.
    if c == 1.0:
        assert rs == pytest.approx(rp, abs=1e-15)
    if c == 0.0 and (n, k) != (1.0, 0.0):  # identical media reflect nothing
        assert rs == 1.0 and rp == 1.0


@settings(max_examples=200, deadline=None)
@given(n=st.floats(0.05, 10), k=st.floats(0, 100))
def test_property_agrees_with_mpmath(n: float, k: float) -> None:
    for c in (0.0, 0.1, 0.5, 0.9, 1.0):
        if c == 0.0 and (n, k) == (1.0, 0.0):
            continue  # 0/0 in the reference; test_identical_media_reflect_nothing covers it
        rs, rp = mpmath_reflectance(c, n, k)
        assert float(conductor_reflectance(jnp.float64(c), n, k)) == pytest.approx(
            (rs + rp) / 2, abs=FLOAT64_TOLERANCE
        )
