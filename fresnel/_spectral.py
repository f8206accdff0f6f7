"""Spectral reflectance of a metal over angle, and its projection to RGB.

The per-channel target of the fits (DESIGN.md, "I."): at each angle the exact spectral
reflectance ``F(cosθ, n(λ), k(λ))`` is integrated against the colour-matching functions
and the illuminant (:mod:`fresnel._colorimetry`). That is *not* the Fresnel curve of any
single ``(n, k)``; the common shortcut that samples ``n, k`` at three wavelengths and
evaluates Fresnel per channel is here too, so that its error can be measured.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit.data.memo import memoised

from ._colorimetry import ColourSettings, rgb_weights
from ._conductor import conductor_reflectance
from ._optical_constants import OpticalConstants, SampledConstants
from ._precision import float64

__all__ = [
    "THREE_WAVELENGTHS_NM",
    "rgb_reflectance",
    "spectral_reflectance",
    "three_wavelength_constants",
    "three_wavelength_reflectance",
]

FloatArray = NDArray[np.float64]

#: Wavelengths (nm) of the three-sample shortcut: the usual 650/550/450 nm choice for
#: red, green and blue.
THREE_WAVELENGTHS_NM: tuple[float, float, float] = (650.0, 550.0, 450.0)


@jax.jit
def _spectral(cos_theta: jax.Array, n: jax.Array, k: jax.Array) -> jax.Array:
    return conductor_reflectance(cos_theta[..., None], n, k)


@jax.jit
def _rgb(cos_theta: jax.Array, n: jax.Array, k: jax.Array, weights: jax.Array) -> jax.Array:
    return conductor_reflectance(cos_theta[..., None], n, k) @ weights.T


def spectral_reflectance(constants: SampledConstants, cos_theta: ArrayLike) -> FloatArray:
    """Exact reflectance (float64) at each ``cos_theta`` (any shape) and wavelength (last axis)."""
    with float64():
        out = _spectral(
            jnp.asarray(cos_theta, dtype=jnp.float64),
            jnp.asarray(constants.n),
            jnp.asarray(constants.k),
        )
        return np.asarray(out)


def rgb_reflectance(
    constants: OpticalConstants | SampledConstants,
    cos_theta: ArrayLike,
    settings: ColourSettings | None = None,
) -> FloatArray:
    """Exact spectral reflectance projected to linear RGB: shape ``cos_theta.shape + (3,)``
    (kept by :mod:`shadefit.data.memo`)."""
    settings = settings or ColourSettings()
    cos = np.asarray(cos_theta, np.float64)
    return memoised(
        "fresnel.rgb_reflectance",
        (constants, cos, settings),
        lambda: _rgb_reflectance(constants, cos, settings),
        code=("fresnel", "data"),
    )


def _rgb_reflectance(
    constants: OpticalConstants | SampledConstants,
    cos_theta: FloatArray,
    settings: ColourSettings,
) -> FloatArray:
    sampled = (
        constants.resample(settings.grid) if isinstance(constants, OpticalConstants) else constants
    )
    if sampled.wavelength_nm.shape != settings.grid.wavelengths_nm.shape or not np.allclose(
        sampled.wavelength_nm, settings.grid.wavelengths_nm
    ):
        raise ValueError(
            f"`constants` {sampled.name!r} are sampled on another grid than "
            f"`settings.grid` ({settings.grid})"
        )
    with float64():
        out = _rgb(
            jnp.asarray(cos_theta, dtype=jnp.float64),
            jnp.asarray(sampled.n),
            jnp.asarray(sampled.k),
            jnp.asarray(rgb_weights(settings)),
        )
        return np.asarray(out)


def three_wavelength_constants(
    constants: OpticalConstants, wavelengths_nm: tuple[float, float, float] = THREE_WAVELENGTHS_NM
) -> tuple[FloatArray, FloatArray]:
    """``(n_rgb, k_rgb)``: the constants sampled at one wavelength per channel."""
    n, k = constants.evaluate(np.asarray(wavelengths_nm, dtype=np.float64))
    return n, k


def three_wavelength_reflectance(
    constants: OpticalConstants,
    cos_theta: ArrayLike,
    wavelengths_nm: tuple[float, float, float] = THREE_WAVELENGTHS_NM,
) -> FloatArray:
    """The shortcut: Fresnel per channel with ``n, k`` at three wavelengths, ``(..., 3)``."""
    n, k = three_wavelength_constants(constants, wavelengths_nm)
    return spectral_reflectance(
        SampledConstants(constants.name, np.asarray(wavelengths_nm), n, k), cos_theta
    )
