"""The GLSL twins of the lookups (``reflect/glsl/*.glsl``, one function a file)."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

from shadefit import glrun

from ._methods import Method

__all__ = ["glsl_source", "method_call", "method_function", "shader_source"]


def glsl_source(functions: Sequence[str]) -> str:
    """The GLSL of ``functions`` of ``reflect/glsl`` and everything they require, each
    once, dependencies first (resolved by :func:`glrun.glsl_library`)."""
    return glrun.glsl_library(functions, resources.files(__package__).joinpath("glsl"))


def method_function(name: str) -> str:
    """``sf_reflect_fixed_point``: the library function of a method."""
    return f"sf_reflect_{name}"


def method_call(
    method: Method, x: str, r: str, low: str, high: str, environment: str = "environment"
) -> str:
    """The GLSL call of ``method``'s lookup (a ``vec4``: direction, fallback code) with
    the GLSL expressions ``x`` (position from the reference point), ``r`` (unit
    direction) and the box corners ``low``, ``high``; the cube map is the sampler
    ``environment`` (not passed to the methods that read none)."""
    function = method_function(method.name)
    if method.name == "classical":
        return f"{function}({x}, {r})"
    if method.name == "box":
        return f"{function}({x}, {r}, {low}, {high})"
    if method.name == "robust":
        return (
            f"{function}({environment}, {x}, {r}, {low}, {high}, {method.steps}, "
            f"{method.iterations})"
        )
    return f"{function}({environment}, {x}, {r}, {method.iterations})"


def shader_source(functions: Sequence[str], language: str) -> str:
    """:func:`glsl_source` for ``language`` (``glsl``, ``hlsl``, ``msl``, ``wgsl``): the
    native twins in ``reflect/hlsl``, ``reflect/msl``, ``reflect/wgsl``."""
    return glrun.shader_library(functions, resources.files(__package__), language)
