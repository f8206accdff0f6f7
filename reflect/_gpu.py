"""Running an emitted reflection function on the GPU over sample rays
(:func:`glrun.render_samples`), the cube map bound as the ``samplerCube``
``sf_environment`` (nearest texel, as the JAX mirror reads it).

The call is the shader file's own function, so what runs is what a user pastes: e.g.
``reflect_gold_ball_lookup(sf_environment, a, b)`` (a = world position, b = direction)
or ``reflect_gold_ball(sf_environment, a, b, c)`` (position, normal, view direction).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun

from ._environment import CubeMap

__all__ = ["run_reflection"]


def run_reflection(
    glsl: str, call: str, cube: CubeMap, inputs: Sequence[NDArray[np.float64]], name: str
) -> NDArray[np.float32]:
    """``call`` (a GLSL ``vec4`` expression of ``a``, ``b``, ``c`` and ``sf_environment``)
    evaluated for every sample of ``inputs`` (one to three ``(N, 3)`` arrays) on the GPU,
    with the shader file ``glsl`` (its ``#version`` line kept); ``(N, 4)`` float32."""
    if len(inputs) > 3:
        raise ValueError(f"one to three inputs, got {len(inputs)}")
    return glrun.render_samples(
        glsl,
        call,
        inputs,
        cubes={"sf_environment": np.asarray(cube.rgba, np.float32)},
        name=name,
    )
