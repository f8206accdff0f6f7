"""The clustering effect's share of a shader file (thesis III, DESIGN.md "Outputs"):
the library functions of the chosen variants and lobes and, per receiver, its
constants and two functions a renderer calls with the receiver's cluster texture (the
``(3M, 6M)`` float texture of :func:`clustering.clusters_texture`, reduced from the cube
map at the reference point by ``sf_cluster_reduce``, filtered nearest):

- ``vec3 clustering_<name>_lobe(sampler2D clusters, vec3 position, vec3 normal, vec3 view)``:
  the sum without the material: the irradiance (diffuse) or the glossy lobe's reflected
  radiance with Fresnel 1;
- ``vec3 clustering_<name>(...)``: the reflected radiance, ``albedo/π`` times the
  irradiance, or every cluster's term times the material's Fresnel function of the same
  file (``fresnel_<metal>``, thesis I) at its cosine.

Positions are world coordinates; ``view`` runs from the eye to ``position``. In HLSL,
Metal and WGSL the cluster texture is a 2-D texture read by texel (``Texture2D<float4>``,
``texture2d<float>``, ``texture_2d<f32>``), the rest alike (:mod:`fits._languages`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shadefit import clustering

from ._glsl_text import comment, glsl_float, glsl_identifier, glsl_int
from ._languages import Language, target_language
from ._shader_file import ShaderPart, version_line

__all__ = ["EmittedReceiver", "clustering_part"]


@dataclass(frozen=True)
class EmittedReceiver:
    """A receiver and what was chosen for it."""

    name: str  # the scene's shape name
    point: str  # its reference point
    probe: tuple[float, float, float]
    side: int  # clusters a face side
    variant: str
    lobe: clustering.Lobe
    fresnel: str | None  # glossy: the Fresnel function it multiplies by, e.g. fresnel_cu
    albedo: tuple[float, float, float] | None  # diffuse: its albedo
    cube_size: int
    errors: str  # one line: the measured errors of the choice

    @property
    def identifier(self) -> str:
        return glsl_identifier(self.name)


_SHADING = [("sampler2D", "clusters"), *(("vec3", n) for n in ("position", "normal", "view"))]


def _loop(
    item: EmittedReceiver, prefix: str, name: str, fresnel: str | None, language: Language
) -> list[str]:
    lobe = clustering.lobe_function(item.lobe)
    parameter = (
        ""
        if item.lobe.kind == "diffuse"
        else f", {glsl_float(item.lobe.parameter)}, {prefix}_SPREAD"
    )
    term = "w.x * radiance" + (f" * {fresnel}(w.y)" if fresnel else "")
    zero = f"{language.type_name('vec3')}(0.0)"
    return [
        language.signature("vec3", name, _SHADING),
        "    " + language.local("vec3", "n", "normalize(normal)"),
        "    " + language.local("vec3", "v", "-normalize(view)"),
        "    " + language.local("vec3", "sum", zero, mutable=True),
        "    " + language.count_loop("k", f"6 * {prefix}_SIDE * {prefix}_SIDE"),
        "        "
        + language.local(
            "vec4",
            "light",
            f"{clustering.variant_function(item.variant)}(clusters, "
            f"{prefix}_SIDE, k, position, {prefix}_PROBE)",
        ),
        "        " + language.local("vec2", "w", f"{lobe}(n, v, light.xyz, light.w{parameter})"),
        "        "
        + language.local(
            "vec3", "radiance", f"sf_cluster_fetch(clusters, {prefix}_SIDE, k, 0).rgb"
        ),
        f"        sum += {term};",
        "    }",
        "    return sum;",
        "}",
    ]


def clustering_part(receivers: Sequence[EmittedReceiver], target: str) -> ShaderPart:
    """The constants and functions of every receiver, and the library they call, in the
    language of ``target`` (a GLSL version, ``hlsl``, ``msl`` or ``wgsl``)."""
    language, glsl = target_language(target)
    if glsl is not None:
        version_line(glsl)
    if not receivers:
        raise ValueError("nothing to emit: no receivers")
    identifiers = [r.identifier for r in receivers]
    if len(set(identifiers)) != len(identifiers):
        raise ValueError(f"receivers share a GLSL name: {identifiers}")
    header = [
        "Glossy and diffuse reflections from clustered localized cube maps: the cluster "
        "texture (3M x 6M RGBA float, nearest) is sf_cluster_reduce of the cube map at the "
        "reference point (radiance, world point, normal)."
    ]
    body: list[str] = []
    functions: list[str] = ["sf_cluster_reduce", "sf_cluster_fetch"]
    for item in receivers:
        if item.variant not in clustering.VARIANTS:
            raise ValueError(f"unknown variant {item.variant!r}")
        clustering.check_side(item.side, item.cube_size)
        if item.lobe.glossy:
            if item.fresnel is None or glsl_identifier(item.fresnel) != item.fresnel:
                raise ValueError(
                    f"a glossy receiver needs a GLSL Fresnel function, got {item.fresnel!r}"
                )
        elif item.albedo is None or not all(0 <= a <= 1 for a in item.albedo):
            raise ValueError(f"a diffuse receiver needs an albedo in [0, 1], got {item.albedo!r}")
        prefix = f"SF_{item.identifier.upper()}"
        name = f"clustering_{item.identifier}"
        header.append(
            f"{item.name}: {item.variant}, {item.side}x{item.side} clusters a face "
            f"({clustering.cluster_count(item.side)} lights), {item.lobe.name}, from point "
            f"{item.point} (cube map 6 x {item.cube_size}^2); {item.errors}"
        )
        body += [
            "",
            f"// {comment(item.name)}: {item.variant}, {item.lobe.name}, reference point "
            f"{comment(item.point)}",
            language.constant(f"{prefix}_PROBE", np.asarray(item.probe)),
            language.scalar("int", f"{prefix}_SIDE", glsl_int(item.side)),
            *(
                [
                    language.scalar(
                        "float", f"{prefix}_SPREAD", glsl_float(clustering.spread(item.side))
                    )
                    + "  // the glossy lobe is widened for lights this large (sr)"
                ]
                if item.lobe.glossy
                else []
            ),
            *_loop(item, prefix, f"{name}_lobe", None, language),
        ]
        if item.lobe.glossy:
            body += _loop(item, prefix, name, item.fresnel, language)
        else:
            assert item.albedo is not None
            scale = np.asarray(item.albedo) / math.pi
            body += language.define(
                "vec3",
                name,
                _SHADING,
                f"{language.vector(scale, False)} * {name}_lobe(clusters, position, normal, view)",
            )
        for function in (
            clustering.variant_function(item.variant),
            clustering.lobe_function(item.lobe),
        ):
            if function not in functions:
                functions.append(function)
    return ShaderPart(
        title="glossy and diffuse reflections from clustered cube maps (thesis result III)",
        header=tuple(header),
        library=clustering.shader_source(functions, language.name),
        body="\n".join(body),
    )
