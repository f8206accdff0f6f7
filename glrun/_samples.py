"""Evaluating a GLSL expression over sample points: one full-screen pass whose pixels
are the samples (:func:`render_fullscreen`), each reading its inputs from float
textures. The physics packages run their emitted functions through here, so what the
GPU checks is the very function a user pastes."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ._render import render_fullscreen

__all__ = [
    "MAX_SAMPLES",
    "SAMPLES_PER_ROW",
    "render_sample_shader",
    "render_samples",
    "sample_count",
]

#: The samples are laid out in rows of this many pixels.
SAMPLES_PER_ROW = 256
#: Samples per pass at most (a 256 × 4096 float target).
MAX_SAMPLES = SAMPLES_PER_ROW * 4096
#: The inputs' sampler names and the ``vec3`` each sample reads from them.
INPUTS = (("sf_in_a", "a"), ("sf_in_b", "b"), ("sf_in_c", "c"), ("sf_in_d", "d"))


def _main(call: str, inputs: int, declarations: Sequence[str]) -> str:
    lines = [f"uniform sampler2D {name};" for name, _ in INPUTS[:inputs]]
    lines += [*declarations, "in vec2 uv;", "out vec4 sf_out;", "void main() {"]
    lines.append("    ivec2 p = ivec2(gl_FragCoord.xy);")
    for name, letter in INPUTS[:inputs]:
        lines.append(f"    vec3 {letter} = texelFetch({name}, p, 0).xyz;")
    lines += [f"    sf_out = {call};", "}"]
    return "\n".join(lines)


def sample_count(inputs: Sequence[NDArray[np.floating]]) -> int:
    """The samples of ``inputs`` (one to four arrays of as many rows, at most
    :data:`MAX_SAMPLES`); a :class:`ValueError` says what is wrong."""
    if not 1 <= len(inputs) <= len(INPUTS):
        raise ValueError(f"one to {len(INPUTS)} inputs, got {len(inputs)}")
    n = len(inputs[0])
    if n < 1 or n > MAX_SAMPLES:
        raise ValueError(f"1 to {MAX_SAMPLES} samples per pass, got {n}")
    if any(len(values) != n for values in inputs):
        raise ValueError(f"every input needs {n} samples, got {[len(v) for v in inputs]}")
    return n


def render_samples(
    glsl: str,
    call: str,
    inputs: Sequence[NDArray[np.floating]],
    *,
    textures: Mapping[str, NDArray[np.float32]] | None = None,
    cubes: Mapping[str, NDArray[np.float32]] | None = None,
    name: str = "samples",
) -> NDArray[np.float32]:
    """``call`` (a GLSL ``vec4`` expression of the ``vec3`` inputs ``a``, ``b``, ``c``,
    ``d`` and of the samplers in ``textures`` and ``cubes``, which are declared here)
    evaluated for every sample of ``inputs`` (one to four ``(N, 3)`` arrays) after the
    shader file ``glsl`` (its ``#version`` line kept); ``(N, 4)`` float32."""
    declarations = [f"uniform sampler2D {key};" for key in textures or {}]
    declarations += [f"uniform samplerCube {key};" for key in cubes or {}]
    fragment = glsl.rstrip("\n") + "\n\n" + _main(call, len(inputs), declarations) + "\n"
    return render_sample_shader(fragment, inputs, textures=textures, cubes=cubes, name=name)


def render_sample_shader(
    fragment: str,
    inputs: Sequence[NDArray[np.floating]],
    *,
    textures: Mapping[str, NDArray[np.float32]] | None = None,
    cubes: Mapping[str, NDArray[np.float32]] | None = None,
    name: str = "samples",
) -> NDArray[np.float32]:
    """A whole fragment shader that reads sample ``i``'s inputs from ``sf_in_a`` …
    ``sf_in_d`` at pixel ``(i mod 256, i div 256)`` (``texelFetch``) and writes its
    value, run over every sample of ``inputs`` with ``textures`` and ``cubes`` bound by
    name; ``(N, 4)`` float32 (the cross-compiled HLSL and WGSL run through here)."""
    n = sample_count(inputs)
    rows = -(-n // SAMPLES_PER_ROW)
    bound: dict[str, NDArray[np.float32]] = {}
    for (key, _), values in zip(INPUTS, inputs, strict=False):
        grid = np.zeros((rows * SAMPLES_PER_ROW, 3), np.float32)
        grid[:] = values[0]
        grid[:n] = values
        bound[key] = grid.reshape(rows, SAMPLES_PER_ROW, 3)
    image = render_fullscreen(
        fragment,
        (SAMPLES_PER_ROW, rows),
        textures={**bound, **(textures or {})},
        cubes=dict(cubes or {}),
        name=name,
    )
    return image.reshape(-1, 4)[:n]
