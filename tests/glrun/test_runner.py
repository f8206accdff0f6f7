"""The GL runner: context, evaluation over arrays, float render targets, timing, SPIR-V
costs, and the errors (compile logs with line numbers, silent failures)."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import glrun
from shadefit.glrun._spirv import count_instructions


@pytest.mark.gl
def test_context_reports_the_renderer(gl: glrun.GLContext) -> None:
    info = gl.info
    assert info.renderer and info.version_code >= 450
    assert info.renderer in info.describe()


@pytest.mark.gl
def test_evaluate_matches_closed_forms() -> None:
    x = np.linspace(0, 1, 4096, dtype=np.float32)
    out = glrun.evaluate(
        "vec3 f(float c) { return vec3(c * c, 1.0 - c, c + 0.5); }",
        {"y": "f(x)", "s": "vec3(f(x).x + f(x).y)"},
        {"x": x},
    )
    np.testing.assert_array_equal(out["y"][:, 0], x * x)
    np.testing.assert_array_equal(out["y"][:, 1], np.float32(1) - x)
    assert out["s"].shape == (4096, 3)


@pytest.mark.gl
def test_several_inputs_and_scalar_output() -> None:
    a = np.arange(10, dtype=np.float32)
    b = np.arange(10, dtype=np.float32) * 2
    out = glrun.evaluate("", {"y": "a + b"}, {"a": a, "b": b}, output_type="float")
    np.testing.assert_array_equal(out["y"], a + b)


@pytest.mark.gl
@pytest.mark.parametrize("version", ["#version 330 core", "#version 300 es", "#version 450 core"])
def test_every_target_runs(version: str) -> None:
    out = glrun.evaluate(
        f"{version}\nvec3 f(float c) {{ return vec3(exp2(c)); }}",
        {"y": "f(x)"},
        {"x": np.array([0.0, 1.0, 2.0], dtype=np.float32)},
    )
    np.testing.assert_allclose(out["y"][:, 0], [1, 2, 4], rtol=1e-6)


@pytest.mark.gl
def test_compile_errors_name_the_lines() -> None:
    with pytest.raises(glrun.ShaderCompileError) as caught:
        glrun.evaluate(
            "vec3 f(float c) {\n    return vec3(c)\n}\n",
            {"y": "f(x)"},
            {"x": np.zeros(4, np.float32)},
            name="broken",
        )
    message = str(caught.value)
    assert "broken" in message and "error" in message and ">" in message and "| }" in message


@pytest.mark.gl
def test_missing_framebuffer_is_not_silent(
    gl: glrun.GLContext, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On surfaceless EGL nothing is drawn without a bound framebuffer: the runner must
    fail, not return zeros. First through the GL error check, then with that check
    disabled, through the sentinel."""
    ctx = gl.ctx
    unbound = ctx.detect_framebuffer(0)
    monkeypatch.setattr(glrun.GLContext, "reset", lambda self: unbound.use())
    x = np.linspace(0, 1, 64, dtype=np.float32)
    with pytest.raises(RuntimeError, match="GL_INVALID_FRAMEBUFFER_OPERATION"):
        glrun.evaluate("", {"y": "vec3(x)"}, {"x": x}, name="unbound")
    monkeypatch.setattr(glrun.GLContext, "check", lambda self, where: ctx.error and None)
    with pytest.raises(glrun.SilentFailureError, match="64 of 64 results were not written"):
        glrun.evaluate("", {"y": "vec3(x)"}, {"x": x}, name="unbound")
    monkeypatch.undo()
    gl.reset()
    assert ctx.error == "GL_NO_ERROR"


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="names must match"):
        glrun.evaluate("", {"Y": "vec3(x)"}, {"x": np.zeros(2, np.float32)})
    with pytest.raises(ValueError, match="one non-zero length"):
        glrun.evaluate("", {"y": "vec3(a)"}, {"a": np.zeros(2), "b": np.zeros(3)})
    with pytest.raises(ValueError, match="output_type"):
        glrun.evaluate("", {"y": "x"}, {"x": np.zeros(2)}, output_type="mat3")


