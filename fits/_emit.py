"""Emitting fitted models: GLSL, JSON, and MaterialX/OpenPBR parameters (DESIGN.md
"Outputs").

The GLSL file holds only what was asked for: a header comment with provenance, the
generic model functions (``sf_*``, from ``fresnel/glsl``), per-metal constants
(``SF_AU_F0``, ``SF_AU_A``, ...) and one function per metal and model
(``fresnel_au_lazanyi``), with ``fresnel_au`` for the first model requested. Literals
parse back to the exact float32 parameters the errors were measured with.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from shadefit.data.options import EVALUATION_SAMPLES
from shadefit.fresnel import ColourSettings, Metal, float64, shader_source

from ._glsl_text import comment, glsl_float, metal_identifier
from ._languages import target_language
from ._model_fits import ModelFit
from ._model_table import MODELS
from ._openpbr import OpenPbrMetal, openpbr_metal
from ._shader_file import GLSL_TARGETS, ShaderPart, assemble_shader, version_line

__all__ = [
    "GLSL_TARGETS",
    "FittedMetal",
    "Provenance",
    "emit_glsl",
    "emit_json",
    "emit_materialx",
    "fresnel_part",
    "results",
]

#: Models available on every target (the sf_* functions use GLSL 3.30 / ES 3.00 only:
#: exp2, log2, sqrt, mix with bvec, integer bit operations).
MODEL_TARGETS: dict[str, frozenset[str]] = {m: frozenset(GLSL_TARGETS) for m in MODELS}
#: What the errors in every output are measured on.
EVALUATION = (
    f"{EVALUATION_SAMPLES} angles uniform in theta and {EVALUATION_SAMPLES} uniform in cos theta"
)
SCHEMA = "shadefit.fresnel-fits/1"
#: MaterialX's names of the working spaces (its colour-management vocabulary): every
#: colour of a document is in its ``colorspace``.
MATERIALX_COLOUR_SPACES = {"srgb": "lin_rec709", "acescg": "acescg", "display-p3": "lin_displayp3"}


@dataclass(frozen=True)
class FittedMetal:
    """A metal and the models fitted to it, in the order requested."""

    metal: Metal
    fits: tuple[ModelFit, ...]

    @property
    def identifier(self) -> str:
        """``au`` for a registry default, ``au_johnson`` for another dataset, the file
        name for a user's file: only ``[a-z0-9_]``."""
        return metal_identifier(self.metal.key, self.metal.dataset, self.metal.is_default)


@dataclass(frozen=True)
class Provenance:
    """What made the results: recorded in every output."""

    command: str
    settings: ColourSettings
    method: str
    weighting: str
    samples: int
    version: str


def _check(metals: Sequence[FittedMetal]) -> None:
    if not metals:
        raise ValueError("nothing to emit: no metals")
    seen: dict[str, str] = {}
    for item in metals:
        if not item.fits:
            raise ValueError(f"nothing to emit for {item.metal.label}: no models")
        if item.identifier in seen:
            raise ValueError(
                f"{item.metal.label} and {seen[item.identifier]} both become the GLSL name "
                f"{item.identifier!r}; request one of them"
            )
        seen[item.identifier] = item.metal.label


def _errors_line(fit: ModelFit) -> str:
    e = fit.errors

    def triple(v: np.ndarray) -> str:
        return " ".join(f"{x:.2e}" for x in v)

    return (
        f"{fit.model} ({fit.method}): max abs {triple(e.max_abs)}, rms {triple(e.rms)}, "
        f"hemispherical {triple(e.hemispherical)}, max dE2000 {e.delta_e_max:.3f}"
    )


def _header(metals: Sequence[FittedMetal], provenance: Provenance) -> list[str]:
    lines = [
        f"fit: method {provenance.method}, weighting {provenance.weighting}, "
        f"{provenance.samples} samples; errors per channel r g b against the spectral "
        f"reflectance, on {EVALUATION}",
    ]
    for item in metals:
        constants = item.metal.constants
        lines.append("")
        lines.append(f"{item.metal.label} -> fresnel_{item.identifier}")
        lines.append(f"  data: {constants.citation or '(no citation)'}")
        if constants.source:
            lines.append(f"  source: {constants.source}")
        lines.extend(f"  {_errors_line(fit)}" for fit in item.fits)
        lines.extend(f"  note: {note}" for fit in item.fits for note in fit.notes)
        lines.extend(f"  note: {note}" for fit in item.fits if (note := _range_note(fit)))
    return lines


