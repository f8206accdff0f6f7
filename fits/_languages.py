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

from fresnel import unknown_name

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
        names = {"vec3": self.float3, "ivec3": self.int3, "float": self.float_}
        names["int"] = "i32" if self.name == "wgsl" else "int"
        names["bool"] = "bool"
        return names[glsl]

    def scalar(self, glsl_type: str, name: str, literal: str) -> str:
        """A scalar constant (``const float SF_VPL_TAU = 0.02;``)."""
        return self._declare(self.type_name(glsl_type), name, literal)

    def define(
        self, returns: str, name: str, parameters: Sequence[tuple[str, str]], expression: str
    ) -> list[str]:
        """A function of GLSL-typed ``parameters`` ``(type, name)`` that returns
        ``expression`` (a call, the same in every language)."""
        if self.name == "wgsl":
            args = ", ".join(f"{n}: {self.type_name(t)}" for t, n in parameters)
            head = f"fn {name}({args}) -> {self.type_name(returns)} {{"
        else:
            args = ", ".join(f"{self.type_name(t)} {n}" for t, n in parameters)
            head = f"{self.type_name(returns)} {name}({args}) {{"
        return [head, f"    return {expression};", "}"]

    def function(self, name: str, argument: str, expression: str) -> list[str]:
        """``float3 name(float argument) { return expression; }`` in this language."""
        if self.name == "wgsl":
            head = f"fn {name}({argument}: {self.float_}) -> {self.float3} {{"
        else:
            head = f"{self.float3} {name}({self.float_} {argument}) {{"
        return [head, f"    return {expression};", "}"]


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
