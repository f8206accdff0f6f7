"""A scene's ``glsl`` key as a list of shader targets: the run writes the Fresnel
functions in HLSL, Metal and WGSL beside the GLSL file, checks each against it on the
GPU (gate rows ``target_<language>``) and says so in results.json; bad lists are
refused with file, line and field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shadefit import glrun
from shadefit.cli import main
from shadefit.fresnel import DataError
from shadefit.reports import _scene as scene_module
from shadefit.reports import load_scene
from tests.reports.rooms import CHECKER_ROOM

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


def test_an_effect_without_twins_keeps_to_glsl(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every modelled effect is written in every target; one that is not yet (here, as if
    clustering had no twins) is refused a non-GLSL target by name, at load."""
    monkeypatch.setattr(scene_module, "TARGET_EFFECTS", ("fresnel", "reflect", "vpl"))
    with pytest.raises(DataError, match=r"hlsl, msl, wgsl: only the fresnel and reflect and vpl"):
        load_scene()


def test_the_shipped_scene_checks_every_effect_in_every_target() -> None:
    scene = load_scene()
    assert scene.glsl == "330" and scene.targets == ("hlsl", "msl", "wgsl")
    for setup in scene.setups:
        if setup.effect != "geometry":
            assert setup.targets == scene.targets, setup.effect  # type: ignore[attr-defined]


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
    assert "not checked" in targets["msl"]["checked"]
    adapter = glrun.webgpu_adapter()
    wgsl_rows = [r for r in rows if r["check"] == "target_wgsl"]
    if isinstance(adapter, glrun.WebGPUAdapter):  # a WebGPU implementation ran the WGSL
        assert "compute shader by wgpu" in targets["wgsl"]["checked"]
        assert targets["wgsl"]["ran_on"] == [adapter.describe()]
        assert {r["ran_on"] for r in wgsl_rows} == {adapter.describe()}
    else:
        assert "naga" in targets["wgsl"]["checked"]
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "Fresnel in other shading languages" in page and "fresnel.metal" in page


TEXTURE_SCENE = (
    """name = "texture-targets"
glsl = ["glsl330", "hlsl", "msl", "wgsl"]
effects = ["fresnel", "reflect", "clustering"]
[fresnel]
models = ["schlick", "f82"]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.gold]
metal = "Au"
[materials.copper]
metal = "Cu"
[reflect]
budget = { p99_angle = 20.0, radiance_rmse = 0.5 }  # what is checked here: the targets
methods = ["classical", "secant:1", "robust:8x2"]
[reflect.reflectors.mirror]
point = "m"
[clustering]
budget = { irradiance_error = 0.1, glossy_rmse = 0.1 }
sides = [2, 4]
[clustering.receivers.ball]
point = "p"
lobe = "ggx:0.3"
[clustering.receivers.plaster]
point = "p"
"""
    + CHECKER_ROOM
    + """[surfaces.gold]
kind = "metal"
material = "gold"
[surfaces.copper]
kind = "metal"
material = "copper"
[surfaces.white]
kind = "diffuse"
albedo = [0.8, 0.8, 0.8]
[[shapes]]
name = "mirror"
kind = "sphere"
radius = 0.25
surface = "gold"
transform = { translate = [0.0, 1.2, 0.0] }
[[shapes]]
name = "ball"
kind = "sphere"
radius = 0.25
surface = "copper"
transform = { translate = [-0.6, 1.2, 0.0] }
[[shapes]]
name = "plaster"
kind = "sphere"
radius = 0.25
surface = "white"
transform = { translate = [0.6, 1.2, 0.0] }
[camera]
position = [0.0, 1.4, 1.8]
look_at = [0.0, 1.2, 0.0]
fov = 50.0
resolution = [48, 32]
[points.m]
position = [0.0, 1.2, 0.0]
cube_size = 32
[points.p]
position = [0.0, 1.5, 0.3]
cube_size = 32
"""
)


@pytest.mark.gl
def test_a_run_checks_the_texture_effects_in_every_target(tmp_path: Path) -> None:
    """Theses II and III in HLSL, Metal and WGSL: the files hold each reflector's and
    receiver's functions with the cube map as a texture and its sampler, and every
    function passes its target rows (lookups by direction and code)."""
    out = tmp_path / "out"
    command = ["run", str(_write(tmp_path, TEXTURE_SCENE)), "--out", str(out), "--quiet"]
    assert main([*command, "--no-studies"]) == 0  # the targets check the choices
    for name, needles in (
        (
            "fresnel.hlsl",
            [
                "float3 reflect_mirror(TextureCube<float4> environment, "
                "SamplerState environment_sampler, float3 position",
                "float3 clustering_ball(Texture2D<float4> clusters, float3 position",
                "float4 sf_cluster_reduce(Texture2D<float4> radiance",
            ],
        ),
        (
            "fresnel.metal",
            [
                "float3 reflect_mirror(texturecube<float> environment, "
                "sampler environment_sampler, float3 position",
                "thread bool& ok",
                "float3 clustering_plaster(texture2d<float> clusters",
            ],
        ),
        (
            "fresnel.wgsl",
            [
                "fn reflect_mirror(environment: texture_cube<f32>, "
                "environment_sampler: sampler, position: vec3<f32>",
                "ok: ptr<function, bool>",
                "fn clustering_ball_lobe(clusters: texture_2d<f32>",
                "for (var k: i32 = 0; k < 6 * SF_BALL_SIDE * SF_BALL_SIDE; k++) {",
            ],
        ),
    ):
        text = (out / name).read_text(encoding="utf-8")
        for needle in needles:
            assert needle in text, (name, needle)
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    for effect, functions in (
        ("reflect", {"reflect_mirror_lookup", "reflect_mirror_radiance", "reflect_mirror"}),
        (
            "clustering",
            {"sf_cluster_reduce", "clustering_ball_lobe", "clustering_ball"}
            | {"clustering_plaster_lobe", "clustering_plaster"},
        ),
    ):
        rows = [
            r for r in results["gate"] if r["effect"] == effect and r["check"].startswith("target_")
        ]
        assert {r["check"] for r in rows} == {"target_hlsl", "target_msl", "target_wgsl"}
        assert {r["function"] for r in rows} == functions, effect
        assert all(r["passed"] for r in rows), [r for r in rows if not r["passed"]]
        targets = results["effects"][effect]["targets"]
        assert set(targets) == {"hlsl", "msl", "wgsl"} and all(
            t["passed"] for t in targets.values()
        )
        # the cross-compiled languages run on the same device as the GLSL: bit for bit
        # or within an ulp; Metal on the CPU within the CPU tolerance
        assert targets["hlsl"]["worst_glsl_difference"] <= 1e-6
        assert targets["wgsl"]["worst_glsl_difference"] <= 1e-6
    assert results["effects"]["reflect"]["targets"]["msl"]["worst_share"] <= 1e-3
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "The same lookup, radiance and colour functions in the scene" in page
    assert "The same reduction and shading functions in the scene" in page


def test_a_missing_tool_stops_the_run_before_any_work(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    no_webgpu: str,
) -> None:
    import shutil

    which = shutil.which
    monkeypatch.setattr(shutil, "which", lambda name: None if name == "naga" else which(name))
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, SCENE)), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert "scene.toml: `glsl` lists wgsl, whose checks need it: naga not found" in error
    assert not out.exists()
