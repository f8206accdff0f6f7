"""The shader twins of the cheap models, one function a file: GLSL (``fresnel/glsl``),
and, written natively for engines that take them, HLSL (``fresnel/hlsl``), Metal
(``fresnel/msl``) and WGSL (``fresnel/wgsl``)."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

from shadefit import glrun

__all__ = ["glsl_source", "shader_source"]


def glsl_source(functions: Sequence[str]) -> str:
    """The GLSL of ``functions`` of ``fresnel/glsl`` and everything they require, each once,
    dependencies first (resolved by :func:`glrun.glsl_library`)."""
    return glrun.glsl_library(functions, resources.files(__package__).joinpath("glsl"))


def shader_source(functions: Sequence[str], language: str) -> str:
    """:func:`glsl_source` for ``language`` (``glsl``, ``hlsl``, ``msl``, ``wgsl``)."""
    return glrun.shader_library(functions, resources.files(__package__), language)
