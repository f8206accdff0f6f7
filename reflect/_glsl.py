"""The GLSL twins of the lookups (``reflect/glsl/*.glsl``, one function a file)."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

import glrun

__all__ = ["glsl_source", "method_function"]


def glsl_source(functions: Sequence[str]) -> str:
    """The GLSL of ``functions`` of ``reflect/glsl`` and everything they require, each
    once, dependencies first (resolved by :func:`glrun.glsl_library`)."""
    return glrun.glsl_library(functions, resources.files(__package__).joinpath("glsl"))


def method_function(name: str) -> str:
    """``sf_reflect_fixed_point``: the library function of a method."""
    return f"sf_reflect_{name}"