@pytest.mark.gl
def test_fullscreen_render_into_a_float_target() -> None:
    texture = (np.arange(8, dtype=np.float32) + 0.125).reshape(2, 4)
    image = glrun.render_fullscreen(
        "out vec4 colour;\nin vec2 uv;\nuniform float z;\nuniform sampler2D tex;\n"
        "void main() { colour = vec4(uv, z, texture(tex, uv).r); }",
        (4, 2),
        {"z": 1e-7},
        {"tex": texture},
    )
    assert image.dtype == np.float32 and image.shape == (2, 4, 4)
    np.testing.assert_array_equal(image[0, :, 0], [0.125, 0.375, 0.625, 0.875])
    np.testing.assert_array_equal(image[:, 0, 1], [0.25, 0.75])
    assert np.all(image[..., 2] == np.float32(1e-7))  # not an 8-bit target
    np.testing.assert_array_equal(image[..., 3], texture)


@pytest.mark.gl
def test_timing_orders_cheap_and_dear() -> None:
    x = np.random.default_rng(0).random(1 << 16).astype(np.float32)
    cheap = glrun.time_evaluation("", "vec3(x * x)", {"x": x}, repeats=3)
    dear = glrun.time_evaluation(
        "vec3 f(float c) { vec3 s = vec3(c); "
        "for (int i = 0; i < 64; ++i) s = sqrt(s + 1.0); return s; }",
        "f(x)",
        {"x": x},
        repeats=3,
    )
    assert cheap.evaluations == 16 * len(x) and cheap.wall_s.shape == (3,)
    assert dear.per_evaluation_s > 3 * cheap.per_evaluation_s


def test_spirv_counts_by_class(glslang: None) -> None:
    cheap = glrun.spirv_cost("vec3 f(float c) { return vec3(c * c); }", "f(x)")
    dear = glrun.spirv_cost(
        "vec3 f(float c) { return exp2(vec3(c)) / sqrt(vec3(c + 1.0)); }", "f(x)"
    )
    assert cheap.transcendental == 0 and cheap.arithmetic >= 1
    assert dear.transcendental == 2 and dear.division == 1 and dear.transcendental_components == 6
    with pytest.raises(ValueError, match="need GLSL 450"):
        glrun.spirv_cost("#version 330 core\nvec3 f(float c) { return vec3(c); }", "f(x)")


def test_instruction_classifier_on_a_listing() -> None:
    listing = """
    %float = OpTypeFloat 32
    %v3float = OpTypeVector %float 3
    %main = OpFunction %void None %3
    %5 = OpLabel
    %7 = OpLoad %float %x
    %8 = OpFMul %v3float %a %b
    %9 = OpExtInst %v3float %1 Exp2 %8
    %10 = OpFDiv %float %7 %7
    %11 = OpExtInst %float %1 FClamp %7 %z %o
    OpReturn
    OpFunctionEnd
    """
    cost = count_instructions(listing)
    assert (cost.arithmetic, cost.transcendental, cost.division, cost.other) == (2, 1, 1, 2)
    assert cost.arithmetic_components == 4 and cost.transcendental_components == 3


def test_no_gl_names_the_packages(monkeypatch: pytest.MonkeyPatch) -> None:
    import moderngl

    from shadefit.glrun import _context

    def refuse(**_: object) -> None:
        raise RuntimeError("eglGetDisplay failed")

    monkeypatch.setattr(_context, "_context", None)
    monkeypatch.setattr(moderngl, "create_context", refuse)
    with pytest.raises(glrun.GLUnavailableError) as caught:
        glrun.gl_context()
    message = str(caught.value)
    assert "eglGetDisplay failed" in message
    assert all(p in message for p in glrun.DEBIAN_GL_PACKAGES)


def test_missing_tools_name_their_packages(monkeypatch: pytest.MonkeyPatch) -> None:
    import shutil

    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(glrun.ToolMissingError, match="glslang-tools"):
        glrun.validate_glsl("void f() {}")
    with pytest.raises(glrun.ToolMissingError, match="glslang-tools"):
        glrun.spirv_cost("", "vec3(x)")


@pytest.mark.parametrize(("required", "outcome"), [("1", "fail"), ("", "skip")])
def test_gl_tests_skip_or_fail_without_gl(
    monkeypatch: pytest.MonkeyPatch, required: str, outcome: str
) -> None:
    from tests.conftest import _require_gl

    def refuse() -> None:
        raise glrun.GLUnavailableError("no EGL display")

    monkeypatch.setattr(glrun, "gl_context", refuse)
    monkeypatch.setenv("SHADEFIT_REQUIRE_GL", required)
    expected = pytest.fail.Exception if outcome == "fail" else pytest.skip.Exception
    with pytest.raises(expected, match="no EGL display"):
        _require_gl()
