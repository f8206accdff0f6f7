"""Refraction's share of a shader file (issue 29; the method: :mod:`reflect._refract`):
the library functions it calls and, per glass shape, its constants and four functions
a renderer calls with two cube maps, both filtered nearest:

- ``glass_map``: the glass's own map, rendered from its centre: the outward normal in
  RGB, the distance from the centre in A (:func:`reflect.glass_map`);
- ``environment``: the room's map without the glass, rendered from the reference point:
  radiance in RGB, distance in A (thesis II's map).

The functions, for a glass named ``<name>``:

- ``vec4 refract_<name>_exit(samplerCube glass_map, vec3 position, vec3 direction)``:
  the exit search (``position`` relative to the glass's centre): the exit's direction
  from the centre and the fallback code in ``w``;
- ``vec4 refract_<name>_lookup(samplerCube environment, vec3 position, vec3 direction)``:
  the room's lookup from ``position`` (world) along ``direction``;
- ``vec4 refract_<name>_ray(glass_map, environment, vec3 position, vec3 normal, vec3 view,
  vec3 channel)``: one channel's transmitted ray (``channel`` picks it: ``vec3(1, 0, 0)``
  red, ``vec3(0, 1, 0)`` green, ``vec3(0, 0, 1)`` blue): the direction to read the room's
  map in, and the ray's weight in ``w`` (one minus the reflectance at both interfaces; 0
  where it stays inside);
- ``vec3 refract_<name>(glass_map, environment, vec3 position, vec3 normal, vec3 view)``:
  the glass's colour: the reflection of the room plus each channel's transmitted ray
  (dispersion: the channel's own index).

The reflectance is Schlick's with F0 from the channel's index (``sf_refract_schlick``),
or, for a glass made of a ``[materials]`` glass, that material's emitted
``fresnel_<glass>`` (thesis I's fit, chosen by the fresnel effect), at the cosine on the
air's side at both interfaces (reciprocity).

``view`` runs from the eye to ``position`` (world); ``normal`` is the glass's outward
normal there. In HLSL, Metal and WGSL the cube maps are a texture and its sampler
(``glass_map``, ``glass_map_sampler``; ``environment``, ``environment_sampler``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shadefit import reflect

from ._glsl_text import comment, glsl_identifier
from ._languages import Language, target_language
from ._shader_file import ShaderPart, version_line

__all__ = ["CHANNEL_PICKS", "EmittedGlass", "refract_part"]

#: The ``channel`` argument of ``refract_<name>_ray`` for red, green and blue (the
#: components of a three-vector constructor).
CHANNEL_PICKS = ("1.0, 0.0, 0.0", "0.0, 1.0, 0.0", "0.0, 0.0, 1.0")
#: The library functions every refraction calls (beside its methods').
LIBRARY = ("sf_refract_schlick", "sf_refract_leave", "sf_refract_ahead")


@dataclass(frozen=True)
class EmittedGlass:
    """A glass shape and what was chosen for it."""

    name: str  # the scene's shape name
    glass: str  # the glass's registry key or name, e.g. BK7
    point: str  # the reference point of the room's map
    probe: tuple[float, float, float]
    room_min: tuple[float, float, float]
    room_max: tuple[float, float, float]
    centre: tuple[float, float, float]
    extent_min: tuple[float, float, float]  # the glass's bounding box, from its centre
    extent_max: tuple[float, float, float]
    eta: tuple[float, float, float]  # per channel, relative to the room
    method: reflect.RefractMethod
    map_size: int  # the glass's own map: 6 x map_size^2
    errors: str  # one line: the measured errors of the choice
    #: The Fresnel function it weighs by (``fresnel_bk7``, emitted by the fresnel effect);
    #: "": Schlick with F0 from the channel's index.
    fresnel: str = ""

    @property
    def identifier(self) -> str:
        return glsl_identifier(self.name)


def _body(item: EmittedGlass, language: Language) -> list[str]:
    prefix = f"SF_{item.identifier.upper()}"
    name = f"refract_{item.identifier}"
    glass_map = language.texture_argument("glass_map", cube=True)
    environment = language.texture_argument("environment", cube=True)
    method = item.method
    lines = [
        "",
        f"// {comment(item.name)}: {method.knob}, glass {comment(item.glass)}, reference point "
        f"{comment(item.point)}",
        language.constant(f"{prefix}_CENTRE", np.asarray(item.centre)),
        language.constant(f"{prefix}_PROBE", np.asarray(item.probe)),
        language.constant(f"{prefix}_ETA", np.asarray(item.eta)) + "  // per channel",
        language.constant(f"{prefix}_GLASS_MIN", np.asarray(item.extent_min))
        + "  // its bounding box, from the centre",
        language.constant(f"{prefix}_GLASS_MAX", np.asarray(item.extent_max)),
    ]
    if method.environment.name in ("box", "robust"):
        low = [a - b for a, b in zip(item.room_min, item.probe, strict=True)]
        high = [a - b for a, b in zip(item.room_max, item.probe, strict=True)]
        lines += [
            language.constant(f"{prefix}_BOX_MIN", np.asarray(low))
            + "  // the room, from the probe",
            language.constant(f"{prefix}_BOX_MAX", np.asarray(high)),
        ]
    ray = [("vec3", "position"), ("vec3", "direction")]
    if method.exit is not None:
        exit_call = reflect.method_call(
            method.exit,
            "position",
            "direction",
            f"{prefix}_GLASS_MIN",
            f"{prefix}_GLASS_MAX",
            glass_map,
        )
        lines += language.define(
            "vec4", f"{name}_exit", [("samplerCube", "glass_map"), *ray], exit_call
        )
    lookup_call = reflect.method_call(
        method.environment,
        f"position - {prefix}_PROBE",
        "normalize(direction)",
        f"{prefix}_BOX_MIN",
        f"{prefix}_BOX_MAX",
        environment,
    )
    lines += language.define(
        "vec4", f"{name}_lookup", [("samplerCube", "environment"), *ray], lookup_call
    )
    shading = [
        ("samplerCube", "glass_map"),
        ("samplerCube", "environment"),
        ("vec3", "position"),
        ("vec3", "normal"),
        ("vec3", "view"),
    ]
    local = language.local

    def reflectance(cos_theta: str) -> str:  # this channel's, at the air's side
        if item.fresnel:
            return f"dot({item.fresnel}({cos_theta}), channel)"
        return f"sf_refract_schlick(eta, {cos_theta})"

    lines += [
        language.signature("vec4", f"{name}_ray", [*shading, ("vec3", "channel")]),
        "    " + local("float", "eta", f"dot({prefix}_ETA, channel)"),
        "    "
        + local("vec3", "ray", "refract(view, normal, 1.0 / eta)", mutable=method.exit is not None),
        "    "
        + local(
            "float",
            "weight",
            f"1.0 - {reflectance('clamp(-dot(view, normal), 0.0, 1.0)')}",
            mutable=method.exit is not None,
        ),
    ]
    if method.exit is None:
        looked = f"{name}_lookup({environment}, position, ray).xyz"
        lines += [f"    return {_vec4(language, looked, 'weight')};", "}"]
    else:
        lines += [
            "    " + local("vec3", "start", f"position - {prefix}_CENTRE", mutable=True),
            "    " + local("bool", "inside", "true", mutable=True),
            "    " + language.count_loop("i", str(reflect.MAX_SEGMENTS)),
            "        "
            + local(
                "float",
                "ahead",
                f"sf_refract_ahead(start, ray, {prefix}_GLASS_MIN, {prefix}_GLASS_MAX)",
            ),
            "        "
            + local("vec4", "found", f"{name}_exit({glass_map}, start + ray * ahead, ray)"),
            "        if (found.w == 1.0 || found.w == 3.0) {  // no point found: undeflected",
            "            inside = false;",
            "            break;",
            "        }",
            "        " + local("vec4", "texel", language.sample_cube("glass_map", "found.xyz")),
            "        " + local("vec4", "turn", "sf_refract_leave(ray, normalize(texel.xyz), eta)"),
            "        start = found.xyz;",
            "        ray = turn.xyz;",
            "        if (turn.w >= 0.0) {  // out by Snell's law (else totally reflected)",
            f"            weight = weight * (1.0 - {reflectance('turn.w')});",
            "            inside = false;",
            "            break;",
            "        }",
            "    }",
            "    if (inside) {  // still inside after the last piece: trapped",
            "        weight = 0.0;",
            "    }",
            "    return "
            + _vec4(
                language,
                f"{name}_lookup({environment}, {prefix}_CENTRE + start, ray).xyz",
                "weight",
            )
            + ";",
            "}",
        ]
    channels = []
    for pick, var in zip(CHANNEL_PICKS, ("red", "green", "blue"), strict=True):
        arguments = f"{glass_map}, {environment}, position, normal, view, {language.float3}({pick})"
        channels.append("    " + local("vec4", var, f"{name}_ray({arguments})"))
    if item.fresnel:
        reflected = f"{item.fresnel}(cos_theta)"
    else:
        schlick = ", ".join(f"sf_refract_schlick({prefix}_ETA.{a}, cos_theta)" for a in "xyz")
        reflected = f"{language.float3}({schlick})"
    through = ", ".join(
        f"{var}.w * {language.sample_cube('environment', f'{var}.xyz')}.{colour}"
        for var, colour in (("red", "r"), ("green", "g"), ("blue", "b"))
    )
    lines += [
        language.signature("vec3", name, shading),
        "    " + local("float", "cos_theta", "clamp(-dot(view, normal), 0.0, 1.0)"),
        "    "
        + local(
            "vec4",
            "mirror",
            f"{name}_lookup({environment}, position, reflect(view, normal))",
        ),
        *channels,
        f"    return {language.sample_cube('environment', 'mirror.xyz')}.rgb * {reflected}",
        f"        + {language.float3}({through});",
        "}",
    ]
    return lines


def _vec4(language: Language, xyz: str, w: str) -> str:
    kind = language.type_name("vec4")
    return f"{kind}({xyz}, {w})"


def refract_part(glasses: Sequence[EmittedGlass], target: str) -> ShaderPart:
    """The constants and functions of every glass, and the library they call, in the
    language of ``target`` (a GLSL version, ``hlsl``, ``msl`` or ``wgsl``)."""
    language, glsl = target_language(target)
    if glsl is not None:
        version_line(glsl)
    if not glasses:
        raise ValueError("nothing to emit: no glasses")
    identifiers = [g.identifier for g in glasses]
    if len(set(identifiers)) != len(identifiers):
        raise ValueError(f"glasses share a GLSL name: {identifiers}")
    for g in glasses:
        if g.fresnel and glsl_identifier(g.fresnel) != g.fresnel:
            raise ValueError(f"not a GLSL function name: {g.fresnel!r}")
    header = [
        "Refraction: distance impostors of the glass (RGB its outward normal, A the distance "
        "from its centre) and of the room (RGB radiance, A the distance from the reference "
        "point); nearest filtering."
    ]
    body: list[str] = []
    functions = list(LIBRARY)
    for item in glasses:
        eta = ", ".join(f"{e:.5f}" for e in item.eta)
        weights = item.fresnel or "Schlick with F0 from n"
        header.append(
            f"{item.name}: {item.glass} (n {eta} per channel; Fresnel: {weights}), "
            f"{item.method.knob} from point {item.point} (glass map 6 x {item.map_size}^2); "
            f"{item.errors}"
        )
        body += _body(item, language)
        for method in (item.method.exit, item.method.environment):
            if method is not None:
                function = reflect.method_function(method.name)
                if function not in functions:
                    functions.append(function)
    return ShaderPart(
        title="refraction through glass by distance impostors (issue 29)",
        header=tuple(header),
        library=reflect.shader_source(functions, language.name),
        body="\n".join(body),
    )
