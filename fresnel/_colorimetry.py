"""All colorimetry of shadefit: spectra to linear RGB, and colour differences.

Everything goes through colour-science (Mansencal et al., *Colour 0.4*,
doi:10.5281/zenodo.3757045); this is the one module that imports it, lazily.

A reflectance spectrum ``R(λ)`` under illuminant ``S(λ)`` with colour-matching functions
``x̄, ȳ, z̄`` has tristimulus values (CIE 15:2018, eq. 7.1–7.3, normalised to Y = 1 for
the perfect reflector)

    X = Σ R S x̄ Δλ / Σ S ȳ Δλ   (likewise Y, Z)

which are adapted from the illuminant's white to the working space's white (CAT02) and
mapped to the space's linear RGB. Because the tabulated space white and the 5 nm spectral
white differ in the fourth decimal, each RGB row is finally scaled so that the perfect
reflector is exactly (1, 1, 1) (DESIGN.md, "Conventions"). The whole chain is one
3 × Nλ matrix, :func:`rgb_weights`. Values outside [0, 1] are kept, never clipped
(gold's red in sRGB is > 1 at grazing angles of some datasets; blue < 0 happens too).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit.data.memo import memoised

from ._errors import unknown_name
from ._optical_constants import WavelengthGrid

T = TypeVar("T")

__all__ = [
    "COLOUR_SPACES",
    "ColourSettings",
    "delta_e_2000",
    "delta_e_2000_lab",
    "out_of_gamut",
    "rgb_to_display",
    "rgb_to_lab",
    "rgb_weights",
    "spectrum_to_rgb",
]

FloatArray = NDArray[np.float64]

#: Working spaces by their shadefit name → colour-science's name (all linear: no CCTF).
COLOUR_SPACES: dict[str, str] = {
    "srgb": "sRGB",  # linear sRGB / Rec.709 primaries, D65 white
    "acescg": "ACEScg",  # AP1 primaries, ACES white (≈ D60)
    "display-p3": "Display P3",  # P3 primaries, D65 white
}

#: Observers by shadefit name → colour-science's name.
OBSERVERS: dict[str, str] = {
    "cie1931-2": "CIE 1931 2 Degree Standard Observer",
    "cie1964-10": "CIE 1964 10 Degree Standard Observer",
    # The physiologically based CMFs of CIE 170-1:2006 / CIE 2012 (LMS-based), adopted as
    # the CIE 2015 observers; tabulated from 390 nm.
    "cie2015-2": "CIE 2015 2 Degree Standard Observer",
    "cie2015-10": "CIE 2015 10 Degree Standard Observer",
}
#: A grid may start up to this far (nm) below an observer's first tabulated wavelength;
#: the colour-matching functions are zero there (the CIE 2015 observers are defined from
#: 390 nm, where they have fallen to 1 % of their peak; the default grid starts at 380).
CMF_ZERO_BELOW_NM = 10.0

#: Tolerance for calling an RGB value out of gamut (below 0 or above 1).
GAMUT_TOLERANCE = 1e-9

#: Chromatic adaptation used between the illuminant white and the working-space white.
CHROMATIC_ADAPTATION = "CAT02"


@dataclass(frozen=True)
class ColourSettings:
    """Colorimetric choices of a run; recorded in every output's provenance.

    Parameters
    ----------
    space
        Working space, one of :data:`COLOUR_SPACES` (default ``"srgb"``).
    illuminant
        A CIE illuminant name known to colour-science (default ``"D65"``).
    observer
        One of :data:`OBSERVERS` (default ``"cie1931-2"``).
    grid
        Wavelength grid of the spectral integration (default 380–780 nm, 5 nm).
    """

    space: str = "srgb"
    illuminant: str = "D65"
    observer: str = "cie1931-2"
    grid: WavelengthGrid = field(default_factory=WavelengthGrid)

    def __post_init__(self) -> None:
        if self.space not in COLOUR_SPACES:
            raise unknown_name("colour space", self.space, COLOUR_SPACES)
        if self.observer not in OBSERVERS:
            raise unknown_name("observer", self.observer, OBSERVERS)

    def describe(self) -> dict[str, Any]:
        return {
            "space": self.space,
            "space_name": COLOUR_SPACES[self.space] + " (linear)",
            "illuminant": self.illuminant,
            "observer": OBSERVERS[self.observer],
            "chromatic_adaptation": CHROMATIC_ADAPTATION,
            "wavelengths_nm": str(self.grid),
            "normalisation": "perfect reflector = (1, 1, 1)",
        }


def _colour() -> Any:
    import colour

    return colour


@cache
def _spectral_tables(settings: ColourSettings) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(CMFs Nλ×3, illuminant Nλ, illuminant white XYZ) on the settings' grid."""
    colour = _colour()
    grid = settings.grid
    illuminants = colour.SDS_ILLUMINANTS
    if settings.illuminant not in illuminants:
        raise unknown_name("illuminant", settings.illuminant, illuminants)
    cmfs = colour.MSDS_CMFS[OBSERVERS[settings.observer]]
    illuminant = illuminants[settings.illuminant]
    for what, domain, allowance in (
        ("observer", cmfs.domain, CMF_ZERO_BELOW_NM),
        ("illuminant", illuminant.domain, 0.0),
    ):
        if grid.start_nm < domain[0] - allowance or grid.end_nm > domain[-1]:
            raise ValueError(
                f"`grid` {grid} lies outside the {what}'s tabulation "
                f"{domain[0]:g}-{domain[-1]:g} nm"
            )
    wl = grid.wavelengths_nm
    inside = wl >= cmfs.domain[0]
    cmf = np.zeros((len(wl), 3))
    cmf[inside] = np.asarray(cmfs[wl[inside]], dtype=np.float64)
    spd = np.asarray(illuminant[wl], dtype=np.float64)
    xyz_weights = (spd[:, None] * cmf) / np.sum(spd * cmf[:, 1])
    return cmf, spd, xyz_weights.sum(axis=0)


