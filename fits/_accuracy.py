"""The errors reported for a fitted model (DESIGN.md "I.", "Error").

Per channel, on the evaluation grids of the :class:`~fits._targets.Target` (2049 points
uniform in θ and 2049 uniform in cos θ, so both grazing and normal incidence are dense):

- ``max_abs``: the largest ``|model − exact|`` over both grids and 64 points clustered
  geometrically within 1e-8–1e-2 of each end (within about 1e-8 of the continuous
  maximum mid-range, 2e-7 near grazing, where the error bends sharply);
- ``rms``: the root mean square error in the fit's weighting (the θ grid for ``angle``,
  the cos θ grid for ``cos``, cosine-weighted for ``hemisphere``), trapezoid weights;
- ``hemispherical``: the cosine-weighted hemispherical average of ``|model − exact|``,
  ``∫ |e| 2 cos θ d(cos θ)``;

and for the colour: ``delta_e_max``, the largest CIEDE2000 difference between the
reflected colour of the model and the exact one (white light; for spectral targets both
spectra are projected to RGB first).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit.fresnel import delta_e_2000_lab, rgb_to_lab

from ._fresnel_fits import sample_cosines
from ._targets import EVALUATION_SAMPLES, Target

__all__ = ["FitErrors", "fit_errors"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class FitErrors:
    """Per-channel error figures and the worst colour difference."""

    max_abs: FloatArray
    rms: FloatArray
    hemispherical: FloatArray
    delta_e_max: float

    @property
    def worst(self) -> float:
        """The largest ``max_abs`` over the channels (what budgets gate)."""
        return float(self.max_abs.max())

    def as_dict(self) -> dict[str, object]:
        return {
            "max_abs": [float(v) for v in self.max_abs],
            "rms": [float(v) for v in self.rms],
            "hemispherical": [float(v) for v in self.hemispherical],
            "max_abs_worst": self.worst,
            "delta_e_2000_max": self.delta_e_max,
        }


@functools.cache
def _weights(count: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    return tuple(sample_cosines(count, w)[1] for w in ("angle", "cos", "hemisphere"))  # type: ignore[return-value]


def fit_errors(t: Target, approximation: FloatArray) -> FitErrors:
    """Errors of ``approximation``, the model on ``t.eval_all``, shape ``(2M + 2E, C)``."""
    approximation = np.asarray(approximation, dtype=np.float64)
    if approximation.shape != t.eval_values.shape:
        raise ValueError(
            f"approximation has shape {approximation.shape}; expected {t.eval_values.shape}"
        )
    error = approximation - t.eval_values
    m = EVALUATION_SAMPLES
    on_angle, on_cos = error[:m], error[m : 2 * m]
    w_angle, w_cos, w_hemisphere = _weights(m)
    if t.weighting == "angle":
        rms = np.sqrt(w_angle @ (on_angle * on_angle))
    else:
        w = w_hemisphere if t.weighting == "hemisphere" else w_cos
        rms = np.sqrt(w @ (on_cos * on_cos))
    rgb = approximation if t.spectral_weights is None else approximation @ t.spectral_weights.T
    delta_e = delta_e_2000_lab(rgb_to_lab(rgb, t.settings), t.eval_lab)
    return FitErrors(
        max_abs=np.abs(error).max(axis=0),
        rms=rms,
        hemispherical=w_hemisphere @ np.abs(on_cos),
        delta_e_max=float(np.max(delta_e)),
    )
