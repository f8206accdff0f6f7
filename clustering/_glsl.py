"""The GLSL twins of the clustering (``clustering/glsl/*.glsl``, one function a file):
the reduction, the four solid-angle variants and the three lobes."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

from shadefit import glrun

from ._lobes import Lobe

__all__ = ["glsl_source", "lobe_function", "shader_source", "variant_function"]


def glsl_source(functions: Sequence[str]) -> str:
    """The GLSL of ``functions`` of ``clustering/glsl`` and everything they require, each
    once, dependencies first (resolved by :func:`glrun.glsl_library`)."""
    return glrun.glsl_library(functions, resources.files(__package__).joinpath("glsl"))


def variant_function(variant: str) -> str:
    """``sf_cluster_oriented``: a variant's ``vec4 (sampler2D, int side, int k, vec3 x,
    vec3 origin)`` function (direction from x, solid angle from x)."""
    return f"sf_cluster_{variant}"


def lobe_function(lobe: Lobe) -> str:
    """``sf_lobe_ggx``: a lobe's ``vec2 (vec3 n, vec3 v, vec3 l, float omega[, float
    parameter])`` function (weight, the cosine Fresnel is evaluated at)."""
    return f"sf_lobe_{lobe.kind}"


def shader_source(functions: Sequence[str], language: str) -> str:
    """:func:`glsl_source` for ``language`` (``glsl``, ``hlsl``, ``msl``, ``wgsl``): the
    native twins in ``clustering/hlsl``, ``clustering/msl``, ``clustering/wgsl``."""
    return glrun.shader_library(functions, resources.files(__package__), language)
