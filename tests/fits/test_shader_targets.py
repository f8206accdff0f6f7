"""Shader targets beyond GLSL: HLSL, Metal and WGSL emitted natively, every function
checked by numbers against the GLSL on the GPU (HLSL through glslang's HLSL front end
and spirv-cross, WGSL on wgpu, a WebGPU implementation, or through naga without one,
Metal compiled as C++ against a float32 stand-in of its library and run on the CPU) and
against the float64 model; static costs of HLSL and GLSL compared; names from user files
sanitised in every language."""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from shadefit import fits, fresnel, glrun
from shadefit.data import options
from shadefit.fresnel import ColourSettings

from ..conftest import require_target, require_tool

MODELS = ["lazanyi", "lazanyi_int", "f82", "schlick", "exact_rgb", "gulbrandsen"]


def _tools(target: str) -> None:
    """Skip (with the reason) where a target's tools are missing; CI requires glslang,
    spirv-cross and g++ (SHADEFIT_REQUIRE_GL=1), and naga where SHADEFIT_REQUIRE_NAGA=1."""
    require_target(fits.target_language(target)[0].name)


@pytest.fixture(scope="module")
def fitted() -> tuple[list[fits.FittedMetal], fits.Provenance]:
    settings = ColourSettings()
    metals = []
    for spec in ("Au", "Cu", "Al@Cheng"):
        metal = fresnel.load_metal(spec)
        fitted = fits.fit_models(metal, MODELS, "lsq", "rgb", settings, "cos", 512)
        metals.append(fits.FittedMetal(metal, tuple(fitted)))
    provenance = fits.Provenance(
        command="test", settings=settings, method="lsq", weighting="cos", samples=512, version="t"
    )
    return metals, provenance


@pytest.mark.gl
@pytest.mark.parametrize("target", ["hlsl", "msl", "wgsl", "glsl450", "glsl300es"])
def test_every_target_computes_the_glsls_numbers(fitted: tuple, target: str) -> None:
    _tools(target)
    metals, provenance = fitted
    agreements = fits.check_targets(metals, provenance, [target])
    assert len(agreements) == len(metals) * len(MODELS)
    for a in agreements:
        assert a.glsl_difference <= fits.TARGET_TOLERANCE, (a.function, a.glsl_difference)
        # float32 against float64 with the same parameters (the GLSL's own 2.3e-7)
        assert a.reference_difference <= 1e-6, (a.function, a.reference_difference)


def test_the_emitted_files_read_as_their_language(fitted: tuple) -> None:
    metals, provenance = fitted
    hlsl = fits.emit_glsl(metals, provenance, "hlsl")
    assert "static const float3 SF_AU_F0 = float3(" in hlsl
    assert "static const int3 SF_AU_INT_ALPHA = int3(" in hlsl
    assert "float3 fresnel_au(float cos_theta) {" in hlsl and "#ifndef SF_SCHLICK" in hlsl
    msl = fits.emit_glsl(metals, provenance, "msl")
    assert "#include <metal_stdlib>\nusing namespace metal;" in msl
    assert "constant float3 SF_CU_F0 = float3(" in msl
    wgsl = fits.emit_glsl(metals, provenance, "wgsl")
    assert "const SF_AU_F0: vec3<f32> = vec3<f32>(" in wgsl
    assert "fn fresnel_au(cos_theta: f32) -> vec3<f32> {" in wgsl
    assert "#" not in wgsl.replace("// ", "")  # no preprocessor in WGSL
    # The same shortest exact float32 literals in every language.
    glsl = fits.emit_glsl(metals, provenance, "330")
    literal = glsl.split("const vec3 SF_AU_F0 = vec3(")[1].split(")")[0]
    for text in (hlsl, msl, wgsl):
        assert literal in text
    # The old GLSL spelling and the new name give the same file.
    assert fits.emit_glsl(metals, provenance, "glsl330") == glsl
    bare = fits.emit_glsl(metals, provenance, "msl", version_line=False)
    assert "#include" not in bare


