"""The OpenPBR export: the tint recomputed from the F0 actually exported, checked by an
evaluation of the exported document written out here from the OpenPBR formula; the
two out-of-gamut policies; the CIE 2015 observers; and the table of docs/openpbr.md
regenerated and compared."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from shadefit import fits, fresnel
from shadefit.fresnel import ColourSettings, float64, rgb_reflectance

PROVENANCE = fits.Provenance("test", ColourSettings(), "lsq", "cos", 512, "0")
DOCS = Path(__file__).parents[2] / "docs" / "openpbr.md"
#: float32 literals in the document against float64.
LITERAL = 1e-6


def _item(metal: str) -> fits.FittedMetal:
    loaded = fresnel.load_material(metal)
    return fits.FittedMetal(loaded, tuple(fits.fit_models(loaded, ["schlick"])))


def _exported(metal: str, policy: str) -> dict:
    item = _item(metal)
    provenance = fits.Provenance("test", ColourSettings(), "lsq", "cos", 512, "0")
    text = fits.emit_materialx([item], provenance, policy)
    shader = ET.fromstring(text.split("\n", 1)[1]).find("open_pbr_surface")
    assert shader is not None
    inputs = {i.get("name"): i.get("value") for i in shader.findall("input")}
    return {
        "base": np.array([float(v) for v in inputs["base_color"].split(", ")]),
        "tint": np.array([float(v) for v in inputs["specular_color"].split(", ")]),
        "doc": shader.get("doc", ""),
    }


def _openpbr(base: np.ndarray, tint: np.ndarray, mu: float) -> np.ndarray:
    """OpenPBR 1.1 "Metal", F82-tint, written out: F = Schlick(μ) − μ(1 − μ)^6 · b, with
    b = Schlick(1/7)·(1 − tint) / ((1/7)(6/7)^6)."""
    schlick = base + (1 - base) * (1 - mu) ** 5
    schlick_bar = base + (1 - base) * (6 / 7) ** 5
    b = schlick_bar * (1 - tint) / ((1 / 7) * (6 / 7) ** 6)
    return schlick - mu * (1 - mu) ** 6 * b


def _exact(metal: str, mu: float, settings: ColourSettings | None = None) -> np.ndarray:
    settings = settings or ColourSettings()
    with float64():
        return np.asarray(
            rgb_reflectance(fresnel.load_material(metal).constants, np.array([mu]), settings)
        )[0]


def test_the_tint_is_recomputed_from_the_clipped_f0() -> None:
    """Gold's red F0 leaves [0, 1]: the exported pair meets the exact red at 82°, where a
    tint from the unclipped F0 undershot it by 0.025 or more."""
    out = _exported("Au", "clip")
    f0, f82 = _exact("Au", 1.0), _exact("Au", 1 / 7)
    assert f0[0] > 1 and out["base"][0] == 1.0
    assert abs(_openpbr(out["base"], out["tint"], 1 / 7)[0] - f82[0]) < LITERAL
    unclipped_tint = f82[0] / (f0[0] + (1 - f0[0]) * (6 / 7) ** 5)
    assert _openpbr(out["base"], np.array([unclipped_tint] * 3), 1 / 7)[0] < f82[0] - 0.025
    assert "clip (unnormalised; clipped to [0, 1]: base_color" in out["doc"]


@pytest.mark.parametrize("metal", ["Ag", "Cu@Johnson", "Al"])
def test_an_unclipped_pair_is_exact_at_0_and_82_degrees(metal: str) -> None:
    out = _exported(metal, "clip")
    for mu in (1.0, 1 / 7):
        np.testing.assert_allclose(
            _openpbr(out["base"], out["tint"], mu), _exact(metal, mu), atol=LITERAL
        )
    assert "nothing clipped" in out["doc"]


def test_normalise_keeps_the_hue() -> None:
    out = _exported("Au", "normalise")
    f0, f82 = _exact("Au", 1.0), _exact("Au", 1 / 7)
    np.testing.assert_allclose(out["base"], f0 / f0.max(), atol=LITERAL)
    np.testing.assert_allclose(
        _openpbr(out["base"], out["tint"], 1 / 7), f82 / f0.max(), atol=LITERAL
    )
    assert f"F0 and F82 divided by {f0.max():.4g}" in out["doc"]
    # a metal inside the gamut is left as it is
    np.testing.assert_array_equal(
        _exported("Ag", "normalise")["base"], _exported("Ag", "clip")["base"]
    )


def test_the_json_reports_the_policy_and_the_errors() -> None:
    item = _item("Au")
    block = json.loads(fits.emit_json([item], PROVENANCE, "normalise"))["metals"][0]["openpbr"]
    assert block["out_of_gamut"] == "normalise" and block["normalised_by"] > 1
    f0 = _exact("Au", 1.0)
    assert block["error"]["at_0_deg"] == pytest.approx(f0.max() - 1, abs=1e-6)
    assert block["error"]["max"] >= block["error"]["at_82_deg"]
    with pytest.raises(ValueError, match="unknown out-of-gamut policy"):
        fits.openpbr_pair(f0, f0, "wrap")


def test_the_cie_2015_observers_are_accepted() -> None:
    for observer in ("cie2015-2", "cie2015-10"):
        settings = ColourSettings(observer=observer)
        silver = _exact("Ag", 1.0, settings)
        assert np.all(np.abs(silver - _exact("Ag", 1.0)) < 0.01)  # a flat spectrum
    with pytest.raises(ValueError, match="outside the observer's tabulation"):
        fresnel.rgb_weights(
            ColourSettings(observer="cie2015-2", grid=fresnel.WavelengthGrid(370, 780, 5))
        )


def test_the_documented_table_is_what_shadefit_computes() -> None:
    rows = re.findall(
        r"^\| (\w+@[\w-]+) \| (cie[\w-]+) \| (clip|normalise) \| ([\d. ]+) \| ([\d. ]+) \| "
        r"([^|]+) \| ([\d.]+) / ([\d.]+) / ([\d.]+) \|$",
        DOCS.read_text(encoding="utf-8"),
        re.M,
    )
    assert len(rows) == 20
    assert {r[0] for r in rows} == {
        "Au@Babar",
        "Ag@Babar",
        "Cu@Johnson",
        "Al@Cheng",
        "Fe@Johnson",
        "Cr@Sytchkova",
        "Ni@Johnson",
        "Ti@Palm",
        "Pt@Werner-DFT",
    }
    for metal, observer, policy, base, tint, clipped, e0, e82, emax in rows:
        pair = fits.openpbr_metal(
            fresnel.load_material(metal), ColourSettings(observer=observer), policy
        )
        assert base == " ".join(f"{v:.3f}" for v in pair.base_color), metal
        assert tint == " ".join(f"{v:.3f}" for v in pair.specular_color), metal
        assert clipped.strip() == (", ".join(pair.clipped) or "–"), metal
        assert (e0, e82, emax) == tuple(
            f"{v:.4f}" for v in (pair.error_0, pair.error_82, pair.max_error)
        ), metal
