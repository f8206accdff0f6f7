"""Thesis I's fits of a glass (issue 29): a glass material is fitted to the reflectance
of light arriving from air, checked against the dielectric Fresnel of its own module
(Fresnel's angle forms, checked against mpmath in tests/fresnel/test_dielectric.py) —
not the complex-IOR formula the fits evaluate — projected with the colour weights."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fits, fresnel
from shadefit.fits import target

#: The complex-IOR formula at k = 0 against the dielectric's angle forms (float64).
FORMULA_AGREEMENT = 1e-12
#: Schlick's fitted F0 is the exact normal-incidence value rounded to float32.
FLOAT32_RELATIVE = 1e-7


def _dielectric_rgb(glass: str, cos: np.ndarray, settings: fresnel.ColourSettings) -> np.ndarray:
    wavelengths = settings.grid.wavelengths_nm
    n = fresnel.load_glass(glass).index(wavelengths)
    with fresnel.float64():
        spectral = np.asarray(fresnel.dielectric_fresnel(cos[:, None], n[None, :]).reflectance)
    return spectral @ fresnel.rgb_weights(settings).T


@pytest.mark.parametrize("key", list(fresnel.glass_registry()))
def test_a_glass_target_is_its_dielectric_reflectance(key: str) -> None:
    settings = fresnel.ColourSettings()
    material = fresnel.glass_material(key)
    assert material.dielectric and material.is_default
    t = target(material, "rgb", settings)
    expected = _dielectric_rgb(key, t.eval_all, settings)
    assert np.max(np.abs(t.eval_values - expected)) < FORMULA_AGREEMENT
    assert np.all(np.diff(t.values, axis=0) <= FORMULA_AGREEMENT)  # falls towards normal


def test_schlick_of_a_glass_is_f0_from_n_and_the_correction_helps() -> None:
    settings = fresnel.ColourSettings()
    material = fresnel.glass_material("SF11")
    by_model = {f.model: f for f in fits.fit_models(material, ["schlick", "lazanyi"])}
    n = fresnel.load_glass("SF11").index(settings.grid.wavelengths_nm)
    f0 = ((n - 1) / (n + 1)) ** 2 @ fresnel.rgb_weights(settings).T
    np.testing.assert_allclose(by_model["schlick"].params["f0"], f0, rtol=FLOAT32_RELATIVE)
    # Schlick overestimates a dense flint near grazing (+0.033 at 84°) and underestimates
    # it at 63° (-0.026): the correction, a·c·(1 − c)^α with a > 0, takes off the first
    # bump only (measured 0.035 → 0.026).
    assert by_model["lazanyi"].errors.worst < 0.8 * by_model["schlick"].errors.worst


def test_glass_labels_and_refusals(tmp_path) -> None:
    assert fresnel.glass_label("sapphire") == ("Al2O3", "Malitson-o")
    assert fresnel.glass_label("dir/my_glass.yml") == ("my_glass", "file")
    with pytest.raises(fresnel.UnknownNameError, match=r"unknown glass 'BK8'.*BK7"):
        fresnel.glass_label("BK8")
    absorbing = tmp_path / "smoky.csv"
    absorbing.write_text("wavelength_nm,n,k\n350,1.5,0.01\n800,1.5,0.01\n", encoding="utf-8")
    with pytest.raises(fresnel.DataError, match=r"smoky.csv.*absorbs"):
        fresnel.glass_material(str(absorbing))
