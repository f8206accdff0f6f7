"""The one table of Fresnel models (thesis result I): each model is one record holding
its JAX function and GLSL twin (from :mod:`fresnel`), its fitter, the names of its
shader constants, its plot colour, and its static cost, measured from the SPIR-V its
GLSL compiles to. Everything that takes a model name goes through :func:`model`; a new
model is one more record here (and its JAX function and ``.glsl`` file in ``fresnel``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from shadefit import fresnel, glrun

from ._fitters import (
    Fitter,
    fit_exact_rgb,
    fit_f82,
    fit_gulbrandsen,
    fit_lazanyi,
    fit_lazanyi_int,
    fit_schlick,
)

__all__ = ["MODELS", "EmittedFresnel", "Model", "model", "model_cost"]

#: The GLSL version the static cost of a model is measured on.
COST_GLSL = "#version 450 core"
#: The fixed argument of a model's generic function when its cost is measured: a uniform
#: per parameter, so that no constant folds away (a material's folded cost is the run's).
_COST_ARGUMENT = "sf_{name}"


@dataclass(frozen=True)
class Model:
    """A cheap Fresnel model: ``evaluate(cos_theta, params)`` with per-channel params."""

    name: str
    parameters: tuple[str, ...]  # per channel, in the order of the GLSL arguments
    integer_parameters: frozenset[str]
    function: Callable[..., Array]
    glsl_function: str  # in fresnel/glsl/<glsl_function>.glsl
    constants: Mapping[str, str]  # parameter → constant suffix: SF_AU_<suffix>
    fitter: Fitter
    colour: str  # in every figure
    summary: str

    def evaluate(self, cos_theta: np.ndarray, params: Mapping[str, np.ndarray]) -> Array:
        """The model at each ``cos_theta`` (any shape) for each channel (last axis)."""
        missing = [p for p in self.parameters if p not in params]
        if missing:
            raise ValueError(f"model {self.name!r} needs parameter(s) {', '.join(missing)}")
        c = np.asarray(cos_theta)[..., None]
        return _compiled(self.function)(c, *(params[p] for p in self.parameters))

    def glsl_call(self, argument: str, constants: Mapping[str, str]) -> str:
        """The GLSL call of the generic function: ``sf_f82(argument, C_F0, C_F82_A)``."""
        names = ", ".join(constants[p] for p in self.parameters)
        return f"{self.glsl_function}({argument}, {names})"


@functools.cache
def _compiled(function: Callable[..., Array]) -> Callable[..., Array]:
    return jax.jit(function)


MODELS: dict[str, Model] = {
    m.name: m
    for m in (
        Model(
            "schlick",
            ("f0",),
            frozenset(),
            fresnel.schlick,
            "sf_schlick",
            {"f0": "F0"},
            fit_schlick,
            "#7f7f7f",
            "F0 + (1 − F0)(1 − c)^5, F0 exact at normal incidence",
        ),
        Model(
            "f82",
            ("f0", "a"),
            frozenset(),
            fresnel.f82,
            "sf_f82",
            {"f0": "F0", "a": "F82_A"},
            fit_f82,
            "#1f77b4",
            "Schlick − a·c·(1 − c)^6, exact at c = 1/7 (OpenPBR's F82-tint)",
        ),
        Model(
            "lazanyi_int",
            ("f0", "a", "alpha"),
            frozenset({"alpha"}),
            fresnel.lazanyi_int,
            "sf_lazanyi_int",
            {"f0": "F0", "a": "INT_A", "alpha": "INT_ALPHA"},
            fit_lazanyi_int,
            "#ff7f0e",
            "Schlick − a·c·(1 − c)^α, whole α per channel (no pow)",
        ),
        Model(
            "lazanyi",
            ("f0", "a", "alpha"),
            frozenset(),
            fresnel.lazanyi,
            "sf_lazanyi",
            {"f0": "F0", "a": "A", "alpha": "ALPHA"},
            fit_lazanyi,
            "#2ca02c",
            "Schlick − a·c·(1 − c)^α, real α per channel (thesis I)",
        ),
        Model(
            "exact_rgb",
            ("n", "k"),
            frozenset(),
            fresnel.exact_rgb,
            "sf_exact_rgb",
            {"n": "N", "k": "K"},
            fit_exact_rgb,
            "#9467bd",
            "exact Fresnel with one fitted (n, k) per channel",
        ),
        Model(
            "gulbrandsen",
            ("r", "g"),
            frozenset(),
            fresnel.gulbrandsen,
            "sf_gulbrandsen",
            {"r": "R", "g": "G"},
            fit_gulbrandsen,
            "#8c564b",
            "Gulbrandsen 2014: reflectivity r and edge tint g to (n, k), exact Fresnel",
        ),
    )
}


def model(name: str) -> Model:
    """The model called ``name``; an unknown name lists the valid ones."""
    try:
        return MODELS[name]
    except KeyError:
        raise fresnel.unknown_name("model", name, MODELS) from None


@jax.tree_util.register_pytree_node_class
@dataclass(frozen=True)
class EmittedFresnel:
    """An emitted ``fresnel_<material>`` as JAX evaluates it, for an effect whose shader
    calls it (refract's glass of a ``[materials]`` glass): its GLSL name, its model and
    its float32-exact parameters per channel (a memo key; a JAX pytree whose leaves are
    the parameters, so a jitted function compiles once per model, not per material).
    Called with cos θ ``(...)``, it answers ``(..., C)``.

    Examples
    --------
    >>> f0 = EmittedFresnel("fresnel_x", "schlick", (("f0", (0.04, 0.04, 0.05)),))
    >>> [round(float(v), 3) for v in f0(jnp.asarray([1.0]))[0]]
    [0.04, 0.04, 0.05]
    """

    function: str
    model: str
    params: tuple[tuple[str, tuple[float, ...]], ...]

    @classmethod
    def of(cls, function: str, fit: Any) -> EmittedFresnel:
        """From a :class:`~fits.ModelFit` (its model and float32 parameters)."""
        return cls(
            function, fit.model, tuple((k, tuple(v.tolist())) for k, v in fit.params.items())
        )

    def tree_flatten(self) -> tuple[tuple[Any, ...], tuple[str, str, tuple[str, ...]]]:
        names = tuple(name for name, _ in self.params)
        return (tuple(values for _, values in self.params),), (self.function, self.model, names)

    @classmethod
    def tree_unflatten(
        cls, aux: tuple[str, str, tuple[str, ...]], children: tuple[Any, ...]
    ) -> EmittedFresnel:
        function, name, names = aux
        return cls(function, name, tuple(zip(names, children[0], strict=True)))

    def __call__(self, cos_theta: Array) -> Array:
        spec = model(self.model)
        values = dict(self.params)
        return spec.function(
            jnp.asarray(cos_theta)[..., None], *(jnp.asarray(values[p]) for p in spec.parameters)
        )


def model_cost(name: str) -> glrun.SpirvCost:
    """The static cost of model ``name``'s GLSL function, measured from SPIR-V (after
    ``spirv-opt -O``; :func:`glrun.spirv_cost`) with every parameter a uniform, so that
    nothing folds: the generic function's cost. A material's constants fold further; the
    run measures that cost per material."""
    spec = model(name)
    arguments = {p: _COST_ARGUMENT.format(name=p) for p in spec.parameters}
    members = " ".join(
        f"{'ivec3' if p in spec.integer_parameters else 'vec3'} {arguments[p]};"
        for p in spec.parameters
    )
    library = "\n".join(
        [
            COST_GLSL,
            f"layout(set = 0, binding = 0) uniform SfParameters {{ {members} }};",
            fresnel.glsl_source([spec.glsl_function]),
        ]
    )
    return glrun.spirv_cost(library, spec.glsl_call("x", arguments), name=name)
