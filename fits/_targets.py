"""What the models are fitted to and judged against: one metal's exact curves.

A :class:`Target` holds, for one metal, the exact reflectance per channel (RGB: the
spectral reflectance projected at each angle, DESIGN.md "I."; spectral: one channel per
wavelength) at the fit samples and on a denser evaluation grid, uniform in angle and in
cos θ, on which every reported error is measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit.data.options import EVALUATION_SAMPLES, FIT_SAMPLES, MAX_FIT_SAMPLES
from shadefit.fresnel import (
    F82_COS,
    ColourSettings,
    Metal,
    rgb_reflectance,
    rgb_to_lab,
    rgb_weights,
    spectral_reflectance,
    unknown_name,
)

from ._fresnel_fits import sample_cosines

__all__ = [
    "END_SAMPLES",
    "EVALUATION_SAMPLES",
    "FIT_SAMPLES",
    "TARGETS",
    "Target",
    "evaluation_cosines",
    "target",
]

FloatArray = NDArray[np.float64]

TARGETS = ("rgb", "spectral")
#: Points clustered at each end (geometric, 1e-8 to 1e-2 from 0 and from 1): a curve can
#: bend within 1e-6 of normal incidence (n → 0) where the uniform grids do not look.
END_SAMPLES = 64


def evaluation_cosines() -> tuple[FloatArray, FloatArray, FloatArray]:
    """The evaluation grids: uniform in θ, uniform in cos θ, and the two end clusters."""
    angle_grid, _ = sample_cosines(EVALUATION_SAMPLES, "angle")
    cos_grid, _ = sample_cosines(EVALUATION_SAMPLES, "cos")
    offsets = np.geomspace(1e-8, 1e-2, END_SAMPLES)
    return angle_grid, cos_grid, np.concatenate([offsets, 1 - offsets])


@dataclass(frozen=True, eq=False)
class Target:
    """One metal's exact curves, per channel, at the fit samples and the evaluation grid."""

    metal: str  # "Au@McPeak"
    kind: str  # "rgb" | "spectral"
    channels: tuple[str, ...]
    settings: ColourSettings
    weighting: str
    cos: FloatArray  # fit samples (N,), increasing, 0 and 1 included
    weights: FloatArray  # (N,), sum 1
    values: FloatArray  # (N, C)
    f0: FloatArray  # (C,): exact at c = 1
    f82: FloatArray  # (C,): exact at c = 1/7
    eval_angle_cos: FloatArray  # (M,), uniform in θ
    eval_cos: FloatArray  # (M,), uniform in cos θ
    eval_ends: FloatArray  # (2E,), clustered at 0 and 1
    eval_values: FloatArray  # (2M + 2E, C): at eval_angle_cos, eval_cos, eval_ends
    eval_rgb: FloatArray  # (2M + 2E, 3): the exact reflected colour there
    eval_lab: FloatArray  # (2M + 2E, 3): its CIE L*a*b*
    spectral_weights: FloatArray | None  # (3, Nλ) RGB projection of spectral channels
    wavelength_n: FloatArray  # (Nλ,): the measured n on the colour grid
    wavelength_k: FloatArray  # (Nλ,): the measured k on the colour grid

    @property
    def eval_all(self) -> FloatArray:
        return np.concatenate([self.eval_angle_cos, self.eval_cos, self.eval_ends])


def target(
    metal: Metal,
    kind: str = "rgb",
    settings: ColourSettings | None = None,
    weighting: str = "cos",
    samples: int = FIT_SAMPLES,
) -> Target:
    """The exact curves of ``metal`` for fitting per RGB channel or per wavelength."""
    if kind not in TARGETS:
        raise unknown_name("fit target", kind, TARGETS)
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer):
        raise TypeError(f"`samples` must be an int, got {samples!r}")
    if not 8 <= samples <= MAX_FIT_SAMPLES:
        raise ValueError(f"`samples` must lie in [8, {MAX_FIT_SAMPLES}], got {samples}")
    settings = settings or ColourSettings()
    c, w = sample_cosines(samples, weighting)
    angle_grid, cos_grid, ends = evaluation_cosines()
    everything = np.concatenate([c, [F82_COS], angle_grid, cos_grid, ends])
    sampled = metal.constants.resample(settings.grid)
    if kind == "rgb":
        curves = rgb_reflectance(sampled, everything, settings)
        channels: tuple[str, ...] = ("r", "g", "b")
        eval_rgb = curves[len(c) + 1 :]
        weights = None
    else:
        curves = spectral_reflectance(sampled, everything)
        channels = tuple(f"{w:g}nm" for w in sampled.wavelength_nm)
        weights = rgb_weights(settings)
        eval_rgb = curves[len(c) + 1 :] @ weights.T
    n = len(c)
    return Target(
        metal=metal.label,
        kind=kind,
        channels=channels,
        settings=settings,
        weighting=weighting,
        cos=c,
        weights=w,
        values=curves[:n],
        f0=curves[n - 1],
        f82=curves[n],
        eval_angle_cos=angle_grid,
        eval_cos=cos_grid,
        eval_ends=ends,
        eval_values=curves[n + 1 :],
        eval_rgb=eval_rgb,
        eval_lab=rgb_to_lab(eval_rgb, settings),
        spectral_weights=weights,
        wavelength_n=np.asarray(sampled.n, dtype=np.float64),
        wavelength_k=np.asarray(sampled.k, dtype=np.float64),
    )
