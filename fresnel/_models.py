"""Cheap Fresnel approximations for metals (thesis result I), as JAX functions.

Each model maps ``cos_theta`` and per-channel parameters to a reflectance; parameters
broadcast against ``cos_theta`` (give them a trailing channel axis and ``cos_theta[...,
None]`` for RGB). Fitting them is :mod:`fits`; the GLSL twins come with the emitter.

- ``schlick``: ``F0 + (1 − F0)(1 − c)^5`` (Schlick 1994, "An inexpensive BRDF model for
  physically-based rendering", Comput. Graph. Forum 13(3), doi:10.1111/1467-8659.1330233),
  with F0 the exact reflectance at normal incidence: the thesis' rescaling that makes it
  hold for a complex IOR.
- ``lazanyi``: ``schlick − a·c·(1 − c)^α`` (Lazányi and Szirmay-Kalos 2005, "Fresnel term
  approximations for metals", WSCG short papers; the thesis, result I).
- ``lazanyi_int``: the same with a whole-number α per channel, by binary exponentiation.
- ``f82``: α = 6 and ``a`` from the exact value at ``c = 1/7`` (Hoffman 2019, "Fresnel
  equations considered harmful", EGSR/MAM; Kutz, Hasan, Edmondson 2021, "Novel aspects of
  the Adobe Standard Material"; OpenPBR's metal model).
- ``gulbrandsen``: Gulbrandsen 2014, "Artist friendly metallic Fresnel", JCGT 3(4):
  reflectivity ``r`` and edge tint ``g`` mapped to ``(n, k)``, then exact Fresnel.
- ``exact_rgb``: exact Fresnel with one ``(n, k)`` per channel.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax.typing import ArrayLike

from ._conductor import conductor_reflectance

__all__ = [
    "F82_COS",
    "GULBRANDSEN_R_MAX",
    "LAZANYI_INT_MAX_ALPHA",
    "exact_rgb",
    "f82",
    "f82_a",
    "f82_a_from_tint",
    "f82_tint",
    "gulbrandsen_from_nk",
    "gulbrandsen_to_nk",
    "lazanyi",
    "lazanyi_int",
    "schlick",
    "whole_power",
]

#: The cosine at which F82 matches the exact curve: 1/7 (θ ≈ 81.8°), the peak of
#: ``c (1 − c)^6``.
F82_COS = 1.0 / 7.0


def _one_minus(cos_theta: ArrayLike) -> Array:
    return 1 - jnp.clip(jnp.asarray(cos_theta), 0, 1)


def schlick(cos_theta: ArrayLike, f0: ArrayLike) -> Array:
    """``F0 + (1 − F0)(1 − c)^5``; ``(1 − c)^5`` by multiplication, no ``pow``."""
    m = _one_minus(cos_theta)
    m2 = m * m
    f0 = jnp.asarray(f0)
    return f0 + (1 - f0) * (m2 * m2 * m)


def lazanyi(cos_theta: ArrayLike, f0: ArrayLike, a: ArrayLike, alpha: ArrayLike) -> Array:
    """Schlick minus the correction ``a·c·(1 − c)^α`` (thesis I), real ``α > 0``.

    ``(1 − c)^α`` is ``exp2(α·log2(1 − c))`` for ``1 − c > 0`` and 0 at ``c = 1``, so no
    ``pow(0, α)`` is ever evaluated (it is undefined in GLSL).
    """
    c = jnp.clip(jnp.asarray(cos_theta), 0, 1)
    m = 1 - c
    positive = m > 0
    power = jnp.where(positive, jnp.exp2(alpha * jnp.log2(jnp.where(positive, m, 1))), 0)
    return schlick(c, f0) - a * c * power


#: Largest whole-number α of :func:`lazanyi_int`: six bits, as in its GLSL twin.
LAZANYI_INT_MAX_ALPHA = 63


def _whole_alpha(alpha: ArrayLike) -> Array:
    if isinstance(alpha, jax.core.Tracer):  # under jit: checked where it was concrete
        return jnp.asarray(alpha)
    values = np.asarray(alpha)
    if values.dtype.kind not in "iu" or values.size == 0:
        raise ValueError(f"`alpha` must hold whole numbers (an integer array); got {alpha!r}")
    if values.min() < 0 or values.max() > LAZANYI_INT_MAX_ALPHA:
        raise ValueError(f"`alpha` must lie in [0, {LAZANYI_INT_MAX_ALPHA}]; got {values.tolist()}")
    return jnp.asarray(values.astype(np.int32))


def whole_power(base: ArrayLike, exponent: ArrayLike) -> Array:
    """``base**exponent`` for whole exponents in ``[0, 63]`` by binary exponentiation.

    Six squarings of ``base`` and a multiply where the exponent's bit is set: the same
    operations, in the same order, as ``sf_lazanyi_int`` in GLSL (no ``pow``).
    """
    e = _whole_alpha(exponent)
    power = jnp.ones(jnp.broadcast_shapes(jnp.shape(base), e.shape), dtype=jnp.result_type(base))
    square = jnp.asarray(base)
    for bit in range(6):
        power = jnp.where((e >> bit) & 1, power * square, power)
        square = square * square
    return power


def lazanyi_int(cos_theta: ArrayLike, f0: ArrayLike, a: ArrayLike, alpha: ArrayLike) -> Array:
    """:func:`lazanyi` with a whole-number ``alpha`` per channel, in ``[0, 63]``, no ``pow``."""
    c = jnp.clip(jnp.asarray(cos_theta), 0, 1)
    return schlick(c, f0) - a * (c * whole_power(1 - c, alpha))


def f82(cos_theta: ArrayLike, f0: ArrayLike, a: ArrayLike) -> Array:
    """F82: :func:`lazanyi` with ``α = 6`` by multiplication; ``a`` from :func:`f82_a`."""
    c = jnp.clip(jnp.asarray(cos_theta), 0, 1)
    m = 1 - c
    m2 = m * m
    return schlick(c, f0) - a * (c * (m2 * m2 * m2))


def f82_a(f0: ArrayLike, f_at_82: ArrayLike) -> Array:
    """``a = (Schlick(1/7) − F(1/7)) / ((1/7)(6/7)^6)``: F82's correction (α = 6)."""
    c = F82_COS
    return (schlick(c, f0) - jnp.asarray(f_at_82)) / (c * (1 - c) ** 6)


