"""Exact Fresnel reflectance of a smooth interface with a complex index of refraction.

Conventions (docs/conventions.md): the complex IOR is ``n + i k`` with ``k >= 0``,
relative to the outside medium; ``cos_theta`` is the cosine of the incidence angle and
is clamped to ``[0, 1]``; light is unpolarised unless the s/p pair is asked for.

The formulation is the real-arithmetic one of pbrt-v4 ``FrComplex`` and Mitsuba 3
``fresnel_conductor`` (see also Born & Wolf, *Principles of Optics*, 7th ed., §14.2),
rearranged so that no step suffers from cancellation:

    c = cosθ,  s² = (1 − c)(1 + c),  t0 = n² − k² − s²,  S = hypot(t0, 2nk) = a² + b²
    t0 ≥ 0:  a = sqrt((S + t0)/2),  b = n k / a
    t0 < 0:  b = sqrt((S − t0)/2),  a = n k / b
    Rs = ((a − c)² + b²) / ((a + c)² + b²)
    Rp = Rs · ((a c − s²)² + (b c)²) / ((a c + s²)² + (b c)²)
    F  = (Rs + Rp) / 2

``a + i b`` is ``sqrt((n + ik)² − sin²θ)``, the complex refraction cosine times the IOR,
taken on the branch with ``b >= 0``. The textbook form computes the smaller of ``a``,
``b`` as ``sqrt((S − |t0|)/2)``, which cancels catastrophically when ``k ≫ n`` or
``n ≫ k``; here the smaller one comes from the product ``a b = n k`` instead. ``t0`` itself
is formed as ``n² − 1 + c² − k²`` from exact squares and a compensated sum, because near a
dielectric's critical angle it vanishes while its terms do not. Measured against a
50-digit reference (tests/fresnel/test_conductor.py): max abs error 3e-7 in float32,
1e-15 in float64.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array
from jax.typing import ArrayLike

__all__ = [
    "conductor_reflectance",
    "conductor_reflectance_sp",
    "dielectric_reflectance",
    "normal_incidence_reflectance",
]


def _safe_sqrt(x: Array) -> Array:
    """``sqrt(max(x, 0))`` whose gradient is finite (zero) at and below zero."""
    positive = x > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, x, 1)), 0)


def _safe_ratio(numerator: Array, denominator: Array, if_zero: float) -> Array:
    """``numerator / denominator``, or ``if_zero`` where the denominator vanishes."""
    nonzero = denominator > 0
    return jnp.where(nonzero, numerator / jnp.where(nonzero, denominator, 1), if_zero)


def _exact_square(x: Array) -> tuple[Array, Array]:
    """``x²`` as an unevaluated sum ``hi + lo`` (Dekker 1971, "A floating-point technique
    for extending the available precision", Numer. Math. 18, 224–242: Veltkamp split)."""
    bits = jnp.finfo(x.dtype).nmant + 1
    splitter = jnp.asarray(2.0 ** ((bits + 1) // 2) + 1, dtype=x.dtype)
    scaled = splitter * x
    high = scaled - (scaled - x)
    low = x - high
    square = x * x
    return square, ((high * high - square) + 2 * high * low) + low * low


def _compensated_sum(*terms: Array) -> Array:
    """Sum accurate as if computed in twice the working precision (Ogita, Rump, Oishi
    2005, "Accurate sum and dot product", SIAM J. Sci. Comput. 26, 1955–1988: Sum2)."""
    total = terms[0]
    error = jnp.zeros_like(total)
    for term in terms[1:]:
        new_total = total + term
        virtual = new_total - total
        error = error + ((total - (new_total - virtual)) + (term - virtual))
        total = new_total
    return total + error


def _as_inexact(*values: ArrayLike) -> list[Array]:
    arrays = [jnp.asarray(v) for v in values]
    dtype = jnp.result_type(*arrays)
    if jnp.issubdtype(dtype, jnp.complexfloating):
        raise TypeError(f"`cos_theta`, `n`, `k` must be real (pass n and k apart); got {dtype}")
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)  # integers and bools: JAX's default float
    return [a.astype(dtype) for a in arrays]


def conductor_reflectance_sp(
    cos_theta: ArrayLike, n: ArrayLike, k: ArrayLike
) -> tuple[Array, Array]:
    """s- and p-polarised Fresnel reflectance of an interface with IOR ``n + i k``.

    Parameters
    ----------
    cos_theta
        Cosine of the incidence angle; values outside ``[0, 1]`` (and NaN-free
        round-off such as ``1 + 1e-7``) are clamped to ``[0, 1]``.
    n, k
        Real and imaginary part of the relative IOR, ``n >= 0``, ``k >= 0``
        (``k = 0``: a dielectric; ``n < 1`` gives total internal reflection past the
        critical angle). Broadcast against ``cos_theta``.

    Returns
    -------
    (Rs, Rp)
        Reflectances in ``[0, 1]``, of the broadcast shape and the floating dtype of
        the inputs (float32 unless a float64 input is given under x64).

    Notes
    -----
    Equations in the module docstring. Two degenerate points are defined by their
    limits along the physical axis: identical media (``n = 1, k = 0``) reflect nothing
    at any angle, grazing included; ``n = k = 0`` at normal incidence gives
    ``Rp = Rs``. Every finite input gives a finite result; the function is safe under
    ``jit``, ``vmap`` and ``grad``.
    """
    c, n, k = _as_inexact(cos_theta, n, k)
    c = jnp.clip(c, 0, 1)
    s2 = (1 - c) * (1 + c)
    nk = n * k
    # t0 = n² − 1 + c² − k² to twice the working precision (exact squares, compensated
    # sum): near a dielectric's critical angle t0 → 0 while its terms do not, and
    # a = sqrt(t0) amplifies every rounding of t0 (float32 errors would reach 3e-6).
    n2, n2_low = _exact_square(n)
    c2, c2_low = _exact_square(c)
    k2, k2_low = _exact_square(k)
    t0 = _compensated_sum(n2, c2, -jnp.ones_like(n2), -k2, n2_low, c2_low, -k2_low)
    big = _safe_sqrt((jnp.hypot(t0, 2 * nk) + jnp.abs(t0)) / 2)
    small = _safe_ratio(nk, big, 0.0)
    nonnegative = t0 >= 0
    a = jnp.where(nonnegative, big, small)
    b = jnp.where(nonnegative, small, big)

    b2 = b * b
    rs = _safe_ratio((a - c) ** 2 + b2, (a + c) ** 2 + b2, 0.0)
    bc2 = (b * c) ** 2
    rp = rs * _safe_ratio((a * c - s2) ** 2 + bc2, (a * c + s2) ** 2 + bc2, 1.0)
    return rs, rp


def conductor_reflectance(cos_theta: ArrayLike, n: ArrayLike, k: ArrayLike) -> Array:
    """Unpolarised Fresnel reflectance ``(Rs + Rp) / 2`` for the complex IOR ``n + i k``.

    The exact reference of thesis result I (DESIGN.md, "I. Fresnel for metals");
    see :func:`conductor_reflectance_sp` for the arguments, conventions and limits.

    Examples
    --------
    >>> float(conductor_reflectance(1.0, 1.5, 0.0))  # ((n-1)/(n+1))^2
    0.03999999910593033
    """
    rs, rp = conductor_reflectance_sp(cos_theta, n, k)
    return (rs + rp) / 2


def dielectric_reflectance(cos_theta: ArrayLike, eta: ArrayLike) -> Array:
    """Unpolarised reflectance of a dielectric interface of relative IOR ``eta``.

    ``eta < 1`` is light inside the denser medium looking out: past the critical angle
    ``sinθ > eta`` the result is exactly 1 (total internal reflection).
    """
    return conductor_reflectance(cos_theta, eta, 0.0)


def normal_incidence_reflectance(n: ArrayLike, k: ArrayLike) -> Array:
    """``F0 = ((n − 1)² + k²) / ((n + 1)² + k²)``, the reflectance at ``cosθ = 1``.

    Thesis I: the F0 that rescales Schlick's approximation for a complex IOR.
    """
    n, k = _as_inexact(n, k)
    k2 = k * k
    return ((n - 1) ** 2 + k2) / ((n + 1) ** 2 + k2)
