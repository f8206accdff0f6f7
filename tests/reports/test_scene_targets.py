"""A scene's ``glsl`` key as a list of shader targets: the run writes the Fresnel
functions in HLSL, Metal and WGSL beside the GLSL file, checks each against it on the
GPU (gate rows ``target_<language>``) and says so in results.json; bad lists are
refused with file, line and field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fresnel import DataError
from reports import load_scene
from shadefit.cli import main

SCENE = """name = "targets"
glsl = ["glsl330", "hlsl", "msl", "wgsl"]
[fresnel]
models = ["schlick", "f82"]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.gold]
metal = "Au"
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('"glsl330", ', "", r"line 2: `glsl`: list exactly one GLSL target"),
        ('"glsl330"', '"glsl330", "450"', r"`glsl`: list exactly one GLSL target"),
        ('"wgsl"', '"cuda"', r"`glsl.3`: unknown shader target 'cuda'"),
        ('"wgsl"', '"hlsl"', r"`glsl.3`: shader target 'hlsl' is listed twice"),
    ],
)
def test_bad_target_lists_are_named(tmp_path: Path, old: str, new: str, message: str) -> None:
    with pytest.raises(DataError, match=message):
        load_scene(_write(tmp_path, SCENE.replace(old, new, 1)))


def test_other_effects_keep_to_glsl_for_now(tmp_path: Path) -> None:
    shipped = Path(__file__).parents[2] / "data" / "scene.toml"
    text = shipped.read_text(encoding="utf-8").replace('glsl = "330"', 'glsl = ["330", "hlsl"]')
    with pytest.raises(DataError, match=r"hlsl: only the fresnel and vpl effects' functions"):
        load_scene(_write(tmp_path, text))


def test_the_old_spelling_still_reads(tmp_path: Path) -> None:
    scene = load_scene(
        _write(tmp_path, SCENE.replace('["glsl330", "hlsl", "msl", "wgsl"]', '"450"'))
    )
    assert scene.glsl == "450" and scene.targets == ()
    scene = load_scene(_write(tmp_path, SCENE))
    assert scene.glsl == "330" and scene.targets == ("hlsl", "msl", "wgsl")


@pytest.mark.gl
def test_a_run_writes_and_checks_every_target(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, SCENE)), "--out", str(out), "--quiet"]) == 0
    for name, needle in (
        ("fresnel.hlsl", "float3 fresnel_au(float cos_theta) {"),
        ("fresnel.metal", "#include <metal_stdlib>"),
        ("fresnel.wgsl", "fn fresnel_au(cos_theta: f32) -> vec3<f32> {"),
        ("fresnel.glsl", "vec3 fresnel_au(float cos_theta) {"),
    ):
        assert needle in (out / name).read_text(encoding="utf-8")
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    rows = [r for r in results["gate"] if r["check"].startswith("target_")]
    assert {r["check"] for r in rows} == {"target_hlsl", "target_msl", "target_wgsl"}
    assert all(r["passed"] for r in rows)
    targets = results["effects"]["fresnel"]["targets"]
    assert set(targets) == {"hlsl", "msl", "wgsl"}
    assert all(t["worst_glsl_difference"] <= 1e-6 for t in targets.values())
    assert "naga" in targets["wgsl"]["checked"] and "not checked" in targets["msl"]["checked"]
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "Fresnel in other shading languages" in page and "fresnel.metal" in page