@cache
def _xyz_to_rgb_matrix(settings: ColourSettings) -> FloatArray:
    """Matrix from XYZ (illuminant white) to the working space's linear RGB."""
    colour = _colour()
    _, _, white_xyz = _spectral_tables(settings)
    white_xy = colour.XYZ_to_xy(white_xyz)
    columns = colour.XYZ_to_RGB(
        np.eye(3),
        COLOUR_SPACES[settings.space],
        illuminant=white_xy,
        chromatic_adaptation_transform=CHROMATIC_ADAPTATION,
        apply_cctf_encoding=False,
    )
    return np.asarray(columns, dtype=np.float64).T


@cache
def _unnormalised_weights(settings: ColourSettings) -> FloatArray:
    cmf, spd, _ = _spectral_tables(settings)
    xyz_weights = (spd[:, None] * cmf / np.sum(spd * cmf[:, 1])).T  # 3 × Nλ
    return _xyz_to_rgb_matrix(settings) @ xyz_weights


@cache
def _white_scale(settings: ColourSettings) -> FloatArray:
    """RGB of the perfect reflector before normalisation (≈ 1 to 1e-4)."""
    return _unnormalised_weights(settings).sum(axis=1)


@cache
def _weights(settings: ColourSettings) -> FloatArray:
    # Kept by shadefit.data.memo: a run whose colour settings it has met before does not
    # import colour-science for them (0.9 s, and its plotting stack).
    return memoised(
        "fresnel.rgb_weights",
        settings,
        lambda: _unnormalised_weights(settings) / _white_scale(settings)[:, None],
        code=("fresnel", "data"),
    )


def rgb_weights(settings: ColourSettings | None = None) -> FloatArray:
    """The 3 × Nλ matrix ``W`` with ``rgb = W @ R(λ)``; each row sums to exactly 1."""
    weights = _weights(settings or ColourSettings())
    view = weights.view()
    view.flags.writeable = False
    return view


def spectrum_to_rgb(reflectance: ArrayLike, settings: ColourSettings | None = None) -> FloatArray:
    """Linear RGB of reflectance spectra sampled on ``settings.grid`` (last axis: λ)."""
    return np.asarray(reflectance, dtype=np.float64) @ rgb_weights(settings).T


def out_of_gamut(rgb: ArrayLike) -> bool:
    """Whether any RGB value lies outside [0, 1] (beyond :data:`GAMUT_TOLERANCE`)."""
    values = np.asarray(rgb)
    return bool(np.any(values < -GAMUT_TOLERANCE) or np.any(values > 1 + GAMUT_TOLERANCE))