def f82_tint(f0: ArrayLike, f_at_82: ArrayLike) -> Array:
    """OpenPBR's ``specular_color`` for a metal: the exact value at ``c = 1/7`` over
    Schlick's there (Kutz et al. 2021, §3; OpenPBR 1.1 "Metal"). It can exceed 1 where the
    exact curve lies above Schlick's at 82°."""
    return jnp.asarray(f_at_82) / schlick(F82_COS, f0)


def f82_a_from_tint(f0: ArrayLike, tint: ArrayLike) -> Array:
    """``a = Schlick(1/7)(1 − tint) / ((1/7)(6/7)^6)``: the inverse of :func:`f82_tint`."""
    c = F82_COS
    return schlick(c, f0) * (1 - jnp.asarray(tint)) / (c * (1 - c) ** 6)


#: Largest ``r`` Gulbrandsen's map accepts here: at ``r → 1`` the ``g = 0`` end of ``n``
#: diverges as ``4/(1 − r)``; past this, float32 GLSL loses all digits of ``n``.
GULBRANDSEN_R_MAX = 0.999


def gulbrandsen_to_nk(r: ArrayLike, g: ArrayLike) -> tuple[Array, Array]:
    """Gulbrandsen 2014, §3: reflectivity ``r ∈ [0, 1)`` and edge tint ``g ∈ [0, 1]`` to
    ``(n, k)``. ``n`` runs from the dielectric giving ``r`` (``g = 0``, ``k = 0``) to
    ``(1 − r)/(1 + r)`` (``g = 1``); ``k`` then follows from ``r``."""
    r = jnp.clip(jnp.asarray(r), 0, GULBRANDSEN_R_MAX)
    g = jnp.clip(jnp.asarray(g), 0, 1)
    root = jnp.sqrt(r)
    n_min = (1 - r) / (1 + r)
    n_max = (1 + root) / (1 - root)
    n = g * n_min + (1 - g) * n_max
    k2 = (r * (n + 1) ** 2 - (n - 1) ** 2) / (1 - r)
    return n, jnp.sqrt(jnp.maximum(k2, 0))


def gulbrandsen_from_nk(n: ArrayLike, k: ArrayLike) -> tuple[Array, Array]:
    """The inverse map, Gulbrandsen 2014 eqs. (10)–(11): ``(n, k)`` to ``(r, g)``."""
    n = jnp.asarray(n)
    k = jnp.asarray(k)
    r = ((n - 1) ** 2 + k * k) / ((n + 1) ** 2 + k * k)
    root = jnp.sqrt(r)
    n_min = (1 - r) / (1 + r)
    n_max = (1 + root) / (1 - root)
    return r, (n_max - n) / (n_max - n_min)


def gulbrandsen(cos_theta: ArrayLike, r: ArrayLike, g: ArrayLike) -> Array:
    """Exact Fresnel at the ``(n, k)`` of Gulbrandsen's ``(r, g)``."""
    n, k = gulbrandsen_to_nk(r, g)
    return conductor_reflectance(cos_theta, n, k)


def exact_rgb(cos_theta: ArrayLike, n: ArrayLike, k: ArrayLike) -> Array:
    """Exact Fresnel with one ``(n, k)`` per channel (itself an approximation of the
    spectral truth, whose channels are no single Fresnel curve)."""
    return conductor_reflectance(cos_theta, n, k)
