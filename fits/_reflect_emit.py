"""The reflection effect's share of a shader file (thesis II, DESIGN.md "Outputs"): the
library functions of the chosen lookups and, per reflector, its constants and three
functions a renderer calls with the reflector's cube map (rendered from the reference
point, radiance in RGB and the distance from the point in A, filtered nearest):

- ``vec4 reflect_<name>_lookup(samplerCube environment, vec3 position, vec3 direction)``:
  the direction from the reference point to read, and the fallback code in ``w``;
- ``vec3 reflect_<name>_radiance(...)``: the radiance read there;
- ``vec3 reflect_<name>(samplerCube environment, vec3 position, vec3 normal, vec3 view)``:
  the reflected colour, radiance times the material's Fresnel function of the same file
  (``fresnel_<metal>``, thesis I): ``view`` runs from the eye to ``position``.

Positions are world coordinates; the reference point and the room's box are constants.
In HLSL, Metal and WGSL the same functions take the cube map as a texture and its
sampler (``environment``, ``environment_sampler``), the rest alike
(:mod:`fits._languages`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shadefit import reflect

from ._glsl_text import comment, glsl_identifier
from ._languages import Language, target_language
from ._shader_file import ShaderPart, version_line

__all__ = ["EmittedReflector", "reflect_part"]


@dataclass(frozen=True)
class EmittedReflector:
    """A reflector and what was chosen for it."""

    name: str  # the scene's shape name
    point: str  # its reference point
    probe: tuple[float, float, float]
    room_min: tuple[float, float, float]
    room_max: tuple[float, float, float]
    method: reflect.Method
    fresnel: str  # the Fresnel function it multiplies by, e.g. fresnel_au
    cube_size: int
    errors: str  # one line: the measured errors of the choice

    @property
    def identifier(self) -> str:
        return glsl_identifier(self.name)


def _call(item: EmittedReflector, prefix: str, language: Language) -> str:
    return reflect.method_call(
        item.method,
        f"position - {prefix}_PROBE",
        "normalize(direction)",
        f"{prefix}_BOX_MIN",
        f"{prefix}_BOX_MAX",
        language.texture_argument("environment", cube=True),
    )


def reflect_part(reflectors: Sequence[EmittedReflector], target: str) -> ShaderPart:
    """The constants and functions of every reflector, and the library they call, in the
    language of ``target`` (a GLSL version, ``hlsl``, ``msl`` or ``wgsl``). Outside GLSL
    the cube map is a texture and its sampler (``environment``, ``environment_sampler``:
    nearest filtering)."""
    language, glsl = target_language(target)
    if glsl is not None:
        version_line(glsl)
    if not reflectors:
        raise ValueError("nothing to emit: no reflectors")
    identifiers = [r.identifier for r in reflectors]
    if len(set(identifiers)) != len(identifiers):
        raise ValueError(f"reflectors share a GLSL name: {identifiers}")
    for item in reflectors:
        if glsl_identifier(item.fresnel) != item.fresnel:
            raise ValueError(f"not a GLSL function name: {item.fresnel!r}")
    header = [
        "Reflections: distance impostors from localized cube maps (RGB radiance, A distance "
        "from the reference point; nearest filtering)."
    ]
    body: list[str] = []
    environment = language.texture_argument("environment", cube=True)
    ray = [("samplerCube", "environment"), ("vec3", "position"), ("vec3", "direction")]
    for item in reflectors:
        prefix = f"SF_{item.identifier.upper()}"
        low = [a - b for a, b in zip(item.room_min, item.probe, strict=True)]
        high = [a - b for a, b in zip(item.room_max, item.probe, strict=True)]
        header.append(
            f"{item.name}: {item.method.knob} from point {item.point} "
            f"(cube map 6 x {item.cube_size}^2); {item.errors}"
        )
        name = f"reflect_{item.identifier}"
        body += [
            "",
            f"// {comment(item.name)}: {item.method.knob}, reference point {comment(item.point)}",
            language.constant(f"{prefix}_PROBE", np.asarray(item.probe)),
        ]
        if item.method.name in ("box", "robust"):
            body += [
                language.constant(f"{prefix}_BOX_MIN", np.asarray(low))
                + "  // the room, from the probe",
                language.constant(f"{prefix}_BOX_MAX", np.asarray(high)),
            ]
        body += [
            *language.define("vec4", f"{name}_lookup", ray, _call(item, prefix, language)),
            language.signature("vec3", f"{name}_radiance", ray),
            "    "
            + language.local(
                "vec3", "towards", f"{name}_lookup({environment}, position, direction).xyz"
            ),
            f"    return {language.sample_cube('environment', 'towards')}.rgb;",
            "}",
            language.signature(
                "vec3",
                name,
                [
                    ("samplerCube", "environment"),
                    *(("vec3", n) for n in ("position", "normal", "view")),
                ],
            ),
            "    " + language.local("float", "cos_theta", "clamp(-dot(view, normal), 0.0, 1.0)"),
            "    "
            + language.local(
                "vec3",
                "radiance",
                f"{name}_radiance({environment}, position, reflect(view, normal))",
            ),
            f"    return radiance * {item.fresnel}(cos_theta);",
            "}",
        ]
    functions = []
    for item in reflectors:
        function = reflect.method_function(item.method.name)
        if function not in functions:
            functions.append(function)
    return ShaderPart(
        title="reflections from distance impostors (thesis result II)",
        header=tuple(header),
        library=reflect.shader_source(functions, language.name),
        body="\n".join(body),
    )
