"""Optical constants ``n + i k`` over wavelength, and their resampling.

Wavelengths are in nanometres and ``k >= 0`` (docs/conventions.md). Datasets are stored as
they were measured (tabulated) or as a dispersion formula, and resampled by linear
interpolation onto the grid the colorimetry needs. Nothing is ever extrapolated: asking
for a wavelength outside the dataset's range is a :class:`~fresnel.RangeError` that
names the dataset, its range and the range needed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import DataError, RangeError
from ._refractiveindex_formulas import evaluate_formula

__all__ = [
    "DispersionFormula",
    "OpticalConstants",
    "SampledConstants",
    "Tabulated",
    "WavelengthGrid",
]

FloatArray = NDArray[np.float64]

#: Relative slack on range checks, so that a grid end that equals a dataset end up to
#: the µm → nm conversion's round-off (e.g. 0.38 µm → 380.00000000000006 nm) is inside.
RANGE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class WavelengthGrid:
    """A uniform wavelength grid in nm, ends included (default 380–780 nm, 5 nm)."""

    start_nm: float = 380.0
    end_nm: float = 780.0
    step_nm: float = 5.0

    def __post_init__(self) -> None:
        if not (self.step_nm > 0 and self.end_nm > self.start_nm > 0):
            raise ValueError(
                "`WavelengthGrid` needs 0 < start_nm < end_nm and step_nm > 0; got "
                f"start_nm={self.start_nm}, end_nm={self.end_nm}, step_nm={self.step_nm}"
            )
        count = (self.end_nm - self.start_nm) / self.step_nm
        if abs(count - round(count)) > 1e-9:
            raise ValueError(
                f"`WavelengthGrid` step_nm={self.step_nm} does not divide "
                f"{self.start_nm}–{self.end_nm} nm into whole steps"
            )

    @property
    def wavelengths_nm(self) -> FloatArray:
        count = round((self.end_nm - self.start_nm) / self.step_nm) + 1
        return self.start_nm + self.step_nm * np.arange(count, dtype=np.float64)

    def __str__(self) -> str:
        return f"{self.start_nm:g}-{self.end_nm:g} nm step {self.step_nm:g} nm"


def _covers(range_nm: tuple[float, float], lo: float, hi: float) -> bool:
    slack = RANGE_TOLERANCE * max(abs(hi), 1.0)
    return range_nm[0] <= lo + slack and hi - slack <= range_nm[1]


@dataclass(frozen=True, eq=False)
class Tabulated:
    """Values tabulated at strictly increasing wavelengths (nm); linear in between."""

    wavelength_nm: FloatArray
    values: FloatArray

    @property
    def range_nm(self) -> tuple[float, float]:
        return float(self.wavelength_nm[0]), float(self.wavelength_nm[-1])

    def __call__(self, wavelength_nm: FloatArray) -> FloatArray:
        return np.interp(wavelength_nm, self.wavelength_nm, self.values)


@dataclass(frozen=True, eq=False)
class DispersionFormula:
    """A refractiveindex.info dispersion formula, valid over ``range_nm``."""

    number: int
    coefficients: FloatArray
    range_nm: tuple[float, float]

    def __call__(self, wavelength_nm: FloatArray) -> FloatArray:
        return evaluate_formula(self.number, self.coefficients, np.asarray(wavelength_nm) / 1000)


Component = Tabulated | DispersionFormula


@dataclass(frozen=True, eq=False)
class OpticalConstants:
    """Complex IOR ``n + i k`` of one dataset as a function of wavelength.

    Attributes
    ----------
    name
        ``Metal@Dataset`` for database entries, the file name for user files.
    n, k
        The real and imaginary parts; ``k is None`` means a dielectric (``k = 0``).
    citation
        Plain-text reference of the measurement.
    source
        Where the numbers came from (database shelf/book/page and version, or a path).
    """

    name: str
    n: Component
    k: Component | None
    citation: str = ""
    source: str = ""
    comments: str = field(default="", compare=False)

    @property
    def range_nm(self) -> tuple[float, float]:
        """Wavelengths where both n and k are defined."""
        lo, hi = self.n.range_nm
        if self.k is not None:
            lo, hi = max(lo, self.k.range_nm[0]), min(hi, self.k.range_nm[1])
        return lo, hi

    def covers(self, start_nm: float, end_nm: float) -> bool:
        return _covers(self.range_nm, start_nm, end_nm)

    def evaluate(self, wavelength_nm: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(n, k)`` at ``wavelength_nm``; raises :class:`RangeError` outside the data."""
        wl = np.asarray(wavelength_nm, dtype=np.float64)
        lo, hi = float(np.min(wl)), float(np.max(wl))
        if not self.covers(lo, hi):
            r0, r1 = self.range_nm
            where = f"{self.source}: " if self.source else ""
            hint = (
                "; its wavelengths look like micrometres: name the column `wavelength_um`"
                if r1 < 100 and lo >= 100
                else ""
            )
            raise RangeError(
                f"{where}dataset {self.name!r} covers {r0:g}-{r1:g} nm, but {lo:g}-{hi:g} nm "
                "is needed; shadefit does not extrapolate: choose another dataset "
                f"(`shadefit metals --all-datasets`) or a file that covers it{hint}"
            )
        n = np.asarray(self.n(wl), dtype=np.float64)
        k = np.zeros_like(n) if self.k is None else np.asarray(self.k(wl), dtype=np.float64)
        bad = ~np.isfinite(n) | (n < 0) | ~np.isfinite(k) | (k < 0)
        if bad.any():
            at = float(wl.ravel()[np.flatnonzero(bad.ravel())[0]])
            raise DataError(
                f"dataset {self.name!r} gives an unphysical index at {at:g} nm "
                f"(n must be finite and >= 0, k finite and >= 0)"
            )
        return n, k

    def resample(self, grid: WavelengthGrid) -> SampledConstants:
        """The constants on ``grid`` (linear interpolation, never extrapolation)."""
        wl = grid.wavelengths_nm
        n, k = self.evaluate(wl)
        return SampledConstants(self.name, wl, n, k, self.citation, self.source)


@dataclass(frozen=True, eq=False)
class SampledConstants:
    """Optical constants on a wavelength grid: what the spectral references consume."""

    name: str
    wavelength_nm: FloatArray
    n: FloatArray
    k: FloatArray
    citation: str = ""
    source: str = ""
