"""The shading languages shadefit emits (issue "Shader targets beyond GLSL"): GLSL at
three versions, HLSL, Metal and WGSL. Each language's generic functions are written
natively beside the GLSL (``fresnel/hlsl``, ``fresnel/msl``, ``fresnel/wgsl``: the
models are a few lines each, and a native twin keeps the comments, the names and the
shortest exact float32 literals that an engine programmer would paste; cross-compiled
SPIR-V loses all three). What is generated per scene (constants and ``fresnel_<metal>``
functions) is written here from the same values for every language.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shadefit.fresnel import unknown_name

from ._glsl_text import glsl_float, glsl_int

__all__ = ["LANGUAGES", "SHADER_TARGETS", "Language", "parse_target", "target_language"]

#: Every target: the GLSL versions and the other languages.
SHADER_TARGETS = ("glsl330", "glsl300es", "glsl450", "hlsl", "msl", "wgsl")
#: The old spelling of the GLSL targets (``--glsl 330``, a scene's ``glsl = "330"``).
_GLSL_SPELLING = {"330": "glsl330", "300es": "glsl300es", "450": "glsl450"}


@dataclass(frozen=True)
class Language:
    """How a language writes what shadefit generates."""

    name: str  # glsl, hlsl, msl, wgsl
    suffix: str  # the file suffix an engine expects
    float3: str
    int3: str
    float_: str
    prologue: tuple[str, ...]  # after the header: includes and namespaces

    def vector(self, values: np.ndarray, integer: bool) -> str:
        """A constant three-vector literal, exact in float32 (or int)."""
        kind = self.int3 if integer else self.float3
        parts = [glsl_int(v) for v in values] if integer else [glsl_float(v) for v in values]
        return f"{kind}({', '.join(parts)})"

    def constant(self, name: str, values: np.ndarray, integer: bool = False) -> str:
        """A three-vector constant (``const vec3 SF_AU_F0 = vec3(...);``)."""
        kind = self.int3 if integer else self.float3
        return self._declare(kind, name, self.vector(values, integer))

    def _declare(self, kind: str, name: str, literal: str) -> str:
        if self.name == "hlsl":
            return f"static const {kind} {name} = {literal};"
        if self.name == "msl":
            return f"constant {kind} {name} = {literal};"
        if self.name == "wgsl":
            return f"const {name}: {kind} = {literal};"
        return f"const {kind} {name} = {literal};"

    def type_name(self, glsl: str) -> str:
        """A GLSL type's name in this language (``vec3`` → ``float3``)."""
        if self.name == "glsl":
            return glsl
        if glsl in _TEXTURES:
            return _TEXTURES[glsl][self.name]
        if self.name == "wgsl":
            names = {"float": "f32", "int": "i32", "bool": "bool"}
            return names.get(glsl) or f"vec{glsl[-1]}<{'i32' if glsl[0] == 'i' else 'f32'}>"
        names = {"float": "float", "int": "int", "bool": "bool"}
        return names.get(glsl) or f"{'int' if glsl[0] == 'i' else 'float'}{glsl[-1]}"

    def parameters(self, parameters: Sequence[tuple[str, str]]) -> str:
        """A parameter list of GLSL-typed ``(type, name)``; outside GLSL a cube map is a
        texture and its sampler, ``name`` and ``name_sampler``."""
        out = []
        for kind, name in parameters:
            pairs = [(kind, name)]
            if kind == "samplerCube" and self.name != "glsl":
                pairs.append(("sampler", f"{name}_sampler"))
            for t, n in pairs:
                out.append(
                    f"{n}: {self.type_name(t)}"
                    if self.name == "wgsl"
                    else f"{self.type_name(t)} {n}"
                )
        return ", ".join(out)

    def texture_argument(self, name: str, cube: bool) -> str:
        """A texture passed on: ``name`` (and outside GLSL a cube map's sampler)."""
        return f"{name}, {name}_sampler" if cube and self.name != "glsl" else name

    def sample_cube(self, texture: str, direction: str) -> str:
        """The cube map's texel in ``direction`` at level 0 (nearest, by the sampler)."""
        if self.name == "hlsl":
            return f"{texture}.SampleLevel({texture}_sampler, {direction}, 0.0)"
        if self.name == "msl":
            return f"{texture}.sample({texture}_sampler, {direction}, level(0.0))"
        if self.name == "wgsl":
            return f"textureSampleLevel({texture}, {texture}_sampler, {direction}, 0.0)"
        return f"textureLod({texture}, {direction}, 0.0)"

    def local(self, glsl_type: str, name: str, expression: str, mutable: bool = False) -> str:
        """A local variable (``vec3 sum = ...;``, WGSL ``let`` or ``var``)."""
        if self.name == "wgsl":
            return f"{'var' if mutable else 'let'} {name} = {expression};"
        return f"{self.type_name(glsl_type)} {name} = {expression};"

    def count_loop(self, name: str, bound: str) -> str:
        """The head of ``for name in 0 .. bound - 1`` (an int counter)."""
        if self.name == "wgsl":
            return f"for (var {name}: i32 = 0; {name} < {bound}; {name}++) {{"
        return f"for (int {name} = 0; {name} < {bound}; ++{name}) {{"

    def signature(self, returns: str, name: str, parameters: Sequence[tuple[str, str]]) -> str:
        """A function's head, through ``{``, of GLSL-typed parameters."""
        if self.name == "wgsl":
            return f"fn {name}({self.parameters(parameters)}) -> {self.type_name(returns)} {{"
        return f"{self.type_name(returns)} {name}({self.parameters(parameters)}) {{"

    def scalar(self, glsl_type: str, name: str, literal: str) -> str:
        """A scalar constant (``const float SF_VPL_TAU = 0.02;``)."""
        return self._declare(self.type_name(glsl_type), name, literal)

    def define(
        self, returns: str, name: str, parameters: Sequence[tuple[str, str]], expression: str
    ) -> list[str]:
        """A function of GLSL-typed ``parameters`` ``(type, name)`` that returns
        ``expression`` (a call, the same in every language)."""
        return [self.signature(returns, name, parameters), f"    return {expression};", "}"]

    def function(self, name: str, argument: str, expression: str) -> list[str]:
        """``float3 name(float argument) { return expression; }`` in this language."""
        return self.define("vec3", name, [("float", argument)], expression)


