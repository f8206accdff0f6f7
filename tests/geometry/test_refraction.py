"""Rays through glass (issue 29) against closed forms: a slab's parallel exit and lateral
shift, a sphere's centre ray and its deviation 2(θ − θ_t), total internal reflection in
a box, dispersion of a dense flint, and energy: R + T + what is not followed = 1."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from shadefit import geometry
from shadefit.fresnel import float64, load_glass

#: float64 geometry (the surface offset of 1e-9 m included).
POSITION_TOLERANCE = 1e-8
DIRECTION_TOLERANCE = 1e-12
WEIGHT_TOLERANCE = 1e-13


def fresnel_angle_forms(theta: float, eta: float) -> tuple[float, float, float, float]:
    """Rs, Rp, Ts, Tp of one interface from Fresnel's angle forms (Hecht §4.6.2),
    independent of the library's algebraic form; T = 1 − R (energy, no absorption)."""
    theta_t = math.asin(math.sin(theta) / eta)
    if theta == 0:
        r = ((eta - 1) / (eta + 1)) ** 2
        return r, r, 1 - r, 1 - r
    rs = (math.sin(theta - theta_t) / math.sin(theta + theta_t)) ** 2
    rp = (math.tan(theta - theta_t) / math.tan(theta + theta_t)) ** 2
    return rs, rp, 1 - rs, 1 - rp


def _ray(origin: list[float], direction: list[float]) -> tuple[jnp.ndarray, jnp.ndarray]:
    d = np.asarray(direction, np.float64)
    return jnp.asarray(origin, jnp.float64), jnp.asarray(d / np.linalg.norm(d))


@pytest.mark.parametrize("degrees", [0.0, 20.0, 45.0, 70.0, 85.0])
def test_a_slab_shifts_the_ray_sideways_and_keeps_its_direction(degrees: float) -> None:
    thickness, eta = 0.1, 1.5168
    slab = geometry.GlassBox((-50.0, 0.0, -50.0), (50.0, thickness, 50.0))
    theta = math.radians(degrees)
    with float64():
        o, d = _ray([0.0, 1.0, 0.0], [math.sin(theta), -math.cos(theta), 0.0])
        path = geometry.trace_glass(slab, o, d, eta)
        exit_d = np.asarray(path.exit_direction)
        np.testing.assert_allclose(exit_d, np.asarray(d), atol=DIRECTION_TOLERANCE)
        # The lateral shift: the distance between the exit ray and the undeviated line.
        theta_t = math.asin(math.sin(theta) / eta)
        shift = thickness * math.sin(theta - theta_t) / math.cos(theta_t)
        p = np.asarray(path.exit_point) - np.asarray(o)
        along = p - np.dot(p, np.asarray(d)) * np.asarray(d)
        assert np.linalg.norm(along) == pytest.approx(shift, abs=POSITION_TOLERANCE)
        assert float(path.exit_point[1]) == pytest.approx(0.0, abs=POSITION_TOLERANCE)
        rs, rp, ts, tp = fresnel_angle_forms(theta, eta)
        assert float(path.reflected_s) == pytest.approx(rs, abs=WEIGHT_TOLERANCE)
        assert float(path.reflected_p) == pytest.approx(rp, abs=WEIGHT_TOLERANCE)
        # Reciprocity: the exit transmits as the entry did (same plane of incidence).
        assert float(path.transmitted_s) == pytest.approx(ts * ts, abs=WEIGHT_TOLERANCE)
        assert float(path.transmitted_p) == pytest.approx(tp * tp, abs=WEIGHT_TOLERANCE)
        assert int(path.bounces) == 0 and not bool(path.trapped)


