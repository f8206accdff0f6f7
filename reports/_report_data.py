"""The numbers behind the report of ``shadefit run`` (issue 5): every number a figure or
table of report.html shows, also written to results.json (DESIGN.md "Outputs").

Per material: the exact RGB reflectance over angle and each fitted model's (float64,
with the float32 parameters that were emitted), the three-wavelength shortcut
(:func:`fresnel.three_wavelength_reflectance`) and its error against the spectral truth,
the spectral ``n`` and ``k`` of the dataset in use, and F0 of every dataset of the metal
in the database (the spread of the measurements themselves).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shadefit.data.memo import memoised
from shadefit.fits import MODELS, FittedMetal, evaluation_cosines
from shadefit.fresnel import (
    THREE_WAVELENGTHS_NM,
    USER_FILE,
    ColourSettings,
    DataError,
    RangeError,
    delta_e_2000,
    float64,
    metal_datasets,
    rgb_reflectance,
    three_wavelength_constants,
    three_wavelength_reflectance,
)

__all__ = ["CURVE_STEP_DEG", "DatasetF0", "MaterialData", "material_data", "rounded"]

#: Angle step of the plotted curves (degrees, 0 to 90 inclusive).
CURVE_STEP_DEG = 0.5
#: Significant digits of the plotted series in results.json (the float32 the GPU sees
#: carries about 7; the fits' own errors are written in full elsewhere).
SERIES_DIGITS = 7

FloatArray = NDArray[np.float64]


def rounded(values: FloatArray) -> list[Any]:
    """``values`` as nested lists of floats with :data:`SERIES_DIGITS` digits."""
    flat = [float(f"{v:.{SERIES_DIGITS}g}") for v in np.asarray(values, np.float64).ravel()]
    return np.asarray(flat).reshape(np.shape(values)).tolist()


@dataclass(frozen=True)
class DatasetF0:
    """F0 (linear RGB) of one dataset of the metal, or why it cannot be used."""

    dataset: str
    f0: tuple[float, float, float] | None
    delta_e: float | None  # CIEDE2000 of F0 against the dataset in use
    in_use: bool
    range_nm: tuple[float, float]
    unusable: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {
            "dataset": self.dataset,
            "f0": None if self.f0 is None else list(self.f0),
            "delta_e_2000_to_used": self.delta_e,
            "in_use": self.in_use,
            "range_nm": list(self.range_nm),
            "unusable": self.unusable,
        }


@dataclass(frozen=True, eq=False)
class MaterialData:
    """The report's numbers for one material (see module)."""

    angles_deg: FloatArray
    exact: FloatArray  # (angles, 3)
    models: dict[str, FloatArray]  # model → (angles, 3)
    shortcut: FloatArray  # (angles, 3)
    shortcut_max_abs: FloatArray  # (3,), on the fits' evaluation grids
    shortcut_delta_e_max: float
    shortcut_n: FloatArray
    shortcut_k: FloatArray
    wavelengths_nm: FloatArray
    n: FloatArray
    k: FloatArray
    citation: str
    source: str
    datasets: tuple[DatasetF0, ...]

    def as_dict(self) -> dict[str, Any]:
        return {
            "curves": {
                "angle_deg": rounded(self.angles_deg),
                "exact": rounded(self.exact),
                "models": {name: rounded(values) for name, values in self.models.items()},
                "three_wavelength": rounded(self.shortcut),
            },
            "three_wavelength": {
                "wavelengths_nm": list(THREE_WAVELENGTHS_NM),
                "n": self.shortcut_n.tolist(),
                "k": self.shortcut_k.tolist(),
                "max_abs": self.shortcut_max_abs.tolist(),
                "delta_e_2000_max": self.shortcut_delta_e_max,
            },
            "optical_constants": {
                "citation": self.citation,
                "source": self.source,
                "wavelength_nm": self.wavelengths_nm.tolist(),
                "n": rounded(self.n),
                "k": rounded(self.k),
            },
            "f0_datasets": [d.as_dict() for d in self.datasets],
        }

    @property
    def f0_spread(self) -> FloatArray | None:
        """Max − min of F0 per channel over the usable datasets (None if fewer than 2)."""
        values = np.array([d.f0 for d in self.datasets if d.f0 is not None])
        if len(values) < 2:
            return None
        return np.asarray(values.max(axis=0) - values.min(axis=0))


def _datasets(item: FittedMetal, settings: ColourSettings, used_f0: FloatArray) -> list[DatasetF0]:
    metal = item.metal
    if metal.dataset == USER_FILE or metal.dielectric:  # one dataset
        return [
            DatasetF0(metal.dataset, tuple(used_f0.tolist()), 0.0, True, metal.constants.range_nm)
        ]
    grid = settings.grid
    out = []
    for name, constants in metal_datasets(metal.key).items():
        in_use = name == metal.dataset
        if not constants.covers(grid.start_nm, grid.end_nm):
            lo, hi = constants.range_nm
            reason = f"covers {lo:g}-{hi:g} nm, not {grid.start_nm:g}-{grid.end_nm:g} nm"
            out.append(DatasetF0(name, None, None, in_use, constants.range_nm, reason))
            continue
        try:
            f0 = rgb_reflectance(constants, np.array([1.0]), settings)[0]
        except (DataError, RangeError) as error:
            out.append(DatasetF0(name, None, None, in_use, constants.range_nm, str(error)))
            continue
        delta = float(delta_e_2000(f0, used_f0, settings))
        out.append(
            DatasetF0(
                name, (float(f0[0]), float(f0[1]), float(f0[2])), delta, in_use, constants.range_nm
            )
        )
    return out


def material_data(item: FittedMetal, settings: ColourSettings) -> MaterialData:
    """The report's numbers for ``item`` (its metal and every model fitted to it), kept by
    :mod:`shadefit.data.memo`."""
    return memoised(
        "reports.material_data",
        (item, settings),
        lambda: _material_data(item, settings),
        code=("reports", "fits", "fresnel", "data"),
    )


def _material_data(item: FittedMetal, settings: ColourSettings) -> MaterialData:
    constants = item.metal.constants
    angles = np.linspace(0.0, 90.0, round(90.0 / CURVE_STEP_DEG) + 1)
    cos = np.clip(np.cos(np.radians(angles)), 0.0, 1.0)
    cos[-1] = 0.0
    exact = rgb_reflectance(constants, cos, settings)
    with float64():
        models = {
            fit.model: np.asarray(MODELS[fit.model].evaluate(cos, fit.params), np.float64)
            for fit in item.fits
        }
    evaluation = np.concatenate(evaluation_cosines())
    truth = rgb_reflectance(constants, evaluation, settings)
    shortcut_eval = three_wavelength_reflectance(constants, evaluation)
    n3, k3 = three_wavelength_constants(constants)
    sampled = constants.resample(settings.grid)
    used_f0 = rgb_reflectance(constants, np.array([1.0]), settings)[0]
    return MaterialData(
        angles_deg=angles,
        exact=exact,
        models=models,
        shortcut=three_wavelength_reflectance(constants, cos),
        shortcut_max_abs=np.abs(shortcut_eval - truth).max(axis=0),
        shortcut_delta_e_max=float(np.max(delta_e_2000(shortcut_eval, truth, settings))),
        shortcut_n=n3,
        shortcut_k=k3,
        wavelengths_nm=sampled.wavelength_nm,
        n=sampled.n,
        k=sampled.k,
        citation=constants.citation,
        source=constants.source,
        datasets=tuple(_datasets(item, settings, used_f0)),
    )