#: Cosines on which an emitted function's range is found (its extremes are at the ends
#: or smooth in between).
_RANGE_COSINES = np.linspace(0.0, 1.0, 1025)
_CHANNEL_NAMES = {"r": "red", "g": "green", "b": "blue"}


def _range_note(fit: ModelFit) -> str | None:
    """Where a channel of the emitted function leaves [0, 1] (gold's red F0 above 1 in
    linear sRGB, say): a renderer that assumes reflectances in [0, 1] must know."""
    with float64():
        values = np.asarray(MODELS[fit.model].evaluate(_RANGE_COSINES, fit.params), np.float64)
    outside = []
    for index, channel in enumerate(fit.channels):
        low, high = float(values[:, index].min()), float(values[:, index].max())
        name = _CHANNEL_NAMES.get(channel, channel)
        if high > 1:
            outside.append(f"up to {high:.5g} in {name}")
        if low < 0:
            outside.append(f"down to {low:.5g} in {name}")
    if not outside:
        return None
    return (
        f"{fit.model} returns {', '.join(outside)}: outside [0, 1] (the colour lies "
        "outside the working space's gamut); clamp if the renderer needs [0, 1]"
    )


def constant_name(item: FittedMetal, model: str, parameter: str) -> str:
    """``SF_AU_F82_A``: the shader constant of ``parameter`` of ``model`` for ``item``."""
    return f"SF_{item.identifier.upper()}_{MODELS[model].constants[parameter]}"


def fresnel_part(metals: Sequence[FittedMetal], provenance: Provenance, target: str) -> ShaderPart:
    """The Fresnel effect's share of a shader file: the generic ``sf_*`` functions of the
    models used, each metal's constants and its ``fresnel_<metal>_<model>`` functions, in
    the language of ``target`` (a GLSL version, ``hlsl``, ``msl`` or ``wgsl``)."""
    language, glsl = target_language(target)
    if glsl is not None:
        version_line(glsl)
    _check(metals)
    models: list[str] = []
    for item in metals:
        for fit in item.fits:
            if fit.target != "rgb":
                raise ValueError(
                    f"{fit.metal}: {fit.model} was fitted per wavelength ({fit.target}); "
                    "shaders take RGB fits (use the JSON output for spectral renderers)"
                )
            if glsl is not None and glsl not in MODEL_TARGETS[fit.model]:
                raise ValueError(f"model {fit.model!r} is not available for GLSL {glsl}")
            if fit.model not in models:
                models.append(fit.model)
    out: list[str] = []
    for item in metals:
        out += ["", f"// {comment(item.metal.label)}"]
        prefix = f"SF_{item.identifier.upper()}"
        emitted: dict[str, np.ndarray] = {}
        for fit in item.fits:
            spec = MODELS[fit.model]
            for parameter in spec.parameters:
                name = constant_name(item, fit.model, parameter)
                value = fit.params[parameter]
                if name in emitted:
                    if not np.array_equal(emitted[name], value):
                        raise AssertionError(f"{name} differs between models")  # pragma: no cover
                    continue
                emitted[name] = value
                integer = parameter in spec.integer_parameters
                out.append(language.constant(name, value, integer))
            if fit.model == "f82":  # OpenPBR's form: F0 and the tint at 82 degrees
                tint = fit.derived["tint"].astype(np.float32)
                out.append(language.constant(f"{prefix}_F82_TINT", tint))
        for fit in item.fits:
            spec = MODELS[fit.model]
            names = {p: constant_name(item, fit.model, p) for p in spec.parameters}
            out += language.function(
                f"fresnel_{item.identifier}_{fit.model}",
                "cos_theta",
                spec.glsl_call("cos_theta", names),
            )
        out += language.function(
            f"fresnel_{item.identifier}",
            "cos_theta",
            f"fresnel_{item.identifier}_{item.fits[0].model}(cos_theta)",
        )
    return ShaderPart(
        title="Fresnel approximations for metals (thesis result I)",
        header=tuple(_header(metals, provenance)),
        library=shader_source([MODELS[m].glsl_function for m in models], language.name),
        body="\n".join(out),
    )


