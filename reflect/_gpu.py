"""Running an emitted reflection function on the GPU over sample rays: one full-screen
pass (:func:`glrun.render_fullscreen`) whose pixels are the samples, the cube map bound
as a ``samplerCube`` (nearest texel, as the JAX mirror reads it).

The call is the shader file's own function, so what runs is what a user pastes: e.g.
``reflect_gold_ball_lookup(sf_environment, a, b)`` (a = world position, b = direction)
or ``reflect_gold_ball(sf_environment, a, b, c)`` (position, normal, view direction).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

import glrun

from ._environment import CubeMap

__all__ = ["SAMPLES_PER_ROW", "run_reflection"]

#: The samples are laid out in rows of this many pixels.
SAMPLES_PER_ROW = 256
#: Samples per pass at most (a 256 × 4096 float target).
MAX_SAMPLES = SAMPLES_PER_ROW * 4096
_INPUTS = ("sf_in_a", "sf_in_b", "sf_in_c")


def _main(call: str, inputs: int) -> str:
    lines = [f"uniform sampler2D {name};" for name in _INPUTS[:inputs]]
    lines += [
        "uniform samplerCube sf_environment;",
        "in vec2 uv;",
        "out vec4 sf_out;",
        "void main() {",
        "    ivec2 p = ivec2(gl_FragCoord.xy);",
    ]
    for name, letter in zip(_INPUTS[:inputs], "abc", strict=False):
        lines.append(f"    vec3 {letter} = texelFetch({name}, p, 0).xyz;")
    lines += [f"    sf_out = {call};", "}"]
    return "\n".join(lines)


def run_reflection(
    glsl: str, call: str, cube: CubeMap, inputs: Sequence[NDArray[np.float64]], name: str
) -> NDArray[np.float32]:
    """``call`` (a GLSL ``vec4`` expression of ``a``, ``b``, ``c`` and ``sf_environment``)
    evaluated for every sample of ``inputs`` (one to three ``(N, 3)`` arrays) on the GPU,
    with the shader file ``glsl`` (its ``#version`` line kept); ``(N, 4)`` float32."""
    if not 1 <= len(inputs) <= len(_INPUTS):
        raise ValueError(f"one to three inputs, got {len(inputs)}")
    n = len(inputs[0])
    if n < 1 or n > MAX_SAMPLES:
        raise ValueError(f"1 to {MAX_SAMPLES} samples per pass, got {n}")
    rows = -(-n // SAMPLES_PER_ROW)
    textures = {}
    for key, values in zip(_INPUTS, inputs, strict=False):
        grid = np.zeros((rows * SAMPLES_PER_ROW, 3), np.float32)
        grid[:] = values[0]
        grid[:n] = values
        textures[key] = grid.reshape(rows, SAMPLES_PER_ROW, 3)
    fragment = glsl.rstrip("\n") + "\n\n" + _main(call, len(inputs)) + "\n"
    image = glrun.render_fullscreen(
        fragment,
        (SAMPLES_PER_ROW, rows),
        textures=textures,
        cubes={"sf_environment": np.asarray(cube.rgba, np.float32)},
        name=name,
    )
    return image.reshape(-1, 4)[:n]
