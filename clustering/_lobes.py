"""The BRDF lobes a clustered environment is shaded with (DESIGN.md "III."): diffuse
(irradiance), normalised Phong and GGX, each weighing a virtual light of solid angle
``Δω'`` in direction ``ω'`` from the shaded point.

- ``diffuse``: weight ``max(0, n·ω') Δω'``; the sum is the irradiance ``E`` (radiance
  ``albedo/π · E``).
- ``phong:E`` (Lafortune and Willems 1994, "Using the modified Phong reflectance model
  for physically based rendering"): ``(e + 2)/(2π) · max(0, r·ω')^e · max(0, n·ω') Δω'``
  with ``r`` the mirror of the view direction; Fresnel at ``n·v``.
- ``ggx:α`` (Walter et al. 2007, "Microfacet models for refraction through rough
  surfaces", eqs. 33–34; Heitz 2014, "Understanding the masking-shadowing function",
  eq. 99, height-correlated Smith): ``D(h) G₂(l, v) / (4 n·v) · Δω'``, Fresnel at
  ``v·h``. ``α`` is GGX's own parameter (not a perceptual roughness).

A virtual light is a patch, not a point: a sum over patch centres is a quadrature of
the lobe on a grid of spacing ``h = sqrt(Δω')``, and a lobe narrower than that grid
misses every centre or spikes on one. Both glossy lobes are therefore widened by the
patches' size, as engines widen them for sphere lights (Karis 2013, "Real shading in
Unreal Engine 4", "Sphere lights", which adds the light's angular radius to α), just
enough for the sum over a grid of spacing ``h`` to hold the lobe's integral (Poisson
summation). Every light of a sum uses the
same widened lobe (widened for the largest cluster seen from ``o``, ``Δω_max`` of
:func:`spread`): a lobe widened per light would no longer be one normalised lobe.

- Phong is near-Gaussian with per-axis variance ``1/e``; a Gaussian of spread
  ``σ ≥ 0.6 h`` sums to its integral within 0.2 %: ``1/e' = 1/e + 0.36 Δω_max``.
- GGX's kernel in the light's direction has scale ``2α`` and a spectrum that decays
  only exponentially, ``~ exp(−2α·ω)``; its sum holds to 0.6 % for ``α' ≥ 0.7 h``:
  ``α'² = α² + 0.5 Δω_max``.

As ``α → 0`` or ``e → ∞`` the lobe then tends to the mirror direction's radiance at the
clusters' resolution (thesis II's mirror, blurred by the clusters) instead of to zero
or to one cluster's spike. Where ``α²`` is large against ``0.5 Δω_max`` the change is
small (α = 0.3 with 16 × 16 clusters a face: α² grows by 5 %). The reference sums over
full-resolution texels widen for a texel, which is negligible.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
from jax import Array

from ._cube import texel_solid_angles
from ._knobs import LOBES, MAX_EXPONENT, Lobe

__all__ = ["ALPHA_FLOOR", "LOBES", "MAX_EXPONENT", "Lobe", "kind_weights", "lobe_weights", "spread"]

#: GGX's α² never falls below this square (a delta lobe has no finite value).
ALPHA_FLOOR = 1e-4
#: The variance added to each glossy lobe, in units of its light's solid angle: Phong's
#: per-axis variance 1/e, GGX's α² (see the module's docstring).
PHONG_SPREAD = 0.36
GGX_SPREAD = 0.5
#: n·v below this counts as this (the view at grazing incidence).
COS_VIEW_FLOOR = 1e-4


def _dot(a: Array, b: Array) -> Array:
    """``a · b`` over the last axis (length 3), written out: XLA fuses the three products
    with their producers, where a reduction would materialise ``a * b`` (the texel
    references' pairs: several times slower, measured)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def lobe_weights(
    lobe: Lobe,
    normal: Array,
    view: Array,
    omega: Array,
    solid_angle: Array,
    spread: float | Array = 0.0,
) -> tuple[Array, Array]:
    """Per light: the weight of its radiance (``(N, K)``) and the cosine Fresnel is
    evaluated at (``(N, K)``); ``normal``, ``view`` (towards the viewer) ``(N, 3)``,
    ``omega`` (towards the light, unit or zero) ``(N, K, 3)``, ``solid_angle`` ``(N, K)``;
    the glossy lobes widened for lights of solid angle ``spread`` (:func:`spread`)."""
    return kind_weights(
        lobe.kind, jnp.asarray(lobe.parameter), normal, view, omega, solid_angle, spread
    )


