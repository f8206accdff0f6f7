"""Spectra to RGB, against published matrices and colour-science's own integration."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fresnel
from shadefit.fresnel import ColourSettings, UnknownNameError

#: IEC 61966-2-1:1999 XYZ → linear sRGB matrix (4 decimals as published).
SRGB_MATRIX = np.array(
    [[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]]
)
#: Difference allowed between the published 4-decimal matrix and ours, which adapts the
#: 5 nm spectral D65 white (x, y differ from the tabulated in the 4th decimal) with CAT02.
PUBLISHED_MATRIX_TOLERANCE = 2e-3


def test_srgb_matrix_matches_iec_61966() -> None:
    from shadefit.fresnel._colorimetry import _xyz_to_rgb_matrix

    np.testing.assert_allclose(
        _xyz_to_rgb_matrix(ColourSettings()), SRGB_MATRIX, atol=PUBLISHED_MATRIX_TOLERANCE
    )


@pytest.mark.parametrize("space", sorted(fresnel.COLOUR_SPACES))
def test_perfect_reflector_is_white_and_grey_is_grey(space: str) -> None:
    settings = ColourSettings(space=space)
    flat = np.ones(settings.grid.wavelengths_nm.shape)
    np.testing.assert_allclose(fresnel.spectrum_to_rgb(flat, settings), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(fresnel.spectrum_to_rgb(0.25 * flat, settings), 0.25, atol=1e-14)


def test_matches_colour_science_integration() -> None:
    """Our weights against colour-science's sd_to_XYZ integration of gold's F0 spectrum."""
    import colour

    settings = ColourSettings()
    sampled = fresnel.load_metal("Au").constants.resample(settings.grid)
    spectrum = fresnel.spectral_reflectance(sampled, 1.0)
    sd = colour.SpectralDistribution(dict(zip(sampled.wavelength_nm, spectrum, strict=True)))
    cmfs = (
        colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
        .copy()
        .align(colour.SpectralShape(380, 780, 5))
    )
    illuminant = colour.SDS_ILLUMINANTS["D65"].copy().align(colour.SpectralShape(380, 780, 5))
    xyz = colour.sd_to_XYZ(sd, cmfs, illuminant, method="Integration") / 100
    white = (
        colour.sd_to_XYZ(
            colour.sd_ones(colour.SpectralShape(380, 780, 5)),
            cmfs,
            illuminant,
            method="Integration",
        )
        / 100
    )
    expected = colour.XYZ_to_RGB(
        xyz, "sRGB", illuminant=colour.XYZ_to_xy(white)
    ) / colour.XYZ_to_RGB(white, "sRGB", illuminant=colour.XYZ_to_xy(white))
    np.testing.assert_allclose(fresnel.rgb_reflectance(sampled, 1.0, settings), expected, atol=1e-9)


def test_gold_is_out_of_gamut_in_srgb_and_not_clipped() -> None:
    rgb = fresnel.rgb_reflectance(fresnel.load_metal("Au").constants, 1.0)
    assert rgb[0] > 1.0 and fresnel.out_of_gamut(rgb)
    silver = fresnel.rgb_reflectance(fresnel.load_metal("Ag").constants, 1.0)
    assert not fresnel.out_of_gamut(silver)


def test_rgb_curve_shape_dtype_and_grazing_limit() -> None:
    cos = np.linspace(0, 1, 1000)
    rgb = fresnel.rgb_reflectance(fresnel.load_metal("Cu").constants, cos)
    assert rgb.shape == (1000, 3) and rgb.dtype == np.float64
    np.testing.assert_allclose(
        rgb[0], 1.0, atol=1e-12
    )  # every wavelength reflects fully at grazing


def test_three_wavelength_shortcut_differs_from_spectral_truth() -> None:
    constants = fresnel.load_metal("Au").constants
    cos = np.linspace(0, 1, 64)
    shortcut = fresnel.three_wavelength_reflectance(constants, cos)
    truth = fresnel.rgb_reflectance(constants, cos)
    error = np.abs(shortcut - truth).max()
    assert 1e-3 < error < 0.2, error  # visibly wrong for gold, but the same colour family


def test_lab_of_white_and_delta_e() -> None:
    lab = fresnel.rgb_to_lab(np.array([1.0, 1.0, 1.0]))
    np.testing.assert_allclose(lab, [100.0, 0.0, 0.0], atol=1e-6)
    assert float(fresnel.delta_e_2000(np.array([0.5, 0.5, 0.5]), np.array([0.5, 0.5, 0.5]))) == 0.0
    assert float(fresnel.delta_e_2000(np.array([0.9, 0.6, 0.3]), np.array([0.9, 0.62, 0.3]))) > 0.5


def test_unknown_names_are_rejected_with_choices() -> None:
    with pytest.raises(
        UnknownNameError, match=r"colour space 'rec2020'.*valid: acescg, display-p3, srgb"
    ):
        ColourSettings(space="rec2020")
    with pytest.raises(UnknownNameError, match=r"illuminant 'D66'.*did you mean"):
        fresnel.rgb_weights(ColourSettings(illuminant="D66"))


def test_grid_outside_the_observer_is_an_error() -> None:
    with pytest.raises(ValueError, match=r"outside the observer's tabulation"):
        fresnel.rgb_weights(ColourSettings(grid=fresnel.WavelengthGrid(300, 780, 5)))


def _srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1:1999 transfer function, written out (not colour-science's)."""
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


@pytest.mark.parametrize("space", sorted(fresnel.COLOUR_SPACES))
def test_display_srgb_of_greys_clips_and_encodes(space: str) -> None:
    settings = ColourSettings(space=space)
    greys = np.linspace(0.0, 1.0, 11)[:, None].repeat(3, axis=1)
    shown = fresnel.rgb_to_display(greys, settings)
    assert shown.dtype == np.uint8
    # A grey of any working space is the same grey on an sRGB display (shared white).
    np.testing.assert_array_equal(shown, np.round(255 * _srgb_encode(greys)).astype(np.uint8))
    # Out of gamut: clipped per channel, never wrapped around.
    extremes = fresnel.rgb_to_display(np.array([[2.0, 2.0, 2.0], [-1.0, -1.0, -1.0]]), settings)
    np.testing.assert_array_equal(extremes, [[255, 255, 255], [0, 0, 0]])


def test_display_srgb_of_srgb_is_the_transfer_function() -> None:
    rgb = np.array([[0.5, 0.2, 0.0031308], [1.2, -0.1, 0.3]])
    expected = np.round(255 * _srgb_encode(np.clip(rgb, 0, 1))).astype(np.uint8)
    shown = fresnel.rgb_to_display(rgb, ColourSettings())
    # The space's own matrix round trip leaves at most one code value of difference.
    assert np.max(np.abs(shown.astype(int) - expected)) <= 1
