"""The lobes (thesis III): parsing, Phong's normalisation and GGX's energy and
reciprocity by quadrature over a fine cube map, and the glossy limit that tends to the
mirror direction's radiance (thesis II's mirror at the clusters' resolution)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from shadefit import clustering, geometry
from shadefit.fresnel import float64

from . import WALLS

#: Quadrature over 6 × 256² directions with exact solid angles.
QUADRATURE = 256


def _sphere() -> tuple[np.ndarray, np.ndarray]:
    d = geometry.cube_directions(QUADRATURE).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d, np.tile(clustering.texel_solid_angles(QUADRATURE).reshape(-1), 6)


def _albedo(lobe: str, view: np.ndarray) -> float:
    """∫ f_r cos θ dω of the lobe for the normal +z and unit ``view``."""
    d, omega = _sphere()
    with float64():
        weight, _ = clustering.lobe_weights(
            clustering.Lobe.parse(lobe),
            jnp.asarray([[0.0, 0.0, 1.0]]),
            jnp.asarray(view[None]),
            jnp.asarray(d[None]),
            jnp.asarray(omega[None]),
        )
    return float(np.sum(np.asarray(weight)))


@pytest.mark.parametrize("exponent", [0.0, 1.0, 10.0, 100.0])
def test_phong_is_normalised_at_normal_incidence(exponent: float) -> None:
    """(e+2)/(2π) ∫ cos^(e+1) θ dω = 1 over the hemisphere when v = n."""
    assert _albedo(f"phong:{exponent}", np.array([0.0, 0.0, 1.0])) == pytest.approx(1.0, rel=2e-3)


@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0])
def test_ggx_conserves_energy(alpha: float) -> None:
    """Directional albedo ≤ 1, → 1 for a smooth surface (masking is negligible)."""
    for theta in (0.0, 45.0, 80.0):
        t = math.radians(theta)
        albedo = _albedo(f"ggx:{alpha}", np.array([math.sin(t), 0.0, math.cos(t)]))
        assert albedo <= 1.0 + 2e-3
        if alpha <= 0.05 and theta <= 45:
            assert albedo == pytest.approx(1.0, abs=0.02)


def test_ggx_is_reciprocal() -> None:
    rng = np.random.default_rng(4)
    a = rng.normal(size=(64, 3))
    b = rng.normal(size=(64, 3))
    a[:, 2], b[:, 2] = np.abs(a[:, 2]), np.abs(b[:, 2])
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    n = np.tile([0.0, 0.0, 1.0], (64, 1))
    lobe = clustering.Lobe.parse("ggx:0.4")
    tiny = np.full((64, 1), 1e-12)
    with float64():
        w_ab, _ = clustering.lobe_weights(
            lobe, jnp.asarray(n), jnp.asarray(a), jnp.asarray(b[:, None]), jnp.asarray(tiny)
        )
        w_ba, _ = clustering.lobe_weights(
            lobe, jnp.asarray(n), jnp.asarray(b), jnp.asarray(a[:, None]), jnp.asarray(tiny)
        )
    # f(a→b) = w_ab / (cos_b Δω); f(b→a) = w_ba / (cos_a Δω)
    f_ab = np.asarray(w_ab)[:, 0] / (b[:, 2] * 1e-12)
    f_ba = np.asarray(w_ba)[:, 0] / (a[:, 2] * 1e-12)
    np.testing.assert_allclose(f_ab, f_ba, rtol=1e-9)


@pytest.mark.parametrize("lobe", ["ggx:1e-6", "phong:1000000"])
def test_a_sharp_lobe_tends_to_the_mirror(lobe: str) -> None:
    """At the centre of the constant-wall box the sharpest lobe returns the radiance of
    the wall in the mirror direction (Fresnel 1; normalised Phong's limit keeps the
    cosine of the mirror direction): widening the lobe for the clusters' size keeps the
    mirror instead of missing every cluster or spiking on one."""
    walls = WALLS
    clusters = clustering.reduce(clustering.box_texels(1.0, walls, 64), 16)
    n = np.array([[0.0, 0.0, 1.0]])
    view = np.array([[math.sin(0.3), 0.0, math.cos(0.3)]])  # mirror: towards +z, tilted to −x
    value = clustering.shade(
        "classical", clustering.Lobe.parse(lobe), clusters, np.zeros((1, 3)), n, view
    )
    expected = walls[4] * (math.cos(0.3) if lobe.startswith("phong") else 1.0)
    np.testing.assert_allclose(value[0], expected, rtol=0.03)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("gx:0.2", "unknown lobe"),
        ("ggx", "unknown lobe"),
        ("ggx:abc", "not a number"),
        ("ggx:0", r"in \(0, 1\]"),
        ("ggx:1.5", r"in \(0, 1\]"),
        ("ggx:nan", "not a number"),
        ("phong:-1", "0 to"),
        ("phong:inf", "not a number"),
        ("phong:1e999", "0 to"),
        ("diffuse:2", "unknown lobe"),
    ],
)
def test_bad_lobes_are_named(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        clustering.Lobe.parse(text)


def test_lobe_names_round_trip() -> None:
    for text in ("diffuse", "ggx:0.3", "phong:64"):
        assert clustering.Lobe.parse(text).name == text