def test_names_from_user_files_cannot_inject_code_in_any_language(tmp_path: Path) -> None:
    """A dataset's file name and references reach only identifiers from [a-z0-9_] and
    escaped comments, in every language."""
    evil = "x\n#define fresnel_au 0\nfn evil() {}\\\n*/ <é>"
    path = tmp_path / "Evil*: #define X;.yml"
    path.write_text(
        f"REFERENCES: {json.dumps(evil)}\n"
        "DATA:\n  - type: tabulated nk\n    data: |\n"
        "        0.35 0.30 3.0\n        0.60 0.25 3.6\n        0.80 0.20 5.0\n",
        encoding="utf-8",
    )
    metal = fresnel.load_material(str(path))
    item = fits.FittedMetal(metal, tuple(fits.fit_models(metal, ["lazanyi"])))
    provenance = fits.Provenance(
        f"shadefit glsl --metals '{path}'\n#define Y", ColourSettings(), "lsq", "cos", 512, "t"
    )
    for target in ("hlsl", "msl", "wgsl"):
        text = fits.emit_glsl([item], provenance, target)
        assert item.identifier == "evil_define_x"
        guards = {
            f"#{d} {m.glsl_function.upper()}"
            for d in ("ifndef", "define")
            for m in fits.MODELS.values()
        }
        for line in text.splitlines():
            # The only directives: the library's guards and Metal's include.
            allowed = {*guards, "#endif", "#include <metal_stdlib>"}
            assert not line.startswith("#") or line in allowed, line
            assert "fn evil" not in line or line.startswith("//"), line


@pytest.mark.gl
def test_hlsl_costs_what_glsl_costs_in_spirv() -> None:
    for command, package in (("glslangValidator", "glslang-tools"), ("spirv-opt", "spirv-tools")):
        require_tool(command, package)
    same = 0
    for function, glsl_args, hlsl_args in (
        ("sf_schlick", "x, vec3(0.9, 0.6, 0.3)", "x, float3(0.9, 0.6, 0.3)"),
        ("sf_f82", "x, vec3(0.9, 0.6, 0.3), vec3(0.1)", "x, float3(0.9, 0.6, 0.3), (float3)0.1"),
        (
            "sf_exact_rgb",
            "x, vec3(0.2, 0.4, 1.2), vec3(3.0, 2.5, 2.0)",
            "x, float3(0.2, 0.4, 1.2), float3(3.0, 2.5, 2.0)",
        ),
    ):
        glsl = glrun.spirv_cost(
            fresnel.shader_source([function], "glsl"), f"{function}({glsl_args})"
        )
        hlsl = glrun.spirv_cost_hlsl(
            fresnel.shader_source([function], "hlsl"), f"{function}({hlsl_args})"
        )
        same += glsl.instructions == hlsl.instructions
        assert glsl.transcendental == hlsl.transcendental
    assert same == 3


def test_bad_targets_are_named() -> None:
    with pytest.raises(fresnel.UnknownNameError, match="unknown shader target 'hlsl6'"):
        fits.parse_target("hlsl6")
    assert fits.parse_target("300es") == "glsl300es"
    assert tuple(fits.SHADER_TARGETS) == options.SHADER_TARGETS


def test_a_missing_tool_is_named(monkeypatch: pytest.MonkeyPatch, no_webgpu: str) -> None:
    monkeypatch.setattr(shutil, "which", lambda _: None)
    with pytest.raises(glrun.ToolMissingError, match="naga not found") as raised:
        glrun.target_tools("wgsl")
    assert f"no WebGPU adapter runs WGSL: {no_webgpu}" in str(raised.value)
    with pytest.raises(glrun.ToolMissingError, match="glslangValidator not found"):
        glrun.target_tools("hlsl")
    assert os.environ is not None
    assert np.isfinite(fits.TARGET_TOLERANCE)


