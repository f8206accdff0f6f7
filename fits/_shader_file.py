"""The one shader file of a run: every effect's part, behind one version line and one
provenance header (DESIGN.md "Outputs").

An effect gives a :class:`ShaderPart`: a title for the header, its header lines (what was
fitted, from which data, with which errors), its generic library functions and its body
(constants and per-item functions). :func:`assemble_glsl` writes them in order; every
line of the header goes through :func:`~fits._glsl_text.comment`, so no text from a data
file can leave the comment.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from shadefit.fresnel import ColourSettings, unknown_name
from shadefit.glrun import es_header, merge_libraries

from ._glsl_text import comment

__all__ = [
    "GLSL_TARGETS",
    "TARGET_NAMES",
    "ShaderPart",
    "assemble_glsl",
    "assemble_shader",
    "version_line",
]

#: How the header names each language's target.
TARGET_NAMES = {
    "hlsl": "HLSL (Shader Model 5.0 and later; checked through glslang's HLSL front end)",
    "msl": "Metal Shading Language 2 (checked as C++ on the CPU)",
    "wgsl": "WGSL (WebGPU; validated by naga)",
}

#: GLSL targets (data.options.GLSL_VERSIONS, a test holds them equal): the version line.
GLSL_TARGETS: dict[str, str] = {
    "330": "#version 330 core",
    "300es": "#version 300 es",
    "450": "#version 450 core",
}


@dataclass(frozen=True)
class ShaderPart:
    """One effect's share of the shader file."""

    title: str  # "Fresnel approximations for metals (thesis result I)"
    header: tuple[str, ...]  # plain text lines, escaped when written
    library: str  # the generic GLSL functions it calls, resolved
    body: str  # constants and functions


def version_line(target: str) -> str:
    if target not in GLSL_TARGETS:
        raise unknown_name("GLSL target", target, GLSL_TARGETS)
    return GLSL_TARGETS[target]


def _header(
    parts: Sequence[ShaderPart], version: str, command: str, settings: ColourSettings, target: str
) -> list[str]:
    """The provenance header's comment lines (every line escaped)."""
    if not parts:
        raise ValueError("nothing to emit: no shader parts")
    colour = settings.describe()
    header = [
        f"shadefit {version}: {'; '.join(p.title for p in parts)}.",
        "Generated; do not edit. Regenerate with the command below.",
        f"command: {command}",
        f"target: {target}; colour: "
        f"{colour['space_name']}, illuminant {colour['illuminant']}, {colour['observer']}, "
        f"{colour['wavelengths_nm']}, {colour['normalisation']}",
        *(text for part in parts for text in part.header),
    ]
    return [f"// {comment(text)}".rstrip() for text in header]


def assemble_glsl(
    parts: Sequence[ShaderPart],
    *,
    version: str,
    command: str,
    settings: ColourSettings,
    target: str,
    with_version: bool = True,
) -> str:
    """The shader file: ``#version`` (and ES precision) unless ``with_version`` is False,
    the provenance header, then each part's library and body."""
    line = version_line(target)
    out = [line] if with_version else []
    out += _header(parts, version, command, settings, line.removeprefix("#version "))
    if with_version and len(es_header(line)) > 1:
        out += ["", *es_header(line)[1:]]
    for part in parts:
        out += ["", part.library.rstrip("\n"), *([part.body.rstrip("\n")] if part.body else [])]
    return "\n".join(out) + "\n"


def assemble_shader(
    parts: Sequence[ShaderPart],
    *,
    version: str,
    command: str,
    settings: ColourSettings,
    target: str,
    with_version: bool = True,
) -> str:
    """The shader file for any target of :data:`fits.SHADER_TARGETS` (the old GLSL
    spelling too): :func:`assemble_glsl` for GLSL, else the same header and the parts
    (written in that language) behind the language's prologue (Metal's include)."""
    from ._languages import target_language

    language, glsl = target_language(target)
    if glsl is not None:
        return assemble_glsl(
            parts,
            version=version,
            command=command,
            settings=settings,
            target=glsl,
            with_version=with_version,
        )
    out = _header(parts, version, command, settings, TARGET_NAMES[language.name])
    if with_version and language.prologue:
        out += ["", *language.prologue]
    libraries = merge_libraries([part.library for part in parts])  # WGSL: each function once
    for part, library in zip(parts, libraries, strict=True):
        out += ["", library.rstrip("\n"), *([part.body.rstrip("\n")] if part.body else [])]
    return "\n".join(out) + "\n"
