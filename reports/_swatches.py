"""Sphere swatches (issue 5): a sphere of the metal rendered on the GPU with the emitted
shader, next to the same sphere with the exact spectral reflectance.

An orthographic camera looks down −z at a unit sphere. At each pixel the fragment
shader computes the normal N, ``cos θ = N·V`` and the mirror direction
``R = 2(N·V)N − V``, and returns the emitted ``fresnel_<metal>(cos θ)`` with cos θ in
alpha (pass 1) and the radiance of a neutral studio environment in direction R (pass 2).
The model image is ``F_model · L``; the exact one is ``F_exact(cos θ) · L`` with
``F_exact`` the spectral reference (:func:`fresnel.rgb_reflectance`) at the very cos θ the
GPU used. The environment is grey, so every hue in the swatch is the metal's Fresnel
colour; its brightness varies with direction so that the rim (grazing incidence), where
the models differ most, is visible. Each image is rendered at ``SUPERSAMPLE``² samples per
pixel and averaged in linear RGB.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun
from shadefit.fits import glsl_identifier
from shadefit.fresnel import ColourSettings, Metal, delta_e_2000, rgb_reflectance

__all__ = ["SWATCH_PIXELS", "Swatch", "render_swatch"]

#: Output size of a swatch (pixels per side) and supersampling per axis.
SWATCH_PIXELS = 160
SUPERSAMPLE = 2

_MAIN = """
in vec2 uv;
out vec4 colour;
uniform int mode;

// A neutral studio: a bright sky dome over a darker floor, and a soft key light.
vec3 environment(vec3 d) {
    vec3 sky = mix(vec3(0.62), vec3(0.95), clamp(d.y, 0.0, 1.0));
    vec3 floor_ = mix(vec3(0.30), vec3(0.08), clamp(-d.y * 2.0, 0.0, 1.0));
    vec3 base = d.y >= 0.0 ? sky : floor_;
    float key = max(dot(d, normalize(vec3(-0.55, 0.55, 0.62))), 0.0);
    return base + vec3(0.6) * pow(key, 24.0);
}

void main() {
    vec2 p = uv * 2.0 - 1.0;
    float r2 = dot(p, p);
    if (r2 >= 1.0) {
        colour = vec4(0.0, 0.0, 0.0, -1.0);
        return;
    }
    vec3 n = vec3(p, sqrt(1.0 - r2));
    float cos_theta = clamp(n.z, 0.0, 1.0);
    vec3 r = 2.0 * cos_theta * n - vec3(0.0, 0.0, 1.0);
    if (mode == 0) {
        colour = vec4(FRESNEL(cos_theta), cos_theta);
    } else {
        colour = vec4(environment(r), 1.0);
    }
}
"""


@dataclass(frozen=True, eq=False)
class Swatch:
    """Linear RGB images ``(h, w, 3)``, row 0 at the top, and the per-pixel CIEDE2000 of
    the model's reflectance against the exact one (NaN outside the sphere)."""

    model: NDArray[np.float64]
    exact: NDArray[np.float64]
    delta_e: NDArray[np.float64]
    inside: NDArray[np.bool_]

    @property
    def delta_e_max(self) -> float:
        return float(np.max(self.delta_e[self.inside]))

    @property
    def delta_e_mean(self) -> float:
        return float(np.mean(self.delta_e[self.inside]))


def _downsample(image: NDArray[np.float64], factor: int) -> NDArray[np.float64]:
    h, w = image.shape[0] // factor, image.shape[1] // factor
    return image.reshape(h, factor, w, factor, *image.shape[2:]).mean(axis=(1, 3))


def render_swatch(
    library: str,
    function: str,
    metal: Metal,
    settings: ColourSettings,
    pixels: int = SWATCH_PIXELS,
) -> Swatch:
    """Render the sphere with ``function`` (a ``vec3 f(float)`` of the GLSL ``library``)
    and with the exact reflectance of ``metal`` (see module)."""
    if glsl_identifier(function) != function:
        raise ValueError(f"`function` must be a GLSL identifier; got {function!r}")
    size = pixels * SUPERSAMPLE
    source = library + f"\n#define FRESNEL {function}\n" + _MAIN
    passes = [_pass(source, size, mode, f"swatch_{function}_{mode}") for mode in (0, 1)]
    fresnel_gpu, cos_theta = passes[0][..., :3], passes[0][..., 3]
    light = passes[1][..., :3]
    inside = cos_theta >= 0.0
    exact = np.zeros_like(fresnel_gpu)
    exact[inside] = rgb_reflectance(metal.constants, cos_theta[inside], settings)
    model_image = np.where(inside[..., None], fresnel_gpu * light, 0.0)
    exact_image = np.where(inside[..., None], exact * light, 0.0)
    coverage = _downsample(inside.astype(np.float64), SUPERSAMPLE)
    fine_delta = np.zeros(cos_theta.shape)
    fine_delta[inside] = delta_e_2000(fresnel_gpu[inside], exact[inside], settings)
    # ΔE per output pixel: the worst of its samples that fall on the sphere.
    blocks = np.where(inside, fine_delta, -np.inf).reshape(pixels, SUPERSAMPLE, pixels, SUPERSAMPLE)
    delta = blocks.max(axis=(1, 3))
    covered = coverage > 0
    delta[~covered] = np.nan
    return Swatch(
        _downsample(model_image, SUPERSAMPLE),
        _downsample(exact_image, SUPERSAMPLE),
        delta,
        covered,
    )


def _pass(source: str, size: int, mode: int, name: str) -> NDArray[np.float64]:
    """One pass of the swatch shader as float64, row 0 at the top."""
    image = glrun.render_fullscreen(source, (size, size), {"mode": mode}, name=name)
    return np.asarray(image[::-1], dtype=np.float64)
