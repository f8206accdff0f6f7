"""Thesis III on the GPU: the reduction against the JAX reduction of the same texels,
and every variant and lobe of the emitted functions against the JAX sums on the same
clusters (float32 against float64), in an off-centre box with walls at an angle."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import clustering, fits

from . import WALLS

#: float32 sums of up to 64² texels against float64 (2.4e-4 measured at M = 16).
REDUCTION = 1e-3
#: float32 shading against float64 on the same clusters (1.7e-5 measured).
SHADING = 1e-4


def _texels() -> clustering.CubeTexels:
    """A box's map seen from off its centre (positions kept, origin moved), with
    normals tilted a little: every cluster has its own distance and orientation."""
    texels = clustering.box_texels(1.0, WALLS, 64)
    rng = np.random.default_rng(9)
    normal = texels.normal + 0.05 * rng.normal(size=texels.normal.shape)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return texels._replace(origin=np.array([0.15, -0.2, 0.05]), normal=normal)


@pytest.mark.gl
@pytest.mark.parametrize("side", [1, 4, 16])
def test_the_gpu_reduction_is_the_jax_reduction(side: int) -> None:
    texels = _texels()
    gpu, texture = clustering.run_reduction(texels, side)
    jax_clusters = clustering.reduce(texels, side)
    assert texture.shape == (3 * side, 6 * side, 4)
    for name in ("radiance", "solid_angle", "position", "distance", "area"):
        a, b = np.asarray(getattr(gpu, name)), np.asarray(getattr(jax_clusters, name))
        assert float(np.max(np.abs(a - b))) <= REDUCTION * float(np.max(np.abs(b))), name


@pytest.mark.gl
@pytest.mark.parametrize("variant", clustering.VARIANTS)
@pytest.mark.parametrize("lobe", ["diffuse", "phong:40", "ggx:0.2", "ggx:1e-4"])
def test_the_emitted_sums_are_the_jax_sums(variant: str, lobe: str) -> None:
    texels = _texels()
    clusters, texture = clustering.run_reduction(texels, 8)
    parsed = clustering.Lobe.parse(lobe)
    item = fits.EmittedReceiver(
        "Ball */ #define",
        "centre",
        tuple(texels.origin),
        8,
        variant,
        parsed,  # type: ignore[arg-type]
        "fresnel_one" if parsed.glossy else None,
        None if parsed.glossy else (0.5, 0.5, 0.5),
        64,
        "-",
    )
    part = fits.clustering_part([item], "330")
    glsl = (
        "#version 330\nvec3 fresnel_one(float c) { return vec3(1.0); }\n" + part.library + part.body
    )
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.8, 0.8, (300, 3))
    n = rng.normal(size=(300, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    towards_eye = rng.normal(size=(300, 3))
    towards_eye *= np.sign(np.sum(towards_eye * n, axis=1, keepdims=True))
    towards_eye /= np.linalg.norm(towards_eye, axis=1, keepdims=True)
    gpu = clustering.run_shading(
        glsl,
        "vec4(clustering_ball_define_lobe(sf_clusters, a, b, c), 1.0)",
        texture,
        [x, n, -towards_eye],
        "t",
    )[:, :3]
    expected = clustering.shade(variant, parsed, clusters, x, n, towards_eye)
    assert np.all(np.isfinite(gpu))
    assert float(np.max(np.abs(gpu - expected))) <= SHADING * float(np.max(np.abs(expected)))
