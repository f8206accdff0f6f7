"""GLSL, JSON and MaterialX emission: compiles, round-trips, holds only what was asked,
and cannot be injected into."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shadefit import fits, fresnel
from shadefit.fits import comment, glsl_float, glsl_identifier
from shadefit.glrun import ShaderCompileError, validate_glsl

PROVENANCE = fits.Provenance(
    command="shadefit glsl --metals Au,Cu@Johnson",
    settings=fresnel.ColourSettings(),
    method="lsq",
    weighting="cos",
    samples=512,
    version="test",
)
MAIN = """
out vec4 sf_out;
void main() {
    vec3 sum = fresnel_au(0.5) + fresnel_cu_johnson_lazanyi(0.25) + fresnel_au_exact_rgb(0.0);
    sf_out = vec4(sum, 1.0);
}
"""


@pytest.fixture(scope="module")
def fitted() -> list[fits.FittedMetal]:
    out = []
    for spec in ("Au", "Cu@Johnson"):
        metal = fresnel.load_metal(spec)
        out.append(fits.FittedMetal(metal, tuple(fits.fit_models(metal))))
    return out


@pytest.mark.parametrize("target", list(fits.GLSL_TARGETS))
def test_compiles_for_every_target(target: str, fitted: list, glslang: None) -> None:
    text = fits.emit_glsl(fitted, PROVENANCE, target)
    validate_glsl(text, "frag", name=f"library_{target}")
    validate_glsl(text + MAIN, "frag", name=f"program_{target}")
    version = fits.GLSL_TARGETS[target]
    es = version.endswith(" es")
    assert text.startswith(version + "\n")
    assert ("precision highp float;" in text) == es
    bare = fits.emit_glsl(fitted, PROVENANCE, target, version_line=False)
    assert "#version" not in bare and "precision" not in bare
    prefix = version + ("\nprecision highp float;\nprecision highp int;" if es else "")
    validate_glsl(f"{prefix}\n{bare}{MAIN}", "frag", name=f"bare_{target}")


def test_compile_errors_show_the_log_and_numbered_lines(glslang: None) -> None:
    source = "#version 330 core\nvec3 f(float c) {\n    return vec3(c)\n}\n"
    with pytest.raises(ShaderCompileError) as caught:
        validate_glsl(source, "frag", name="broken")
    message = str(caught.value)
    assert "ERROR: 0:4" in message and ">4 | }" in message and "3 |     return vec3(c)" in message


def _constants(text: str) -> dict[str, list[str]]:
    pattern = re.compile(r"^const (i?vec3) (SF_[A-Z0-9_]+) = i?vec3\(([^)]*)\);$", re.M)
    return {m.group(2): m.group(3).split(", ") for m in pattern.finditer(text)}


def test_literals_round_trip_to_the_fitted_float32(fitted: list) -> None:
    constants = _constants(fits.emit_glsl(fitted, PROVENANCE))
    names = {
        "lazanyi": {"a": "A", "alpha": "ALPHA"},
        "lazanyi_int": {"a": "INT_A", "alpha": "INT_ALPHA"},
        "exact_rgb": {"n": "N", "k": "K"},
        "gulbrandsen": {"r": "R", "g": "G"},
        "f82": {"a": "F82_A", "f0": "F0"},
    }
    checked = 0
    for item in fitted:
        prefix = f"SF_{item.identifier.upper()}"
        for fit in item.fits:
            for parameter, suffix in names.get(fit.model, {}).items():
                literal = constants[f"{prefix}_{suffix}"]
                value = fit.params[parameter]
                if value.dtype.kind == "i":
                    assert [int(x) for x in literal] == value.tolist()
                else:
                    parsed = np.array([np.float32(x) for x in literal])
                    np.testing.assert_array_equal(parsed, value.astype(np.float32))
                checked += 1
    assert checked == 2 * 10


def test_holds_only_what_was_asked(fitted: list) -> None:
    au = fresnel.load_metal("Au")
    only = [fits.FittedMetal(au, tuple(fits.fit_models(au, ["lazanyi"])))]
    text = fits.emit_glsl(only, PROVENANCE)
    assert "sf_conductor" not in text and "SF_AU_N" not in text and "cu" not in _names(text)
    assert set(_constants(text)) == {"SF_AU_F0", "SF_AU_A", "SF_AU_ALPHA"}
    assert "vec3 fresnel_au(float cos_theta)" in text
    exact = [fits.FittedMetal(au, tuple(fits.fit_models(au, ["exact_rgb"])))]
    assert "sf_schlick" not in fits.emit_glsl(exact, PROVENANCE)


def _names(text: str) -> set[str]:
    return set(re.findall(r"fresnel_([a-z0-9_]+)\(", text))


def test_header_has_the_provenance(fitted: list) -> None:
    text = fits.emit_glsl(fitted, PROVENANCE)
    header = "\n".join(line for line in text.splitlines() if line.startswith("//"))
    for needle in (
        "shadefit test",
        "command: shadefit glsl --metals Au,Cu@Johnson",
        "Au@McPeak -> fresnel_au",
        "Cu@Johnson -> fresnel_cu_johnson",
        "doi:10.1021/ph5004237",
        "illuminant D65",
        "weighting cos",
        "lazanyi (lsq): max abs",
        "max dE2000",
    ):
        assert needle in header


def _yaml(path: Path, references: str) -> str:
    path.write_text(
        f"REFERENCES: {json.dumps(references)}\n"
        "DATA:\n  - type: tabulated nk\n    data: |\n"
        "        0.35 0.30 3.0\n        0.60 0.25 3.6\n        0.80 0.20 5.0\n",
        encoding="utf-8",
    )
    return str(path)


def test_names_from_files_cannot_inject_glsl(tmp_path: Path, glslang: None) -> None:
    evil = "x\n#define fresnel_au 0\nvoid main(){}\\\n*/ <é>"
    path = _yaml(tmp_path / "Evil*: #define X;.yml", evil)
    metal = fresnel.load_material(path)
    item = fits.FittedMetal(metal, tuple(fits.fit_models(metal, ["lazanyi"])))
    provenance = fits.Provenance(
        f"shadefit glsl --metals '{path}'\n#define Y",
        fresnel.ColourSettings(),
        "lsq",
        "cos",
        512,
        "test\n#line 1",
    )
    text = fits.emit_glsl([item], provenance)
    assert item.identifier == "evil_define_x"
    guards = {
        f"#{d} {m.glsl_function.upper()}"
        for d in ("ifndef", "define")
        for m in fits.MODELS.values()
    }
    for line in text.splitlines()[1:]:
        # The only directives: the library's own guards (#ifndef / #define SF_*, #endif).
        assert not line.startswith("#") or line in guards or line == "#endif", line
        if line.startswith("//"):
            assert "\\" not in line and all(" " <= ch <= "~" for ch in line)
    code = "\n".join(
        line for line in text.splitlines() if not line.startswith("//") and line not in guards
    )
    assert "#define" not in code.replace("#version 330 core", "")
    validate_glsl(text, "frag", name="evil")


def test_identifier_rules() -> None:
    assert glsl_identifier("Au") == "au"
    assert glsl_identifier("Cu@Johnson") == "cu_johnson"
    assert glsl_identifier("__gl_x__") == "m_gl_x"
    assert glsl_identifier("9lives") == "m_9lives"
    assert glsl_identifier("") == "m"
    assert glsl_identifier("float") == "m_float"
    assert glsl_identifier("a__b") == "a_b"
    assert re.fullmatch(r"[a-z0-9_]+", glsl_identifier("Å∂ƒ©˙∆˚¬…æ")) is not None
    assert comment("a\\\nb é") == "a<U+005C> b <U+00E9>"


def test_identifier_collision_is_refused() -> None:
    a = fresnel.load_metal("Au")
    b = fresnel.load_metal("Au@McPeak")  # the default dataset: also "au"
    fit = tuple(fits.fit_models(a, ["schlick"]))
    with pytest.raises(ValueError, match="both become the GLSL name 'au'"):
        fits.emit_glsl([fits.FittedMetal(a, fit), fits.FittedMetal(b, fit)], PROVENANCE)


def test_spectral_fits_are_not_glsl() -> None:
    metal = fresnel.load_metal("Ag")
    spectral = tuple(fits.fit_models(metal, ["schlick"], kind="spectral"))
    with pytest.raises(ValueError, match="fitted per wavelength"):
        fits.emit_glsl([fits.FittedMetal(metal, spectral)], PROVENANCE)
    data = json.loads(fits.emit_json([fits.FittedMetal(metal, spectral)], PROVENANCE))
    assert len(data["metals"][0]["models"]["schlick"]["params"]["f0"]) == 81


@settings(max_examples=400, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_float_literals_round_trip(bits: int) -> None:
    value = np.array([bits], dtype=np.uint32).view(np.float32)[0]
    if not np.isfinite(value):
        with pytest.raises(ValueError, match="not finite"):
            glsl_float(value)
        return
    text = glsl_float(value)
    assert re.fullmatch(r"-?\d+(\.\d*)?(e[-+]\d+)?", text)
    assert np.float32(text) == value and np.float32(float(text)) == value


def test_json_is_deterministic_and_complete(fitted: list) -> None:
    first = fits.emit_json(fitted, PROVENANCE)
    assert first == fits.emit_json(fitted, PROVENANCE)
    data = json.loads(first)
    assert data["schema"] == "shadefit.fresnel-fits/1" and data["command"] == PROVENANCE.command
    au = data["metals"][0]
    assert au["identifier"] == "au" and au["glsl_function"] == "fresnel_au"
    lazanyi = au["models"]["lazanyi"]
    assert set(lazanyi["errors"]) >= {"max_abs", "rms", "hemispherical", "delta_e_2000_max"}
    assert lazanyi["weighting"] == "cos" and "cost" not in lazanyi  # costs are measured
    assert lazanyi["solver"].startswith("optimistix LevenbergMarquardt")


def test_materialx_openpbr(fitted: list) -> None:
    root = ET.fromstring(fits.emit_materialx(fitted, PROVENANCE))
    assert root.tag == "materialx" and "shadefit glsl --metals" in root.get("doc", "")
    shaders = root.findall("open_pbr_surface")
    assert [s.get("name") for s in shaders] == ["SR_au", "SR_cu_johnson"]
    inputs = {i.get("name"): i.get("value") for i in shaders[0].findall("input")}
    base = [float(v) for v in inputs["base_color"].split(", ")]
    tint = [float(v) for v in inputs["specular_color"].split(", ")]
    assert all(0 <= v <= 1 for v in base + tint) and base[0] == 1.0  # gold's red F0 > 1
    assert "clipped to [0, 1]: base_color" in shaders[0].get("doc", "")
    f82 = next(f for f in fitted[1].fits if f.model == "f82")
    cu_inputs = {i.get("name"): i.get("value") for i in shaders[1].findall("input")}
    tint_cu = np.array([float(v) for v in cu_inputs["specular_color"].split(", ")])
    np.testing.assert_allclose(tint_cu, np.clip(f82.derived["tint"], 0, 1), rtol=1e-6)


def test_two_emitted_files_combine_in_one_shader(fitted: list, glslang: None) -> None:
    """The reliability issue, 13: both files define sf_schlick; the guards keep one."""
    gold, copper = fitted
    first = fits.emit_glsl([gold], PROVENANCE, "330")
    second = fits.emit_glsl([copper], PROVENANCE, "330", version_line=False)
    main = (
        "out vec4 sf_out;\nvoid main() { sf_out = vec4(fresnel_au(0.5) + "
        "fresnel_cu_johnson(0.5), 1.0); }\n"
    )
    assert first.count("vec3 sf_schlick(") == second.count("vec3 sf_schlick(") == 1
    validate_glsl(first + second + main, "frag", name="combined")


def test_the_header_says_where_a_channel_leaves_0_1(fitted: list) -> None:
    """The reliability issue, 15: gold's red F0 is 1.0527 in linear sRGB."""
    gold, copper = fitted
    text = fits.emit_glsl([gold, copper], PROVENANCE, "330")
    f0 = gold.fits[0].params["f0"][0]
    assert f0 > 1
    assert f"note: lazanyi returns up to {f0:.5g} in red: outside [0, 1]" in text
    silver = fresnel.load_metal("Ag")
    plain = fits.FittedMetal(silver, tuple(fits.fit_models(silver, ["schlick"])))
    assert "outside [0, 1]" not in fits.emit_glsl([plain], PROVENANCE, "330")


@pytest.mark.parametrize(
    ("space", "name"),
    [("srgb", "lin_rec709"), ("acescg", "acescg"), ("display-p3", "lin_displayp3")],
)
def test_materialx_names_its_colour_space(space: str, name: str) -> None:
    """The reliability issue, 14: ACEScg numbers were unlabelled, read as Rec.709."""
    import xml.etree.ElementTree as ET

    settings = fresnel.ColourSettings(space=space)
    metal = fresnel.load_metal("Cu")
    item = fits.FittedMetal(metal, tuple(fits.fit_models(metal, ["f82"], settings=settings)))
    provenance = fits.Provenance("t", settings, "lsq", "cos", 512, "0")
    root = ET.fromstring(fits.emit_materialx([item], provenance).split("\n", 1)[1])
    assert root.get("colorspace") == name