def _kept(kind: str, inputs: Any, compute: Callable[[], T]) -> T:
    """A colorimetric result kept by :mod:`shadefit.data.memo` (a run whose colours it has
    met before does not import colour-science)."""
    return memoised(f"fresnel.{kind}", inputs, compute, code=("fresnel", "data"))


def rgb_to_lab(rgb: ArrayLike, settings: ColourSettings | None = None) -> FloatArray:
    """CIE L*a*b* of linear RGB (of the settings' space), white = the perfect reflector."""
    settings = settings or ColourSettings()
    values = np.asarray(rgb, dtype=np.float64)
    return _kept("rgb_to_lab", (values, settings), lambda: _rgb_to_lab(values, settings))


def _rgb_to_lab(rgb: FloatArray, settings: ColourSettings) -> FloatArray:
    colour = _colour()
    # Undo the white normalisation and the space matrix: back to illuminant-relative XYZ.
    _, _, white_xyz = _spectral_tables(settings)
    to_xyz = np.linalg.inv(_xyz_to_rgb_matrix(settings))
    xyz = (np.asarray(rgb, dtype=np.float64) * _white_scale(settings)) @ to_xyz.T
    return np.asarray(colour.XYZ_to_Lab(xyz, colour.XYZ_to_xy(white_xyz)), dtype=np.float64)


def rgb_to_display(rgb: ArrayLike, settings: ColourSettings | None = None) -> NDArray[np.uint8]:
    """8-bit display sRGB (IEC 61966-2-1, its transfer function, D65) of linear RGB of the
    settings' space, for figures and swatches: converted through XYZ with the same
    chromatic adaptation, then clipped to [0, 1] (out-of-gamut colours are clipped, never
    wrapped), encoded and rounded."""
    settings = settings or ColourSettings()
    values = np.asarray(rgb, dtype=np.float64)
    return _kept("rgb_to_display", (values, settings), lambda: _rgb_to_display(values, settings))


def _rgb_to_display(rgb: FloatArray, settings: ColourSettings) -> NDArray[np.uint8]:
    colour = _colour()
    _, _, white_xyz = _spectral_tables(settings)
    to_xyz = np.linalg.inv(_xyz_to_rgb_matrix(settings))
    xyz = (np.asarray(rgb, dtype=np.float64) * _white_scale(settings)) @ to_xyz.T
    linear = colour.XYZ_to_RGB(
        xyz,
        "sRGB",
        illuminant=colour.XYZ_to_xy(white_xyz),
        chromatic_adaptation_transform=CHROMATIC_ADAPTATION,
        apply_cctf_encoding=False,
    )
    encoded = colour.cctf_encoding(np.clip(linear, 0.0, 1.0), function="sRGB")
    return np.asarray(np.round(np.asarray(encoded) * 255.0), dtype=np.uint8)


def delta_e_2000(
    rgb_a: ArrayLike, rgb_b: ArrayLike, settings: ColourSettings | None = None
) -> FloatArray:
    """CIEDE2000 difference (Sharma, Wu, Dalal 2005, doi:10.1002/col.20070) of two RGB arrays."""
    return delta_e_2000_lab(rgb_to_lab(rgb_a, settings), rgb_to_lab(rgb_b, settings))


def delta_e_2000_lab(lab_a: ArrayLike, lab_b: ArrayLike) -> FloatArray:
    """CIEDE2000 difference of two CIE L*a*b* arrays (see :func:`delta_e_2000`)."""
    a, b = np.asarray(lab_a, np.float64), np.asarray(lab_b, np.float64)
    return _kept(
        "delta_e_2000",
        (a, b),
        lambda: np.asarray(_colour().delta_E(a, b, method="CIE 2000"), dtype=np.float64),
    )


def channel_wavelengths(settings: ColourSettings) -> tuple[float, float, float]:
    """Each RGB channel's wavelength (nm): the centroid of the non-negative part of its
    spectral weight under ``settings`` (illuminant × colour-matching functions projected
    to the working space's RGB, as every spectrum is), where a dielectric's one index per channel
    is read (issue 29: dispersion as three rays). sRGB, D65, CIE 1931 2°: about 600,
    539, 453 nm."""
    weights = np.clip(_unnormalised_weights(settings), 0.0, None)
    wavelengths = settings.grid.wavelengths_nm
    centroid = (weights * wavelengths).sum(axis=1) / weights.sum(axis=1)
    return float(centroid[0]), float(centroid[1]), float(centroid[2])
