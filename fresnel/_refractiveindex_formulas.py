"""Dispersion formulas of the refractiveindex.info database ("formula 1" … "formula 9").

The formulas as documented by refractiveindex.info (M. N. Polyanskiy, "Refractiveindex.info
database of optical constants", Sci. Data 11, 94 (2024), doi:10.1038/s41597-023-02898-2,
and the database's ``database/doc/Dispersion formulas.pdf``). Wavelength λ in µm;
``C1 … Cn`` are the entry's ``coefficients`` (``C[0]`` is C1 here). Each returns the real
index n; the extinction coefficient of such an entry comes from a separate
``tabulated k`` block, if any.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["FORMULAS", "evaluate_formula"]

FloatArray = NDArray[np.float64]


def _pairs(c: FloatArray, start: int) -> list[tuple[float, float]]:
    return [(float(c[i]), float(c[i + 1])) for i in range(start, len(c) - 1, 2)]


def _sellmeier(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 1: n² − 1 = C1 + Σ C_i λ² / (λ² − C_{i+1}²)."""
    l2 = lam**2
    eps = 1 + c[0] + sum(b * l2 / (l2 - d**2) for b, d in _pairs(c, 1))
    return np.sqrt(eps)


def _sellmeier2(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 2: n² − 1 = C1 + Σ C_i λ² / (λ² − C_{i+1})."""
    l2 = lam**2
    eps = 1 + c[0] + sum(b * l2 / (l2 - d) for b, d in _pairs(c, 1))
    return np.sqrt(eps)


def _polynomial(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 3: n² = C1 + Σ C_i λ^C_{i+1}."""
    return np.sqrt(c[0] + sum(b * lam**e for b, e in _pairs(c, 1)))


def _refractiveindex_info(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 4: n² = C1 + C2 λ^C3/(λ² − C4^C5) + C6 λ^C7/(λ² − C8^C9) + Σ C_i λ^C_{i+1}."""
    c = np.concatenate([c, np.zeros(max(0, 17 - len(c)))])
    l2 = lam**2
    eps = c[0] + c[1] * lam ** c[2] / (l2 - c[3] ** c[4]) + c[5] * lam ** c[6] / (l2 - c[7] ** c[8])
    eps = eps + sum(b * lam**e for b, e in _pairs(c, 9))
    return np.sqrt(eps)


def _cauchy(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 5: n = C1 + Σ C_i λ^C_{i+1}."""
    return c[0] + sum(b * lam**e for b, e in _pairs(c, 1)) + 0 * lam


def _gases(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 6: n − 1 = C1 + Σ C_i / (C_{i+1} − λ⁻²)."""
    return 1 + c[0] + sum(b / (d - lam**-2.0) for b, d in _pairs(c, 1)) + 0 * lam


def _herzberger(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 7: n = C1 + C2/(λ² − 0.028) + C3/(λ² − 0.028)² + C4 λ² + C5 λ⁴ + C6 λ⁶."""
    c = np.concatenate([c, np.zeros(max(0, 6 - len(c)))])
    l2 = lam**2
    q = 1 / (l2 - 0.028)
    return c[0] + c[1] * q + c[2] * q**2 + c[3] * l2 + c[4] * l2**2 + c[5] * l2**3


def _retro(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 8: (n² − 1)/(n² + 2) = C1 + C2 λ²/(λ² − C3) + C4 λ²."""
    c = np.concatenate([c, np.zeros(max(0, 4 - len(c)))])
    l2 = lam**2
    r = c[0] + c[1] * l2 / (l2 - c[2]) + c[3] * l2
    return np.sqrt((1 + 2 * r) / (1 - r))


def _exotic(lam: FloatArray, c: FloatArray) -> FloatArray:
    """Formula 9: n² = C1 + C2/(λ² − C3) + C4 (λ − C5) / ((λ − C5)² + C6)."""
    c = np.concatenate([c, np.zeros(max(0, 6 - len(c)))])
    d = lam - c[4]
    return np.sqrt(c[0] + c[1] / (lam**2 - c[2]) + c[3] * d / (d**2 + c[5]))


FORMULAS: dict[int, Callable[[FloatArray, FloatArray], FloatArray]] = {
    1: _sellmeier,
    2: _sellmeier2,
    3: _polynomial,
    4: _refractiveindex_info,
    5: _cauchy,
    6: _gases,
    7: _herzberger,
    8: _retro,
    9: _exotic,
}


def evaluate_formula(
    number: int, coefficients: FloatArray, wavelength_um: FloatArray
) -> FloatArray:
    """Real index n of refractiveindex.info formula ``number`` at ``wavelength_um`` (µm)."""
    try:
        formula = FORMULAS[number]
    except KeyError:
        raise ValueError(f"`number` must be one of {sorted(FORMULAS)}; got {number}") from None
    lam = np.asarray(wavelength_um, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray(
            formula(lam, np.asarray(coefficients, dtype=np.float64)), dtype=np.float64
        )