#: The GLSL sampler types and the sampler in each other language.
_TEXTURES = {
    "sampler2D": {
        "hlsl": "Texture2D<float4>",
        "msl": "texture2d<float>",
        "wgsl": "texture_2d<f32>",
    },
    "samplerCube": {
        "hlsl": "TextureCube<float4>",
        "msl": "texturecube<float>",
        "wgsl": "texture_cube<f32>",
    },
    "sampler": {"hlsl": "SamplerState", "msl": "sampler", "wgsl": "sampler"},
}

LANGUAGES: dict[str, Language] = {
    "glsl": Language("glsl", ".glsl", "vec3", "ivec3", "float", ()),
    "hlsl": Language("hlsl", ".hlsl", "float3", "int3", "float", ()),
    "msl": Language(
        "msl",
        ".metal",
        "float3",
        "int3",
        "float",
        ("#include <metal_stdlib>", "using namespace metal;"),
    ),
    "wgsl": Language("wgsl", ".wgsl", "vec3<f32>", "vec3<i32>", "f32", ()),
}


def parse_target(text: str) -> str:
    """A target of :data:`SHADER_TARGETS`, the old GLSL spelling (``330``) accepted."""
    target = _GLSL_SPELLING.get(text, text)
    if target not in SHADER_TARGETS:
        raise unknown_name("shader target", text, [*SHADER_TARGETS, *_GLSL_SPELLING])
    return target


def target_language(target: str) -> tuple[Language, str | None]:
    """The language of ``target`` and, for GLSL, its version (``330``)."""
    target = parse_target(target)
    if target.startswith("glsl"):
        return LANGUAGES["glsl"], target.removeprefix("glsl")
    return LANGUAGES[target], None


def describe(targets: Sequence[str]) -> str:
    return ", ".join(parse_target(t) for t in targets)
