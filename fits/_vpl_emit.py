"""The VPL effect's share of a shader file (thesis IV, DESIGN.md "Outputs"): the chosen
clamp ε and threshold τ as constants, and the two functions a renderer's VPL passes
call (the library's ``sf_vpl_contribution`` and ``sf_vpl_marked`` with them bound):

- ``vec3 vpl_contribution(vec3 x, vec3 nx, vec3 albedo, vec3 y, vec3 ny, vec3 power)``:
  the radiance a VPL (position y, normal ny, zero for a point light's isotropic one,
  RGB power) sends the visible point x (normal nx, diffuse albedo), unoccluded;
- ``bool vpl_marked(vec3 c, vec3 total)``: whether that contribution needs a shadow
  ray, against the pixel's unoccluded total over every VPL.
"""

from __future__ import annotations

from dataclasses import dataclass

from shadefit import vpl

from ._glsl_text import comment, glsl_float, glsl_int
from ._languages import target_language
from ._shader_file import ShaderPart, version_line

__all__ = ["EmittedVpl", "vpl_part"]


@dataclass(frozen=True)
class EmittedVpl:
    """The VPL setting chosen for a scene."""

    count: int  # VPLs
    paths: int  # light paths that left them
    tau: float
    epsilon: float
    mode: str  # how unmarked pairs are treated: vpl.MODES, or skip:P
    errors: str  # one line: the measured errors of the choice


def vpl_part(item: EmittedVpl, target: str) -> ShaderPart:
    """The constants and the two functions, and the library they call, in the language
    of ``target`` (a GLSL version, ``hlsl``, ``msl`` or ``wgsl``)."""
    language, glsl = target_language(target)
    if glsl is not None:
        version_line(glsl)
    settings = vpl.Settings(item.tau, item.epsilon)  # validates τ and ε
    if item.count < 1 or item.paths < 1:
        raise ValueError(f"a VPL set has VPLs and paths; got {item.count}, {item.paths}")
    header = [
        "Virtual point lights with contribution-driven visibility: a pixel's pairs with a "
        "VPL are marked for a shadow ray where vpl_marked(vpl_contribution(...), total) "
        f"holds; chosen: {item.count} VPLs from {item.paths} light paths, tau "
        f"{settings.tau:g}, epsilon {settings.epsilon:g} m^2, unmarked pairs "
        f"{comment(item.mode)}; {comment(item.errors)}"
    ]
    vectors = [("vec3", n) for n in ("x", "nx", "albedo", "y", "ny", "power")]
    body = [
        "",
        language.scalar("int", "SF_VPL_COUNT", glsl_int(item.count))
        + "  // VPLs the choice was measured with",
        language.scalar("float", "SF_VPL_TAU", glsl_float(settings.tau))
        + "  // share of a pixel's total",
        language.scalar("float", "SF_VPL_EPSILON", glsl_float(settings.epsilon))
        + "  // clamp on |x - y|^2, m^2",
        *language.define(
            "vec3",
            "vpl_contribution",
            vectors,
            "sf_vpl_contribution(x, nx, albedo, y, ny, power, SF_VPL_EPSILON)",
        ),
        *language.define(
            "bool",
            "vpl_marked",
            [("vec3", "c"), ("vec3", "total")],
            "sf_vpl_marked(c, total, SF_VPL_TAU)",
        ),
    ]
    return ShaderPart(
        "virtual point lights with contribution-driven visibility (thesis result IV)",
        tuple(header),
        vpl.shader_source(["sf_vpl_contribution", "sf_vpl_marked"], language.name),
        "\n".join(body) + "\n",
    )
