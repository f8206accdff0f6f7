"""Exact Fresnel coefficients of a smooth interface between two dielectrics (issue 29).

Conventions (docs/conventions.md, "Dielectrics"): ``eta = n_t / n_i`` is the index of the
side the light enters relative to the side it comes from (a glass of index ``n`` seen
from air: ``eta = n``; the same glass seen from inside: ``eta = 1 / n``); ``cos_theta``
is the cosine of the incidence angle, clamped to ``[0, 1]``; the coefficients are power
(energy) fractions of the incident beam. With ``c = cosθ_i`` and ``c_t = cosθ_t``:

    sin²θ_t = (1 − c²) / η²                        Snell's law
    c_t     = sqrt(η² − 1 + c²) / η                (no real c_t: total internal reflection)
    Rs = ((c − η c_t) / (c + η c_t))²              Rp = ((η c − c_t) / (η c + c_t))²
    Ts = 4 η c c_t / (c + η c_t)²                  Tp = 4 η c c_t / (η c + c_t)²

(Born & Wolf, *Principles of Optics*, 7th ed., §1.5.2–1.5.3, eqs. 20–21 and 35–40;
Hecht, *Optics*, 5th ed., §4.6.2.) The transmittances are computed from the transmitted
amplitudes ``t`` (including the beam's change of cross-section, ``η c_t / c``), not as
``1 − R``, so that ``R + T = 1`` is a check of the formulas (tests/fresnel/
test_dielectric.py) rather than a definition. ``η² − 1 + c²`` is formed from exact
squares and a compensated sum, as in :mod:`._conductor`: at the critical angle it
vanishes while its terms do not.

Brewster's angle, ``tan θ_B = η``, makes ``Rp = 0``; past the critical angle
``sinθ_c = η`` (``η < 1`` only) ``Rs = Rp = 1`` and ``Ts = Tp = 0`` exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
from jax import Array
from jax.typing import ArrayLike

from ._conductor import _as_inexact, _compensated_sum, _exact_square, _safe_ratio, _safe_sqrt

__all__ = [
    "DielectricFresnel",
    "brewster_cosine",
    "critical_cosine",
    "dielectric_fresnel",
    "refraction_cosine",
]


class DielectricFresnel(NamedTuple):
    """Power reflectances and transmittances of one interface, per polarisation."""

    rs: Array
    rp: Array
    ts: Array
    tp: Array

    @property
    def reflectance(self) -> Array:
        """Unpolarised reflectance ``(Rs + Rp) / 2``."""
        return (self.rs + self.rp) / 2

    @property
    def transmittance(self) -> Array:
        """Unpolarised transmittance ``(Ts + Tp) / 2``."""
        return (self.ts + self.tp) / 2


def _refraction_terms(cos_theta: ArrayLike, eta: ArrayLike) -> tuple[Array, Array, Array]:
    c, eta = _as_inexact(cos_theta, eta)
    c = jnp.clip(c, 0, 1)
    eta2, eta2_low = _exact_square(eta)
    c2, c2_low = _exact_square(c)
    # η² c_t² = η² − 1 + c², to twice the working precision.
    radicand = _compensated_sum(eta2, c2, -jnp.ones_like(eta2), eta2_low, c2_low)
    eta_ct = _safe_sqrt(radicand)  # η c_t; 0 at and past the critical angle
    return c, eta, jnp.where(radicand > 0, eta_ct, 0.0)


def refraction_cosine(cos_theta: ArrayLike, eta: ArrayLike) -> Array:
    """``cosθ_t`` of the refracted ray by Snell's law, ``sqrt(η² − 1 + c²) / η``; 0 where
    the light is totally reflected (see :func:`critical_cosine`)."""
    _, eta, eta_ct = _refraction_terms(cos_theta, eta)
    return _safe_ratio(eta_ct, eta, 0.0)


def dielectric_fresnel(cos_theta: ArrayLike, eta: ArrayLike) -> DielectricFresnel:
    """Rs, Rp, Ts, Tp of a dielectric interface of relative index ``eta > 0`` (module
    docstring), broadcast over ``cos_theta`` and ``eta``, in their floating dtype.

    Limits: grazing incidence (``c = 0``) reflects everything and transmits nothing;
    identical media (``eta = 1``) transmit everything at every angle below grazing;
    total internal reflection gives exactly ``R = 1``, ``T = 0``. Safe under ``jit``,
    ``vmap`` and ``grad``.

    Examples
    --------
    >>> f = dielectric_fresnel(1.0, 1.5)  # ((η − 1)/(η + 1))² = 0.04 at normal incidence
    >>> round(float(f.reflectance), 6), round(float(f.transmittance), 6)
    (0.04, 0.96)
    """
    c, eta, eta_ct = _refraction_terms(cos_theta, eta)
    total = eta_ct <= 0
    # s: (c − η c_t)/(c + η c_t); p: (η c − c_t)/(η c + c_t), multiplied through by η
    # so that both use η c_t: (η² c − η c_t)/(η² c + η c_t).
    s_sum = c + eta_ct
    p_sum = eta * eta * c + eta_ct
    rs = jnp.where(total, 1.0, _safe_ratio((c - eta_ct) ** 2, s_sum**2, 1.0))
    rp = jnp.where(total, 1.0, _safe_ratio((eta * eta * c - eta_ct) ** 2, p_sum**2, 1.0))
    ts = jnp.where(total, 0.0, _safe_ratio(4 * c * eta_ct, s_sum**2, 0.0))
    tp = jnp.where(total, 0.0, _safe_ratio(4 * eta * eta * c * eta_ct, p_sum**2, 0.0))
    return DielectricFresnel(rs, rp, ts, tp)


def brewster_cosine(eta: ArrayLike) -> Array:
    """``cosθ_B = 1 / sqrt(1 + η²)``: the incidence where ``Rp = 0`` (``tanθ_B = η``)."""
    (eta,) = _as_inexact(eta)
    return 1 / jnp.sqrt(1 + eta * eta)


def critical_cosine(eta: ArrayLike) -> Array:
    """``cosθ_c = sqrt(1 − η²)`` for ``η < 1``: past it (smaller cosines) the light is
    totally reflected; 0 for ``η ≥ 1`` (no critical angle)."""
    (eta,) = _as_inexact(eta)
    return _safe_sqrt((1 - eta) * (1 + eta))