def test_the_centre_ray_of_a_sphere_goes_straight_through() -> None:
    eta, radius = 1.78472, 0.3
    sphere = geometry.GlassSphere((0.0, 0.0, 0.0), radius)
    with float64():
        o, d = _ray([0.0, 0.0, 2.0], [0.0, 0.0, -1.0])
        path = geometry.trace_glass(sphere, o, d, eta)
        np.testing.assert_allclose(np.asarray(path.exit_point), [0, 0, -radius], atol=1e-8)
        np.testing.assert_allclose(np.asarray(path.exit_direction), [0, 0, -1], atol=1e-15)
        r0 = ((eta - 1) / (eta + 1)) ** 2
        assert float(path.reflectance) == pytest.approx(r0, abs=1e-15)
        assert float(path.transmittance) == pytest.approx((1 - r0) ** 2, abs=1e-15)
        assert float(path.internal) == pytest.approx(r0, abs=1e-15)
        np.testing.assert_allclose(np.asarray(path.reflected_direction), [0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("impact", [0.05, 0.3, 0.6, 0.9, 0.999])
def test_a_sphere_deviates_a_ray_by_twice_the_refraction(impact: float) -> None:
    """A ray at impact parameter b·R: θ = asin(b), the deviation D = 2(θ − θ_t) (the
    zeroth-order rainbow geometry: two refractions, no internal reflection)."""
    eta, radius = 1.5168, 0.25
    sphere = geometry.GlassSphere((1.0, 2.0, 3.0), radius)
    with float64():
        o, d = _ray([1.0 + impact * radius, 2.0, 10.0], [0.0, 0.0, -1.0])
        path = geometry.trace_glass(sphere, o, d, eta)
        theta = math.asin(impact)
        theta_t = math.asin(impact / eta)
        exit_d = np.asarray(path.exit_direction)
        deviation = math.acos(float(np.clip(np.dot(exit_d, np.asarray(d)), -1, 1)))
        assert deviation == pytest.approx(2 * (theta - theta_t), abs=1e-7)
        assert exit_d[0] < 0  # bent towards the axis
        exit_p = np.asarray(path.exit_point) - np.asarray(sphere.centre)
        assert np.linalg.norm(exit_p) == pytest.approx(radius, abs=POSITION_TOLERANCE)
        _, _, ts, tp = fresnel_angle_forms(theta, eta)
        want = (ts * ts + tp * tp) / 2
        assert float(path.transmittance) == pytest.approx(want, abs=1e-12)
        # Energy: reflected + transmitted + the internal reflection not followed.
        follow = float(path.reflectance) + float(path.transmittance)
        left = (ts * (1 - ts) + tp * (1 - tp)) / 2
        assert follow + left == pytest.approx(1.0, abs=1e-12)


def test_total_internal_reflection_in_a_box() -> None:
    """Into the top of a glass cube at 60°: inside at 35.3°, the side face is met at
    54.7°, past the critical 41.8°: totally reflected, then out through the bottom
    at 60° again (the direction mirrored in x)."""
    eta = 1.5
    box = geometry.GlassBox((0.0, 0.0, -1.0), (0.1, 1.0, 1.0))
    theta = math.radians(60)
    with float64():
        o, d = _ray([0.0, 1.2, 0.0], [math.sin(theta), -math.cos(theta), 0.0])
        o = o.at[0].set(0.09 - 0.2 * math.tan(theta))  # enters the top at x = 0.09
        path = geometry.trace_glass(box, o, d, eta)
        assert int(path.bounces) >= 1 and not bool(path.trapped)
        exit_d = np.asarray(path.exit_direction)
        want = np.asarray(d) * [(-1) ** int(path.bounces), 1, 1]
        np.testing.assert_allclose(exit_d, want, atol=DIRECTION_TOLERANCE)
        _, _, ts, tp = fresnel_angle_forms(theta, eta)
        # Each total reflection keeps everything: only the two refractions weigh.
        assert float(path.transmitted_s) == pytest.approx(ts * ts, abs=WEIGHT_TOLERANCE)
        assert float(path.transmitted_p) == pytest.approx(tp * tp, abs=WEIGHT_TOLERANCE)
        stopped = geometry.trace_glass(box, o, d, eta, max_internal=0)
        assert bool(stopped.trapped) and float(stopped.transmittance) == 0.0


def test_dispersion_of_a_dense_flint_splits_the_channels() -> None:
    """Three rays, one index per channel: the deviation grows with the index, by the
    closed form 2(θ − θ_t(n)) per wavelength."""
    glass = load_glass("SF11")
    wavelengths = np.asarray([610.0, 550.0, 465.0])
    etas = glass.index(wavelengths)
    sphere = geometry.GlassSphere((0.0, 0.0, 0.0), 1.0)
    theta = math.asin(0.8)
    with float64():
        o = jnp.tile(jnp.asarray([0.8, 0.0, 5.0], jnp.float64), (3, 1))
        d = jnp.tile(jnp.asarray([0.0, 0.0, -1.0], jnp.float64), (3, 1))
        path = geometry.trace_glass(sphere, o, d, jnp.asarray(etas))
        deviation = np.arccos(np.clip(-np.asarray(path.exit_direction)[:, 2], -1, 1))
    want = 2 * (theta - np.arcsin(0.8 / etas))
    np.testing.assert_allclose(deviation, want, atol=1e-7)
    assert deviation[0] < deviation[1] < deviation[2]  # blue bends most


def test_a_ray_that_misses_is_unchanged() -> None:
    sphere = geometry.GlassSphere((0.0, 0.0, 0.0), 0.5)
    with float64():
        o, d = _ray([2.0, 0.0, 5.0], [0.0, 0.0, -1.0])
        path = geometry.trace_glass(sphere, o, d, 1.5)
        assert not bool(path.entered)
        np.testing.assert_array_equal(np.asarray(path.exit_direction), np.asarray(d))
        assert float(path.transmittance) == 1.0 and float(path.reflectance) == 0.0


def test_refract_is_snells_law_and_total_reflection_mirrors() -> None:
    with float64():
        m = jnp.asarray([0.0, 1.0, 0.0])
        for degrees, eta in ((30.0, 1.5), (30.0, 1 / 1.5), (50.0, 1 / 1.5)):
            theta = math.radians(degrees)
            d = jnp.asarray([math.sin(theta), -math.cos(theta), 0.0])
            t, total = geometry.refract(d, m, jnp.float64(eta))
            if math.sin(theta) / eta < 1:
                assert not bool(total)
                assert float(t[0]) == pytest.approx(math.sin(theta) / eta, abs=1e-15)
                assert float(jnp.linalg.norm(t)) == pytest.approx(1.0, abs=1e-15)
            else:
                assert bool(total)
                np.testing.assert_allclose(np.asarray(t), [d[0], -d[1], 0.0], atol=1e-15)


def test_max_internal_is_bounded() -> None:
    box = geometry.GlassBox((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="max_internal"):
        geometry.trace_glass(box, [0.5, 2.0, 0.5], [0.0, -1.0, 0.0], 1.5, max_internal=10**6)
