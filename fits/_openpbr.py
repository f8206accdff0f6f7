"""OpenPBR's metal parameters from a metal's exact Fresnel (DESIGN.md "Outputs"): the F82-tint
model (Kutz et al. 2021, "Novel aspects of the Adobe Standard Material", §3; OpenPBR
1.1, "Metal") reads

    F(μ) = Schlick(F0, μ) − μ (1 − μ)⁶ · Schlick(F0, μ̄)(1 − t) / (μ̄ (1 − μ̄)⁶),   μ̄ = 1/7,

with ``base_color`` = F0 and ``specular_color`` = t, so that ``F(μ̄) = Schlick(F0, μ̄)·t``
meets the exact reflectance ``F82`` at 82°: ``t = F82 / Schlick(F0, μ̄)``. Both colours
must lie in [0, 1]. Where the exact F0 does not (gold and copper red in linear sRGB), a
policy decides, and the tint is always recomputed from the F0 actually exported:

- ``clip``: F0 clipped to [0, 1], then ``t = F82 / Schlick(F0_clipped, μ̄)``, clipped;
- ``normalise``: where the largest F0 channel exceeds 1, F0 and F82 are divided by it
  (the hue kept, as the Adobe Standard Material's generator does), then as ``clip``.

:func:`openpbr_metal` also measures the exported pair against the exact curve at 0°, at
82° and over the whole range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit.data.options import OUT_OF_GAMUT_POLICIES
from shadefit.fresnel import ColourSettings, Metal, float64, rgb_reflectance

__all__ = ["OpenPbrMetal", "openpbr_metal", "openpbr_pair", "openpbr_reflectance"]

F64 = NDArray[np.float64]
#: OpenPBR's reference angle for the tint: cos θ = 1/7 (about 81.8°).
MU_BAR = 1.0 / 7.0
#: Angles (uniform in θ over [0°, 90°]) the exported pair's whole-range error is taken on.
ERROR_ANGLES = 901


def _schlick(f0: F64, mu: ArrayLike) -> F64:
    m = 1.0 - np.asarray(mu, np.float64)
    return f0 + (1.0 - f0) * m**5


def openpbr_reflectance(base_color: ArrayLike, specular_color: ArrayLike, mu: ArrayLike) -> F64:
    """``(N, 3)``: the reflectance a renderer evaluates from the exported pair at the
    cosines ``mu`` ``(N,)`` (the module's formula)."""
    f0 = np.asarray(base_color, np.float64)
    t = np.asarray(specular_color, np.float64)
    c = np.asarray(mu, np.float64)[:, None]
    a = _schlick(f0, MU_BAR) * (1.0 - t) / (MU_BAR * (1.0 - MU_BAR) ** 6)
    return _schlick(f0, c) - a * c * (1.0 - c) ** 6


def openpbr_pair(
    f0: ArrayLike, f82: ArrayLike, policy: str
) -> tuple[F64, F64, float, tuple[str, ...]]:
    """``(base_color, specular_color, scale, clipped)`` from the exact F0 and F82: the
    exported colours, what F0 and F82 were divided by (1 unless normalised), and which
    colours still needed clipping to [0, 1]."""
    if policy not in OUT_OF_GAMUT_POLICIES:
        raise ValueError(
            f"unknown out-of-gamut policy {policy!r}: expected one of "
            f"{', '.join(OUT_OF_GAMUT_POLICIES)}"
        )
    f0 = np.asarray(f0, np.float64)
    f82 = np.asarray(f82, np.float64)
    largest = float(np.max(f0))
    scale = largest if policy == "normalise" and largest > 1.0 else 1.0
    f0, f82 = f0 / scale, f82 / scale
    clipped = []
    if np.any((f0 < 0) | (f0 > 1)):
        clipped.append("base_color")
    base = np.clip(f0, 0.0, 1.0)
    tint = f82 / np.maximum(_schlick(base, MU_BAR), 1e-300)
    if np.any((tint < 0) | (tint > 1)):
        clipped.append("specular_color")
    return base, np.clip(tint, 0.0, 1.0), scale, tuple(clipped)


@dataclass(frozen=True)
class OpenPbrMetal:
    """A metal's exported OpenPBR pair, how it was made and how far it is from the truth
    (largest absolute RGB error of the pair's curve against the exact one)."""

    base_color: F64
    specular_color: F64
    policy: str
    scale: float
    clipped: tuple[str, ...]
    error_0: float
    error_82: float
    max_error: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "base_color": [float(v) for v in self.base_color],
            "specular_color": [float(v) for v in self.specular_color],
            "out_of_gamut": self.policy,
            "normalised_by": self.scale,
            "clipped": list(self.clipped),
            "error": {"at_0_deg": self.error_0, "at_82_deg": self.error_82, "max": self.max_error},
        }

    def describe(self) -> str:
        """One line: the policy's effect and the errors."""
        made = f"F0 and F82 divided by {self.scale:.4g}" if self.scale != 1.0 else "unnormalised"
        clip = (
            f"clipped to [0, 1]: {', '.join(self.clipped)}" if self.clipped else "nothing clipped"
        )
        return (
            f"{self.policy} ({made}; {clip}); largest error of the exported pair: "
            f"{self.error_0:.4f} at 0 deg, {self.error_82:.4f} at 82 deg, "
            f"{self.max_error:.4f} over 0-90 deg"
        )


def openpbr_metal(metal: Metal, settings: ColourSettings, policy: str = "clip") -> OpenPbrMetal:
    """The OpenPBR pair of ``metal`` in ``settings``' working space, from its exact
    spectral Fresnel (F0 at normal incidence, F82 at cos θ = 1/7)."""
    theta = np.linspace(0.0, math.pi / 2, ERROR_ANGLES)
    mu = np.concatenate([[1.0, MU_BAR], np.cos(theta)])
    with float64():
        exact = np.asarray(rgb_reflectance(metal.constants, mu, settings), np.float64)
    base, tint, scale, clipped = openpbr_pair(exact[0], exact[1], policy)
    error = np.abs(openpbr_reflectance(base, tint, mu) - exact).max(axis=1)
    return OpenPbrMetal(
        base,
        tint,
        policy,
        scale,
        clipped,
        float(error[0]),
        float(error[1]),
        float(error.max()),
    )
