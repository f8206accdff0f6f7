"""The emitted Fresnel shaders, run on the GPU against their references (issue 4).

For each metal and model of a GLSL file made by :func:`fits.emit_glsl` (the same path as
``shadefit glsl``), the per-metal functions run over float32 ``cos_theta`` values: the
fit's evaluation grids (2 × 2049 points and 2 × 64 clustered at the ends), a uniform
4096-point grid, and the ends: 0, 1,
the smallest float32 above 0 (subnormal and normal) and the largest below 1. The results
are compared with the float64 JAX twin of the same model and parameters (parity), and
with the exact spectral reflectance (the error the fit reported, and CIEDE2000).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun
from shadefit.fits import MODELS, FittedMetal, evaluation_cosines
from shadefit.fresnel import ColourSettings, delta_e_2000, float64, rgb_reflectance

__all__ = ["GPUCheck", "gpu_cosines", "run_gpu_checks"]

#: Issue 4: GPU against the float64 JAX twin, and the fit's reported error reproduced.
PARITY_TOLERANCE = 1e-5
REPRODUCE_TOLERANCE = 1e-5
UNIFORM_POINTS = 4096


def gpu_cosines() -> NDArray[np.float32]:
    """The float32 cos θ values every check runs on, sorted, each once."""
    angle, uniform, clustered = evaluation_cosines()
    tiny = np.finfo(np.float32)
    ends = np.array(
        [0.0, 1.0, tiny.smallest_subnormal, tiny.smallest_normal, np.nextafter(np.float32(1), 0)]
    )
    values = np.concatenate([angle, uniform, clustered, np.linspace(0, 1, UNIFORM_POINTS), ends])
    return np.unique(values.astype(np.float32))


@dataclass(frozen=True)
class GPUCheck:
    """One metal and model on the GPU."""

    metal: str
    model: str
    function: str
    samples: int
    parity_max_abs: float  # GPU float32 vs JAX float64, worst channel
    max_abs: NDArray[np.float64]  # GPU vs spectral truth, per channel
    reported_max_abs: NDArray[np.float64]  # what the fit reported
    delta_e_max: float
    finite: bool

    @property
    def reproduces(self) -> bool:
        return bool(np.all(np.abs(self.max_abs - self.reported_max_abs) <= REPRODUCE_TOLERANCE))

    def as_dict(self) -> dict[str, object]:
        return {
            "metal": self.metal,
            "model": self.model,
            "function": self.function,
            "samples": self.samples,
            "parity_max_abs": self.parity_max_abs,
            "max_abs": self.max_abs.tolist(),
            "reported_max_abs": self.reported_max_abs.tolist(),
            "delta_e_2000_max": self.delta_e_max,
            "finite": self.finite,
        }


def run_gpu_checks(
    fitted: Sequence[FittedMetal], library: str, settings: ColourSettings
) -> list[GPUCheck]:
    """Run every fitted model of ``fitted`` on the GPU, from the shader file ``library``
    (which holds ``fresnel_<metal>_<model>`` for each; other effects' functions may be
    there too)."""
    cos32 = gpu_cosines()
    cos64 = cos32.astype(np.float64)
    checks = []
    for item in fitted:
        outputs = {
            f"out_{fit.model}": f"fresnel_{item.identifier}_{fit.model}(cos_theta)"
            for fit in item.fits
        }
        results = glrun.evaluate(
            library, outputs, {"cos_theta": cos32}, name=f"fresnel_{item.identifier}"
        )
        exact = rgb_reflectance(item.metal.constants, cos64, settings)
        for fit in item.fits:
            gpu = results[f"out_{fit.model}"].astype(np.float64)
            with float64():
                reference = np.asarray(MODELS[fit.model].evaluate(cos64, fit.params), np.float64)
            finite = bool(np.all(np.isfinite(gpu)))
            checks.append(
                GPUCheck(
                    metal=item.metal.label,
                    model=fit.model,
                    function=f"fresnel_{item.identifier}_{fit.model}",
                    samples=len(cos32),
                    parity_max_abs=float(np.max(np.abs(gpu - reference))) if finite else np.inf,
                    max_abs=np.abs(gpu - exact).max(axis=0) if finite else np.full(3, np.inf),
                    reported_max_abs=np.asarray(fit.errors.max_abs, np.float64),
                    delta_e_max=float(np.max(delta_e_2000(gpu, exact, settings)))
                    if finite
                    else np.inf,
                    finite=finite,
                )
            )
    return checks
