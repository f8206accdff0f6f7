"""The one ``// requires:`` resolver, and the SPIR-V cost cache, on small hand-made
inputs."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from shadefit import glrun


def _folder(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        (tmp_path / f"{name}.glsl").write_text(text, encoding="utf-8")
    return tmp_path


def test_dependencies_first_each_once(tmp_path: Path) -> None:
    folder = _folder(
        tmp_path,
        {
            "sf_a": "// requires: sf_b, sf_c\nvec3 sf_a() { return sf_b() + sf_c(); }\n",
            "sf_b": "// requires: sf_c\nvec3 sf_b() { return sf_c(); }\n",
            "sf_c": "vec3 sf_c() { return vec3(1.0); }\n",
        },
    )
    text = glrun.glsl_library(["sf_a", "sf_c"], folder)
    order = [line.split()[1].split("(")[0] for line in text.splitlines() if line.startswith("vec3")]
    assert order == ["sf_c", "sf_b", "sf_a"] and "requires" not in text


def test_cycles_and_missing_functions_are_named(tmp_path: Path) -> None:
    folder = _folder(
        tmp_path,
        {"sf_a": "// requires: sf_b\nvec3 sf_a();\n", "sf_b": "// requires: sf_a\nvec3 sf_b();\n"},
    )
    with pytest.raises(ValueError, match="cyclic requirement sf_a -> sf_b -> sf_a"):
        glrun.glsl_library(["sf_a"], folder)
    with pytest.raises(ValueError, match="no GLSL function 'sf_z'"):
        glrun.glsl_library(["sf_z"], folder)
    with pytest.raises(ValueError, match="not a GLSL function name"):
        glrun.glsl_library(["../sf_a"], folder)


def test_unguarded_libraries_merge_each_function_once(tmp_path: Path) -> None:
    """WGSL has no preprocessor: two effects' parts that share a function (the reflect
    and refract parts: sf_reflect_finite) must define it once in the file; guarded GLSL
    passes unchanged."""
    files = {
        "sf_f": "fn sf_f() -> f32 {\n\n    return 1.0;\n}\n",
        "sf_g": "// requires: sf_f\nfn sf_g() -> f32 { return sf_f(); }\n",
        "sf_h": "// requires: sf_f\nfn sf_h() -> f32 { return 2.0 * sf_f(); }\n",
    }
    for name, text in files.items():
        (tmp_path / f"{name}.wgsl").write_text(text, encoding="utf-8")
    first = glrun.glsl_library(["sf_g"], tmp_path, ".wgsl", guards=False)
    second = glrun.glsl_library(["sf_h"], tmp_path, ".wgsl", guards=False)
    merged = glrun.merge_libraries([first, second])
    text = "\n".join(merged)
    assert text.count("fn sf_f(") == 1 and "fn sf_g(" in merged[0] and "fn sf_h(" in merged[1]
    assert "fn sf_f(" in merged[0]  # defined before its first use
    assert "{\n\n    return 1.0;" in merged[0]  # a blank line inside a function survives
    guarded = glrun.glsl_library(["sf_a"], _folder(tmp_path, {"sf_a": "vec3 sf_a();\n"}))
    assert glrun.merge_libraries([guarded, guarded]) == [guarded, guarded]


def test_spirv_costs_are_measured_once(
    glslang: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The second measurement of the same source starts no tool, in this process (memory)
    or in a fresh one (the cache folder)."""
    from shadefit.glrun import _spirv

    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(tmp_path))
    library = "vec3 sf_t(float x) { return vec3(x * x + 0.25); }\n"
    first = glrun.spirv_cost(library, "sf_t(x)", name="t")
    assert list((tmp_path / "spirv").glob("*.json"))

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a tool was started for a cached cost")

    monkeypatch.setattr(subprocess, "run", refuse)
    assert glrun.spirv_cost(library, "sf_t(x)", name="t") == first
    monkeypatch.setattr(_spirv, "_memory", {})  # as a new process
    assert glrun.spirv_cost(library, "sf_t(x)", name="t") == first
    with pytest.raises(AssertionError, match="a tool was started"):
        glrun.spirv_cost(library + "\n", "sf_t(x)", name="t")  # another source


def test_released_contexts_free_their_programs() -> None:
    """Not marked ``gl``: it releases the session's context, which that fixture checks."""
    import numpy as np

    from tests.conftest import _require_gl

    _require_gl()
    inputs = {"x": np.ones(4, np.float32)}
    glrun.evaluate("float sf_sq(float x) { return x * x; }", {"y": "vec3(sf_sq(x))"}, inputs)
    context = glrun.gl_context()
    programs = list(context.programs.values())
    assert programs
    glrun.release_gl_context()
    assert not context.programs
    assert all(type(p.mglo).__name__ == "InvalidObject" for p in programs)  # freed in GL
    fresh = glrun.gl_context()
    assert fresh is not context and not fresh.programs
    result = glrun.evaluate(
        "float sf_sq(float x) { return x * x; }", {"y": "vec3(sf_sq(x))"}, inputs
    )
    assert np.all(result["y"] == 1.0)


def test_comment_lines_do_not_change_the_cached_cost(
    glslang: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A provenance header differs between runs (the command); the SPIR-V does not."""
    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(tmp_path))
    library = "vec3 sf_u(float x) { return vec3(x + 0.5); }\n"
    first = glrun.spirv_cost("// command: a\n" + library, "sf_u(x)", name="u")

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a tool was started for a cached cost")

    monkeypatch.setattr(subprocess, "run", refuse)
    assert glrun.spirv_cost("// command: b --out elsewhere\n" + library, "sf_u(x)") == first