def spread(side: int) -> float:
    """The solid angle the glossy lobes are widened for with ``side`` clusters a face:
    the largest cluster's seen from the reference point (a face-centre one; the same one
    lobe for every light, so that the sum stays a quadrature of one normalised lobe)."""
    return float(np.max(texel_solid_angles(side)))


#: A three-vector as an ``(..., 3)`` array or as its three components (each broadcast).
Vector = Array | tuple[Array, Array, Array]


def _parts(a: Vector) -> tuple[Array, Array, Array]:
    return a if isinstance(a, tuple) else (a[..., 0], a[..., 1], a[..., 2])


def _cdot(a: tuple[Array, Array, Array], b: tuple[Array, Array, Array]) -> Array:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def kind_weights(
    kind: str,
    parameter: Array,
    normal: Array,
    view: Array,
    omega: Vector,
    solid_angle: Array,
    spread: float | Array = 0.0,
) -> tuple[Array, Array]:
    """:func:`lobe_weights` with the lobe's parameter an array (traced under ``jit``:
    one compilation serves every exponent or α). ``omega`` may be given as its three
    components: the arithmetic is written one component at a time, so that XLA fuses
    it with the components' producers instead of materialising an ``(N, K, 3)`` array."""
    n, v, o = _parts(normal[:, None, :]), _parts(view[:, None, :]), _parts(omega)
    cos_light = jnp.maximum(_cdot(n, o), 0.0)
    if kind == "diffuse":
        return cos_light * solid_angle, jnp.ones_like(solid_angle)
    cos_view = jnp.maximum(_cdot(n, v), COS_VIEW_FLOOR)
    if kind == "phong":
        nv = _cdot(n, v)
        mirror = (2.0 * nv * n[0] - v[0], 2.0 * nv * n[1] - v[1], 2.0 * nv * n[2] - v[2])
        inverse = 1.0 / jnp.maximum(parameter, 1e-300) + PHONG_SPREAD * spread
        e = 1.0 / inverse
        lobe_value = (e + 2.0) / (2.0 * math.pi) * jnp.maximum(_cdot(mirror, o), 0.0) ** e
        return lobe_value * cos_light * solid_angle, jnp.broadcast_to(cos_view, solid_angle.shape)
    alpha2 = jnp.maximum(parameter**2 + GGX_SPREAD * spread, ALPHA_FLOOR**2)
    half = (o[0] + v[0], o[1] + v[1], o[2] + v[2])
    length = jnp.maximum(jnp.sqrt(_cdot(half, half)), 1e-30)
    half = (half[0] / length, half[1] / length, half[2] / length)
    cos_half = jnp.clip(_cdot(n, half), 0.0, 1.0)
    d = alpha2 / (math.pi * (cos_half**2 * (alpha2 - 1.0) + 1.0) ** 2)

    def smith_lambda(cos: Array) -> Array:
        c2 = jnp.maximum(cos * cos, 1e-12)
        return (jnp.sqrt(1.0 + alpha2 * (1.0 - c2) / c2) - 1.0) / 2.0

    g2 = 1.0 / (1.0 + smith_lambda(jnp.maximum(cos_light, 1e-6)) + smith_lambda(cos_view))
    value = jnp.where(cos_light > 0, d * g2 / (4.0 * cos_view), 0.0)
    return value * solid_angle, jnp.clip(_cdot(v, half), 0.0, 1.0)
