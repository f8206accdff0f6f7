"""Thesis IV on the GPU (moderngl, through :func:`glrun.render_fullscreen`): every
VPL's unoccluded contribution to every pixel of the camera's G-buffer, summed (the
*total* pass), then, a batch of :data:`BATCH` VPLs a pass, which (pixel, VPL) pairs
exceed τ of the pixel's total (the *mark* pass). A mark pass writes per pixel the RGB
sum of its unmarked pairs and the batch's marks as a bit mask in the fourth channel
(float32 holds integers below 2²⁴ exactly, so 24 VPLs a pass).

The same passes run the library functions with τ and ε as uniforms (every candidate of
a run) and the emitted ``vpl_contribution`` / ``vpl_marked`` of the scene's shader file
(the GPU check of what a user pastes)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun

from ._gather import GBuffer
from ._glsl import glsl_source
from ._paths import MAX_VPLS, Vpls

__all__ = ["BATCH", "LIBRARY", "GpuFunctions", "mark_pass", "total_pass", "vpl_texture"]

#: VPLs per mark pass: the bits a float32 holds exactly.
BATCH = 24

_INPUTS = """
uniform sampler2D sf_gposition;
uniform sampler2D sf_gnormal;
uniform sampler2D sf_galbedo;
uniform sampler2D sf_vpls;
uniform int sf_count;
in vec2 uv;
out vec4 sf_out;
"""

_TOTAL = """
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 x = texelFetch(sf_gposition, p, 0).xyz;
    vec3 nx = texelFetch(sf_gnormal, p, 0).xyz;
    vec3 a = texelFetch(sf_galbedo, p, 0).xyz;
    vec3 total = vec3(0.0);
    for (int i = 0; i < sf_count; ++i) {
        vec3 y = texelFetch(sf_vpls, ivec2(i, 0), 0).xyz;
        vec3 ny = texelFetch(sf_vpls, ivec2(i, 1), 0).xyz;
        vec3 power = texelFetch(sf_vpls, ivec2(i, 2), 0).xyz;
        total += CONTRIBUTION;
    }
    sf_out = vec4(total, 0.0);
}
"""

_MARK = """
uniform sampler2D sf_total;
uniform int sf_first;
uniform int sf_end;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 x = texelFetch(sf_gposition, p, 0).xyz;
    vec3 nx = texelFetch(sf_gnormal, p, 0).xyz;
    vec3 a = texelFetch(sf_galbedo, p, 0).xyz;
    vec3 total = texelFetch(sf_total, p, 0).xyz;
    vec3 unmarked = vec3(0.0);
    int mask = 0;
    for (int k = 0; k < BATCH_SIZE; ++k) {
        int i = sf_first + k;
        if (i >= sf_end) {
            break;
        }
        vec3 y = texelFetch(sf_vpls, ivec2(i, 0), 0).xyz;
        vec3 ny = texelFetch(sf_vpls, ivec2(i, 1), 0).xyz;
        vec3 power = texelFetch(sf_vpls, ivec2(i, 2), 0).xyz;
        vec3 c = CONTRIBUTION;
        if (MARKED) {
            mask |= 1 << k;
        } else {
            unmarked += c;
        }
    }
    sf_out = vec4(unmarked, float(mask));
}
"""


@dataclass(frozen=True)
class GpuFunctions:
    """The shader text the passes follow (``#version`` and functions) and the two calls:
    ``contribution`` a ``vec3`` of ``x, nx, a, y, ny, power``; ``marked`` a ``bool`` of
    ``c, total``. ``uniform`` says whether they read ``sf_epsilon`` and ``sf_tau``."""

    glsl: str
    contribution: str
    marked: str
    uniform: bool


LIBRARY = GpuFunctions(
    "#version 330\n"
    + glsl_source(["sf_vpl_contribution", "sf_vpl_marked"])
    + "\nuniform float sf_epsilon;\nuniform float sf_tau;\n",
    "sf_vpl_contribution(x, nx, a, y, ny, power, sf_epsilon)",
    "sf_vpl_marked(c, total, sf_tau)",
    True,
)


def _images(gbuffer: GBuffer) -> dict[str, NDArray[np.float32]]:
    width, height = gbuffer.size
    return {
        "sf_gposition": gbuffer.position.reshape(height, width, 3).astype(np.float32),
        "sf_gnormal": gbuffer.normal.reshape(height, width, 3).astype(np.float32),
        "sf_galbedo": gbuffer.albedo.reshape(height, width, 3).astype(np.float32),
    }


def vpl_texture(vpls: Vpls) -> NDArray[np.float32]:
    """The VPLs as a ``(3, N, 3)`` float texture: rows position, normal, power."""
    if not 1 <= len(vpls) <= MAX_VPLS:
        raise ValueError(f"1 to {MAX_VPLS} VPLs on the GPU; got {len(vpls)}")
    return np.stack([vpls.position, vpls.normal, vpls.power]).astype(np.float32)


def _fragment(functions: GpuFunctions, body: str) -> str:
    main = body.replace("CONTRIBUTION", functions.contribution)
    main = main.replace("MARKED", functions.marked).replace("BATCH_SIZE", str(BATCH))
    return functions.glsl.rstrip("\n") + "\n" + _INPUTS + main


def total_pass(
    functions: GpuFunctions, gbuffer: GBuffer, texture: NDArray[np.float32], epsilon: float
) -> NDArray[np.float32]:
    """Every VPL's unoccluded sum per pixel, ``(P, 3)`` float32."""
    uniforms: dict[str, float | tuple[float, ...]] = {"sf_count": texture.shape[1]}
    if functions.uniform:
        uniforms["sf_epsilon"] = epsilon
    image = glrun.render_fullscreen(
        _fragment(functions, _TOTAL),
        gbuffer.size,
        uniforms=uniforms,
        textures={**_images(gbuffer), "sf_vpls": texture},
        name="sf_vpl_total" + ("" if functions.uniform else "_emitted"),
    )
    return image[..., :3].reshape(-1, 3)


def mark_pass(
    functions: GpuFunctions,
    gbuffer: GBuffer,
    texture: NDArray[np.float32],
    total: NDArray[np.float32],
    first: int,
    end: int,
    epsilon: float,
    tau: float,
) -> tuple[NDArray[np.float32], NDArray[np.int64]]:
    """VPLs ``first`` to ``min(first + BATCH, end) − 1``: per pixel the RGB sum of the
    unmarked pairs ``(P, 3)`` and the marks ``(P,)`` (bit k: VPL ``first + k``)."""
    width, height = gbuffer.size
    if not 0 <= first < end <= texture.shape[1]:
        raise ValueError(f"a batch within the {texture.shape[1]} VPLs; got {first} to {end}")
    uniforms: dict[str, float | tuple[float, ...]] = {"sf_first": first, "sf_end": end}
    if functions.uniform:
        uniforms["sf_epsilon"] = epsilon
        uniforms["sf_tau"] = tau
    image = glrun.render_fullscreen(
        _fragment(functions, _MARK),
        gbuffer.size,
        uniforms=uniforms,
        textures={
            **_images(gbuffer),
            "sf_vpls": texture,
            "sf_total": total.reshape(height, width, 3),
        },
        name="sf_vpl_mark" + ("" if functions.uniform else "_emitted"),
    )
    flat = image.reshape(-1, 4)
    return flat[:, :3].copy(), flat[:, 3].astype(np.int64)
