"""The GLSL twins of the cheap models (``fresnel/glsl/*.glsl``, one function a file)."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

import glrun

__all__ = ["glsl_source"]


def glsl_source(functions: Sequence[str]) -> str:
    """The GLSL of ``functions`` of ``fresnel/glsl`` and everything they require, each once,
    dependencies first (resolved by :func:`glrun.glsl_library`)."""
    return glrun.glsl_library(functions, resources.files(__package__).joinpath("glsl"))
