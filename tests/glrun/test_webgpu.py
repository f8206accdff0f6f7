"""WGSL on a real WebGPU implementation (wgpu-native through wgpu-py, on Mesa's lavapipe
where there is no GPU): the compute wrapper against closed forms in float64, against
the GLSL on the GL device, and its failures; without an adapter, naga's translation runs
the WGSL and every report says so."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fits, glrun
from shadefit.glrun import _webgpu

from ..conftest import require_tool, require_webgpu

pytestmark = pytest.mark.gl

#: float32 Schlick against float64: a few ulps of values in [0, 1].
SCHLICK = 5e-7

_SCHLICK_WGSL = """
fn sf_test_schlick(c: f32, f0: vec3<f32>) -> vec3<f32> {
    let m = 1.0 - clamp(c, 0.0, 1.0);
    let m2 = m * m;
    return f0 + (vec3<f32>(1.0) - f0) * (m2 * m2 * m);
}
"""


def _cosines(n: int = 1025) -> np.ndarray:
    column = np.zeros((n, 3), np.float32)
    column[:, 0] = np.arange(n, dtype=np.float32) / np.float32(n - 1)
    return column


def test_wgsl_runs_as_a_compute_shader_on_the_adapter() -> None:
    adapter = require_webgpu()
    assert isinstance(adapter, glrun.WebGPUAdapter)
    assert glrun.wgsl_runner() == adapter.describe() == glrun.target_runner("wgsl")
    assert adapter.describe().startswith("wgpu ") and adapter.backend
    assert "compute shader by wgpu" in fits.checked("wgsl")
    c = _cosines()
    f0 = np.array([0.95, 0.64, 0.54])
    values = glrun.run_samples(
        "wgsl",
        _SCHLICK_WGSL,
        "vec4<f32>(sf_test_schlick(a.x, vec3<f32>(0.95, 0.64, 0.54)), a.x)",
        [c],
    )
    x = c[:, 0].astype(np.float64)
    expected = f0 + (1.0 - f0) * (1.0 - x[:, None]) ** 5
    assert float(np.max(np.abs(values[:, :3] - expected))) <= SCHLICK
    np.testing.assert_array_equal(values[:, 3], c[:, 0])  # sample i is sample i
    f0_glsl = "vec3(0.95, 0.64, 0.54)"
    glsl = glrun.render_samples(
        "#version 330\n",
        f"vec4({f0_glsl} + (vec3(1.0) - {f0_glsl}) * pow(1.0 - a.x, 5.0), a.x)",
        [c],
    )
    assert float(np.max(np.abs(values - glsl))) <= fits.TARGET_TOLERANCE


def test_every_input_and_a_sample_count_off_the_workgroup() -> None:
    require_webgpu()
    rng = np.random.default_rng(3)
    n = 3 * _webgpu.WORKGROUP + 5  # the last workgroup is partly idle
    inputs = [rng.uniform(-1, 1, (n, 3)) for _ in range(4)]
    values = _webgpu.run_wgsl_compute(
        "", "vec4<f32>(a.x, b.y, c.z, d.x + d.y + d.z)", inputs, {}, {}, "t"
    )
    expected = np.stack(
        [inputs[0][:, 0], inputs[1][:, 1], inputs[2][:, 2], inputs[3].sum(axis=1)], 1
    )
    np.testing.assert_allclose(values, expected, atol=3e-7)


def test_wgpu_refuses_bad_wgsl_with_its_message() -> None:
    require_webgpu()
    with pytest.raises(glrun.ShaderCompileError, match="wgpu rejected the WGSL") as raised:
        glrun.run_samples("wgsl", "fn broken( -> f32 { }", "vec4<f32>(a, 1.0)", [_cosines(8)])
    assert "fn broken" in raised.value.source


def test_without_an_adapter_naga_runs_it_and_says_so(no_webgpu: str) -> None:
    require_tool("naga", "naga-cli, from crates.io", "SHADEFIT_REQUIRE_NAGA")
    assert glrun.webgpu_adapter() == no_webgpu
    assert "naga" in glrun.wgsl_runner() and no_webgpu in glrun.wgsl_runner()
    assert no_webgpu in fits.checked("wgsl") and "naga" in fits.checked("wgsl")
    c = _cosines(64)
    values = glrun.run_samples("wgsl", "", "vec4<f32>(a.x * 2.0, 0.0, 0.0, 1.0)", [c])
    np.testing.assert_array_equal(values[:, 0], 2 * c[:, 0])
    with pytest.raises(RuntimeError, match=no_webgpu):
        _webgpu.run_wgsl_compute("", "vec4<f32>(a, 1.0)", [c], {}, {}, "t")
