"""The GLSL of thesis IV (``vpl/glsl/*.glsl``, one function a file): a VPL's
unoccluded contribution and the shadow-ray test."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources

import glrun

__all__ = ["glsl_source"]


def glsl_source(functions: Sequence[str]) -> str:
    """The GLSL of ``functions`` of ``vpl/glsl`` and everything they require, each once,
    dependencies first (resolved by :func:`glrun.glsl_library`)."""
    return glrun.glsl_library(functions, resources.files(__package__).joinpath("glsl"))