def emit_glsl(
    metals: Sequence[FittedMetal],
    provenance: Provenance,
    target: str = "330",
    *,
    version_line: bool = True,
) -> str:
    """The shader file for ``metals`` in ``target`` (a GLSL version, old or new spelling,
    or ``hlsl``, ``msl``, ``wgsl``); ``version_line=False`` leaves out ``#version`` (and
    the ES precision statements, or Metal's include) for pasting into a larger shader."""
    return assemble_shader(
        [fresnel_part(metals, provenance, target)],
        version=provenance.version,
        command=provenance.command,
        settings=provenance.settings,
        target=target,
        with_version=version_line,
    )


def results(
    metals: Sequence[FittedMetal], provenance: Provenance, out_of_gamut: str = "clip"
) -> dict[str, Any]:
    """Every number of the fits, with the provenance, and each metal's OpenPBR pair under
    the ``out_of_gamut`` policy: the JSON document."""
    _check(metals)
    return {
        "schema": SCHEMA,
        "shadefit_version": provenance.version,
        "command": provenance.command,
        "colour": provenance.settings.describe(),
        "fit": {
            "method": provenance.method,
            "weighting": provenance.weighting,
            "samples": provenance.samples,
            "evaluation": EVALUATION,
        },
        "metals": [
            {
                "label": item.metal.label,
                "key": item.metal.key,
                "dataset": item.metal.dataset,
                "identifier": item.identifier,
                "glsl_function": f"fresnel_{item.identifier}",
                "citation": item.metal.constants.citation,
                "source": item.metal.constants.source,
                "models": {fit.model: fit.as_dict() for fit in item.fits},
                "openpbr": openpbr_metal(item.metal, provenance.settings, out_of_gamut).as_dict(),
            }
            for item in metals
        ],
    }


def emit_json(
    metals: Sequence[FittedMetal], provenance: Provenance, out_of_gamut: str = "clip"
) -> str:
    document = results(metals, provenance, out_of_gamut)
    return json.dumps(document, indent=2, allow_nan=False) + "\n"


def emit_materialx(
    metals: Sequence[FittedMetal],
    provenance: Provenance,
    out_of_gamut: str = "clip",
    pairs: Sequence[OpenPbrMetal] | None = None,
) -> str:
    """A MaterialX 1.39 document with one OpenPBR surface per metal: ``base_color`` = F0,
    ``specular_color`` = the F82 tint recomputed from the F0 exported, both in [0, 1]
    under the ``out_of_gamut`` policy (:mod:`fits._openpbr`), every colour in the
    document's ``colorspace``; each surface's ``doc`` names the policy's effect and the
    exported pair's error against the exact curve. ``pairs``: the metals' pairs when the
    caller has them already (:func:`openpbr_metal` with the same settings and policy)."""
    _check(metals)
    colour = provenance.settings.describe()
    root = ET.Element(
        "materialx",
        version="1.39",
        colorspace=MATERIALX_COLOUR_SPACES[provenance.settings.space],
        doc=comment(
            f"shadefit {provenance.version}: OpenPBR metal parameters (F82-tint), "
            f"{colour['space_name']}, illuminant {colour['illuminant']}, {colour['observer']}; "
            f"out of gamut: {out_of_gamut}; command: {provenance.command}"
        ),
    )
    if pairs is None:
        pairs = [openpbr_metal(m.metal, provenance.settings, out_of_gamut) for m in metals]
    if len(pairs) != len(metals):
        raise ValueError(f"{len(pairs)} OpenPBR pairs for {len(metals)} metals")
    for item, pair in zip(metals, pairs, strict=True):
        note = f"{item.metal.label}: {item.metal.constants.citation}; {pair.describe()}"
        shader = ET.SubElement(
            root,
            "open_pbr_surface",
            name=f"SR_{item.identifier}",
            type="surfaceshader",
            doc=comment(note),
        )
        for name, kind, value in (
            ("base_weight", "float", "1"),
            ("base_color", "color3", _colour3(pair.base_color)),
            ("base_metalness", "float", "1"),
            ("specular_weight", "float", "1"),
            ("specular_color", "color3", _colour3(pair.specular_color)),
            ("specular_roughness", "float", "0"),
        ):
            ET.SubElement(shader, "input", name=name, type=kind, value=value)
        material = ET.SubElement(
            root, "surfacematerial", name=f"M_{item.identifier}", type="material"
        )
        ET.SubElement(
            material,
            "input",
            name="surfaceshader",
            type="surfaceshader",
            nodename=f"SR_{item.identifier}",
        )
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _colour3(values: np.ndarray) -> str:
    return ", ".join(glsl_float(v) for v in np.clip(values, 0, 1))
