"""Every target computes the GLSL's numbers (issue "Shader targets beyond GLSL"): each
``fresnel_<metal>_<model>`` of an emitted file in each target, run over the same 1025
cosines (:func:`glrun.run_function`: HLSL through glslang's HLSL front end and
spirv-cross, WGSL through naga, both on the GL device; Metal compiled as C++ and run on
the CPU), against the GLSL file's function on the GL device and against the model in
float64 with the same float32 parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import glrun
from fresnel import float64

from ._emit import FittedMetal, Provenance, emit_glsl
from ._languages import target_language
from ._model_table import MODELS

__all__ = ["CHECKED", "SAMPLES", "TARGET_TOLERANCE", "TargetAgreement", "check_targets"]

#: Every target against the GLSL on the GPU (largest absolute difference of a channel;
#: measured 2.4e-7, one float32 ulp at 4).
TARGET_TOLERANCE = 1e-6
#: Cosines c = i / 1024.
SAMPLES = 1025
#: What is checked of each language, in the words of the report.
CHECKED = {
    "glsl": "compiled and run on the GL device as emitted",
    "hlsl": "compiled by glslang's HLSL front end (glslangValidator -D) to SPIR-V, turned "
    "back into GLSL 330 by spirv-cross, run on the GL device",
    "wgsl": "parsed and validated by naga, translated by naga to GLSL 330, run on the GL device",
    "msl": "compiled as C++17 by g++ against glrun/msl/metal_stdlib (a float32 CPU stand-in "
    "for the Metal functions it calls) and run on the CPU; no Metal compiler runs on "
    "Linux, so Metal's own front end, address spaces and Apple's library are not checked",
}


@dataclass(frozen=True)
class TargetAgreement:
    """One function in one target: its largest absolute difference from the GLSL on the
    GPU and from the float64 model."""

    target: str
    metal: str
    model: str
    function: str
    glsl_difference: float
    reference_difference: float

    @property
    def checked(self) -> str:
        return CHECKED[target_language(self.target)[0].name]


def check_targets(
    metals: Sequence[FittedMetal], provenance: Provenance, targets: Sequence[str]
) -> list[TargetAgreement]:
    """Every model of every metal in every target of ``targets``."""
    files = {t: emit_glsl(metals, provenance, t) for t in {*targets, "glsl330"}}
    cosines = np.arange(SAMPLES, dtype=np.float32) / np.float32(SAMPLES - 1)
    out = []
    for item in metals:
        for fit in item.fits:
            function = f"fresnel_{item.identifier}_{fit.model}"
            call = f"{function}(c)"
            glsl = glrun.run_function("glsl", files["glsl330"], call, SAMPLES, name=function)
            with float64():
                params = {
                    k: np.asarray(
                        v,
                        np.int64 if np.issubdtype(np.asarray(v).dtype, np.integer) else np.float64,
                    )
                    for k, v in fit.params.items()
                }
                reference = np.asarray(
                    MODELS[fit.model].evaluate(cosines.astype(np.float64), params)
                )
            for target in targets:
                language, _ = target_language(target)
                values = glrun.run_function(
                    language.name, files[target], call, SAMPLES, name=function
                )
                out.append(
                    TargetAgreement(
                        target,
                        item.metal.label,
                        fit.model,
                        function,
                        float(np.max(np.abs(values.astype(np.float64) - glsl))),
                        float(np.max(np.abs(values - reference))),
                    )
                )
    return out
