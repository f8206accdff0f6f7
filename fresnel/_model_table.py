"""The one table of Fresnel models (thesis result I): name → JAX function, parameters,
GLSL twin and static cost. Everything that takes a model name goes through :func:`model`.

The static cost counts the component operations of the GLSL function as written
(``fresnel/glsl/*.glsl``), per call (three channels), in three classes: arithmetic
(add, multiply, compare, select, clamp, min/max), division, and transcendental
(``exp2``, ``log2``, ``sqrt``). It is a deterministic, hand-made count for ranking; the
GPU runner measures SPIR-V instruction counts and timings. ``lazanyi_int`` is counted
with its exponents folded to constants (five scalar squarings and up to six vector
multiplies), which is what a compiler does with the per-metal constants.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import resources

import jax
import numpy as np
from jax import Array

from . import _models
from ._errors import unknown_name

__all__ = ["MODELS", "Model", "StaticCost", "glsl_source", "model"]

#: Relative throughput of the operation classes in :attr:`StaticCost.weighted`: GPUs
#: issue transcendentals (and the reciprocal of a division) at a quarter of the
#: arithmetic rate or less (NVIDIA's SFU; AMD RDNA's transcendental unit).
DIVISION_WEIGHT = 4
TRANSCENDENTAL_WEIGHT = 4


@dataclass(frozen=True)
class StaticCost:
    """Component operations of one call (see the module docstring)."""

    arithmetic: int
    division: int
    transcendental: int

    @property
    def weighted(self) -> int:
        """One number to rank by: arithmetic plus weighted division and transcendentals."""
        return (
            self.arithmetic
            + DIVISION_WEIGHT * self.division
            + TRANSCENDENTAL_WEIGHT * self.transcendental
        )


@dataclass(frozen=True)
class Model:
    """A cheap Fresnel model: ``evaluate(cos_theta, **params)`` with per-channel params."""

    name: str
    parameters: tuple[str, ...]  # per-channel, in the order of the GLSL arguments
    integer_parameters: frozenset[str]
    function: Callable[..., Array]
    glsl_function: str
    cost: StaticCost
    summary: str

    def evaluate(self, cos_theta: np.ndarray, params: Mapping[str, np.ndarray]) -> Array:
        """The model at each ``cos_theta`` (any shape) for each channel (last axis)."""
        missing = [p for p in self.parameters if p not in params]
        if missing:
            raise ValueError(f"model {self.name!r} needs parameter(s) {', '.join(missing)}")
        c = np.asarray(cos_theta)[..., None]
        return _compiled(self.function)(c, *(params[p] for p in self.parameters))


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
            _models.schlick,
            "sf_schlick",
            StaticCost(14, 0, 0),
            "F0 + (1 − F0)(1 − c)^5, F0 exact at normal incidence",
        ),
        Model(
            "f82",
            ("f0", "a"),
            frozenset(),
            _models.f82,
            "sf_f82",
            StaticCost(26, 0, 0),
            "Schlick − a·c·(1 − c)^6, exact at c = 1/7 (OpenPBR's F82-tint)",
        ),
        Model(
            "lazanyi_int",
            ("f0", "a", "alpha"),
            frozenset({"alpha"}),
            _models.lazanyi_int,
            "sf_lazanyi_int",
            StaticCost(48, 0, 0),
            "Schlick − a·c·(1 − c)^α, whole α per channel (no pow)",
        ),
        Model(
            "lazanyi",
            ("f0", "a", "alpha"),
            frozenset(),
            _models.lazanyi,
            "sf_lazanyi",
            StaticCost(33, 0, 4),
            "Schlick − a·c·(1 − c)^α, real α per channel (thesis I)",
        ),
        Model(
            "exact_rgb",
            ("n", "k"),
            frozenset(),
            _models.exact_rgb,
            "sf_exact_rgb",
            StaticCost(175, 9, 6),
            "exact Fresnel with one fitted (n, k) per channel",
        ),
        Model(
            "gulbrandsen",
            ("r", "g"),
            frozenset(),
            _models.gulbrandsen,
            "sf_gulbrandsen",
            StaticCost(223, 18, 12),
            "Gulbrandsen 2014: reflectivity r and edge tint g to (n, k), exact Fresnel",
        ),
    )
}


def model(name: str) -> Model:
    """The model called ``name``; an unknown name lists the valid ones."""
    try:
        return MODELS[name]
    except KeyError:
        raise unknown_name("model", name, MODELS) from None


_REQUIRES = "// requires:"


def _read(function: str) -> str:
    if not function.replace("_", "").isalnum() or not function.islower():
        raise ValueError(f"not a GLSL function name of fresnel/glsl: {function!r}")
    path = resources.files(__package__).joinpath("glsl", f"{function}.glsl")
    return path.read_text(encoding="utf-8")


def glsl_source(functions: list[str] | tuple[str, ...]) -> str:
    """The GLSL of ``functions`` and everything they require, each once, dependencies
    first (``// requires:`` lines of ``fresnel/glsl/*.glsl``)."""
    ordered: list[str] = []
    texts: dict[str, str] = {}

    def visit(name: str, stack: tuple[str, ...]) -> None:
        if name in ordered:
            return
        if name in stack:
            raise ValueError(f"fresnel/glsl: cyclic requirement {' -> '.join((*stack, name))}")
        text = _read(name)
        for line in text.splitlines():
            if line.startswith(_REQUIRES):
                for dependency in line[len(_REQUIRES) :].split(","):
                    visit(dependency.strip(), (*stack, name))
        texts[name] = "\n".join(
            line for line in text.splitlines() if not line.startswith(_REQUIRES)
        )
        ordered.append(name)

    for function in functions:
        visit(function, ())
    return "\n\n".join(texts[name].strip("\n") for name in ordered) + "\n"
