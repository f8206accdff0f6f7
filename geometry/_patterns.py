"""Emitted radiance patterns (:class:`geometry.Pattern`), evaluated in JAX for the
reference tracer and in GLSL for the GPU renders: one formula, written twice, checked
against each other per texel (tests/geometry/test_raster.py).

A pattern is 16 numbers (``Pattern.parameters``): colour a (3), its code, colour b (3),
size, width, start (3), end (3), 0. The GLSL reads them from a float texture of four
RGBA texels per shape (row = shape id), so a scene of thousands of shapes needs no
uniform arrays.
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp
from jax import Array

__all__ = ["RADIANCE_GLSL", "pattern_piece", "pattern_radiance"]


def _pieces(parameters: Any, uv: Any, xp: Any = jnp) -> tuple[Any, Any]:
    """The checker square's parity (0 or 1) and whether a grid line is there, in the
    array module ``xp`` (jax.numpy, or NumPy)."""
    size, width = parameters[..., 7], parameters[..., 8]
    safe = xp.where(size > 0, size, 1.0)[..., None]
    cells = xp.floor(uv / safe)
    parity = xp.mod(cells[..., 0] + cells[..., 1], 2.0)
    offset = xp.abs(uv - safe * xp.floor(uv / safe + 0.5))
    return parity, xp.any(offset < (width / 2)[..., None], axis=-1)


def pattern_radiance(parameters: Array, point: Array, uv: Array) -> Array:
    """Radiance ``(..., 3)`` of patterns ``(..., 16)`` at world points ``(..., 3)`` with
    surface coordinates ``(..., 2)``."""
    a, code, b = parameters[..., 0:3], parameters[..., 3], parameters[..., 4:7]
    start, end = parameters[..., 9:12], parameters[..., 12:15]
    parity, line = _pieces(parameters, uv)
    checker = jnp.where((parity == 0)[..., None], a, b)
    grid = jnp.where(line[..., None], b, a)
    axis = end - start
    length2 = jnp.sum(axis * axis, axis=-1)
    s = jnp.sum((point - start) * axis, axis=-1) / jnp.where(length2 > 0, length2, 1.0)
    s = jnp.clip(s, 0.0, 1.0)
    s = s * s * (3.0 - 2.0 * s)
    gradient = a + (b - a) * s[..., None]
    c = code[..., None]
    return jnp.where(c == 1, checker, jnp.where(c == 2, grid, jnp.where(c == 3, gradient, a)))


def pattern_piece(parameters: Any, uv: Any, xp: Any = jnp) -> Any:
    """Which constant piece of a piecewise-constant pattern a point is on (checker: the
    square's parity; grid: 1 on a line, 0 between): two points on different pieces
    may differ in radiance by a whole step. 0 for the smooth patterns. ``xp`` is the
    array module (NumPy works too)."""
    code = parameters[..., 3]
    parity, line = _pieces(parameters, uv, xp)
    return xp.where(code == 1, parity, xp.where(code == 2, line.astype(parity.dtype), 0.0)).astype(
        xp.int32
    )


#: The same in GLSL (3.30 and later): ``sf_surface_radiance(shape, point, uv)`` reads
#: shape ``shape``'s pattern from the surface table ``sf_surfaces``.
RADIANCE_GLSL = """
uniform sampler2D sf_surfaces;  // 4 RGBA32F texels per shape, row = shape id

vec3 sf_surface_radiance(int shape, vec3 p, vec2 uv) {
    vec4 t0 = texelFetch(sf_surfaces, ivec2(0, shape), 0);
    vec4 t1 = texelFetch(sf_surfaces, ivec2(1, shape), 0);
    vec4 t2 = texelFetch(sf_surfaces, ivec2(2, shape), 0);
    vec4 t3 = texelFetch(sf_surfaces, ivec2(3, shape), 0);
    vec3 a = t0.rgb;
    vec3 b = t1.rgb;
    float code = t0.a;
    float size = t1.a > 0.0 ? t1.a : 1.0;
    float width = t2.r;
    if (code == 1.0) {
        vec2 cells = floor(uv / size);
        float parity = mod(cells.x + cells.y, 2.0);
        return parity == 0.0 ? a : b;
    }
    if (code == 2.0) {
        vec2 offset = abs(uv - size * floor(uv / size + 0.5));
        return (offset.x < width / 2.0 || offset.y < width / 2.0) ? b : a;
    }
    if (code == 3.0) {
        vec3 start = t2.gba;
        vec3 axis = t3.rgb - start;
        float length2 = dot(axis, axis);
        float s = clamp(dot(p - start, axis) / (length2 > 0.0 ? length2 : 1.0), 0.0, 1.0);
        return mix(a, b, s * s * (3.0 - 2.0 * s));
    }
    return a;
}
"""
