"""Thesis III on the GPU: the cube map reduced into clusters by ``sf_cluster_reduce``
(one full-screen pass over the ``(3M, 6M)`` cluster texture, each texel summing its
block), and the emitted shading functions run over sample points
(:func:`glrun.render_samples`) with that texture bound as ``sf_clusters``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun

from ._clusters import Clusters, check_side, clusters_from_texture
from ._cube import CubeTexels
from ._glsl import glsl_source

__all__ = ["reduction_textures", "run_reduction", "run_shading"]

_REDUCE = """
uniform sampler2D sf_radiance;
uniform sampler2D sf_position;
uniform sampler2D sf_normal;
uniform int sf_size;
uniform int sf_side;
uniform vec3 sf_origin;
in vec2 uv;
out vec4 sf_out;
void main() {
    sf_out = sf_cluster_reduce(sf_radiance, sf_position, sf_normal, sf_size, sf_side,
                               sf_origin, ivec2(gl_FragCoord.xy));
}
"""


def _strip(faces: NDArray[np.float64]) -> NDArray[np.float32]:
    """(6, n, n, c) → (n, 6n, c): face f in columns f·n … (f + 1)·n − 1."""
    return np.concatenate(list(faces), axis=1).astype(np.float32)


def reduction_textures(texels: CubeTexels) -> dict[str, NDArray[np.float32]]:
    """The three textures ``sf_cluster_reduce`` reads, as the GPU pass binds them:
    ``sf_radiance`` (A = 1 where the texel sees something), ``sf_position``,
    ``sf_normal``, each ``(size, 6 size, c)`` with face f in columns f·size …"""
    radiance = np.concatenate([texels.radiance, texels.seen[..., None].astype(np.float64)], -1)
    return {
        "sf_radiance": _strip(radiance),
        "sf_position": _strip(texels.position),
        "sf_normal": _strip(texels.normal),
    }


def run_reduction(texels: CubeTexels, side: int) -> tuple[Clusters, NDArray[np.float32]]:
    """The GPU's ``side × side`` clusters of every face of ``texels``: as
    :class:`Clusters` (float64 copies) and as the texture the shaders read."""
    check_side(side, texels.size)
    fragment = "#version 330\n" + glsl_source(["sf_cluster_reduce"]) + _REDUCE
    o = tuple(float(v) for v in texels.origin)
    texture = glrun.render_fullscreen(
        fragment,
        (6 * side, 3 * side),
        uniforms={"sf_size": texels.size, "sf_side": side, "sf_origin": o},
        textures=reduction_textures(texels),
        name=f"sf_cluster_reduce_{side}",
    )
    return clusters_from_texture(texture, side, texels.origin), texture


def run_shading(
    glsl: str,
    call: str,
    texture: NDArray[np.float32],
    inputs: Sequence[NDArray[np.float64]],
    name: str,
) -> NDArray[np.float32]:
    """``call`` (a GLSL ``vec4`` expression of ``a``, ``b``, ``c`` and ``sf_clusters``)
    for every sample of ``inputs`` (``(N, 3)`` arrays), after the shader file ``glsl``."""
    return glrun.render_samples(glsl, call, inputs, textures={"sf_clusters": texture}, name=name)