def test_the_cli_writes_every_target(tmp_path: Path) -> None:
    from shadefit.cli import main

    for target, needle in (
        ("hlsl", "static const float3 SF_AU_F0"),
        ("msl", "constant float3 SF_AU_F0"),
        ("wgsl", "const SF_AU_F0: vec3<f32>"),
        ("glsl450", "#version 450 core"),
    ):
        out = tmp_path / f"au.{target}"
        code = main(
            [
                "glsl",
                "--metals",
                "Au",
                "--model",
                "f82",
                "--target",
                target,
                "--out",
                str(out),
                "--quiet",
            ]
        )
        assert code == 0
        assert needle in out.read_text(encoding="utf-8")
    with pytest.raises(SystemExit) as exit_:
        main(["glsl", "--metals", "Au", "--target", "cuda", "--quiet"])
    assert exit_.value.code == 2


def test_gate_files_name_a_bad_target(tmp_path: Path) -> None:
    from shadefit.reports import load_budgets

    gate = tmp_path / "gate.toml"
    gate.write_text(
        '[gate]\neffects = ["fresnel"]\n[fresnel]\nmetals = ["Au"]\nmodels = ["schlick"]\n'
        'targets = ["hlsl", "cuda"]\n[fresnel.budget]\nschlick = { max_abs = 1, delta_e = 9 }\n',
        encoding="utf-8",
    )
    with pytest.raises(
        fresnel.DataError, match=r"`fresnel.targets.1`: unknown shader target 'cuda'"
    ):
        load_budgets(gate)


@pytest.mark.gl
@pytest.mark.parametrize("target", ["hlsl", "msl", "wgsl"])
def test_the_vpl_functions_compute_the_glsls_numbers(target: str) -> None:
    _tools(target)
    item = fits.EmittedVpl(4099, 4096, 0.02, 0.01, "ratio:8", "test")
    agreements = fits.check_vpl_targets(item, [target])
    assert {a.function for a in agreements} == {
        "vpl_contribution",
        "vpl_contribution_isotropic",
        "vpl_marked",
    }
    for a in agreements:  # relative to the largest value
        assert a.glsl_difference <= fits.TARGET_TOLERANCE, (a.function, a.glsl_difference)
        assert a.reference_difference <= 1e-6, (a.function, a.reference_difference)


def test_metal_runs_beside_the_other_targets_and_every_value_comes_back() -> None:
    """Issue 27: Metal's build and run (on the CPU) go to a worker thread while the other
    targets run in the calling thread (the GL device's); each target's own value comes
    back under its name, in the targets' order, and an error in either reaches the
    caller."""
    import threading

    from shadefit.fits import _target_checks

    threads: dict[str, int] = {}

    def run(target: str) -> np.ndarray:
        threads[target] = threading.get_ident()
        return np.full(2, float(len(target)))

    targets = ("hlsl", "msl", "wgsl")
    out = _target_checks._per_target(targets, run)
    assert list(out) == list(targets)
    assert all(np.array_equal(out[t], np.full(2, float(len(t)))) for t in targets)
    here = threading.get_ident()
    assert threads["hlsl"] == threads["wgsl"] == here != threads["msl"]
    # Metal alone (or no Metal) runs here: nothing to overlap
    threads.clear()
    _target_checks._per_target(("msl",), run)
    _target_checks._per_target(("hlsl",), run)
    assert set(threads.values()) == {here}

    def failing(where: str) -> Callable[[str], np.ndarray]:
        def run(target: str) -> np.ndarray:
            if target == where:
                raise RuntimeError(f"{target} failed")
            return np.zeros(1)

        return run

    for where in ("msl", "wgsl"):
        with pytest.raises(RuntimeError, match=f"{where} failed"):
            _target_checks._per_target(targets, failing(where))
