"""Every target computes the GLSL's numbers (issue "Shader targets beyond GLSL"): each
``fresnel_<metal>_<model>`` of an emitted file in each target, run over the same 1025
cosines (:func:`glrun.run_samples`: HLSL through glslang's HLSL front end and
spirv-cross, WGSL through naga, both on the GL device; Metal compiled as C++ and run on
the CPU), against the GLSL file's function on the GL device and against the model in
float64 with the same float32 parameters; thesis IV's two functions over sample VPLs; and
the functions that read textures (theses II and III, :func:`check_sample_function`),
over the effect's own sample points with the same cube map or cluster texture bound
(:func:`glrun.run_samples`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial

import numpy as np

from shadefit import glrun, reflect
from shadefit.fresnel import ColourSettings, float64

from ._emit import FittedMetal, Provenance, emit_glsl
from ._languages import LANGUAGES, Language, target_language
from ._model_table import MODELS
from ._shader_file import assemble_shader
from ._vpl_emit import EmittedVpl, vpl_part

__all__ = [
    "CHECKED",
    "CPU_TOLERANCE",
    "DEVICE_TOLERANCE",
    "SAMPLES",
    "TARGET_ANGLE",
    "TARGET_SHARE",
    "TARGET_TOLERANCE",
    "SampleCall",
    "TargetAgreement",
    "check_sample_function",
    "check_targets",
    "check_vpl_targets",
    "checked",
    "glsl_call",
    "sample_tolerance",
]

#: Every target against the GLSL on the GPU (largest absolute difference of a channel;
#: measured 2.4e-7, one float32 ulp at 4).
TARGET_TOLERANCE = 1e-6
#: Metal on the CPU against the GLSL on the GL device, for the texture-reading functions
#: (thesis II, III), relative to the largest value: the GPU's pow, atan and inversesqrt
#: are float32 approximations (GLSL 4.60 §8.1: pow is exp2(y log2 x)) where the CPU's are
#: correctly rounded; measured 9.3e-6 after a Phong pow(x, 40), 1.2e-7 without one.
CPU_TOLERANCE = 1e-4
#: WGSL run by a WebGPU implementation (wgpu on Vulkan) against the GLSL on the GL
#: device, for the texture-reading functions, relative to the largest value: two driver
#: stacks whose pow and exp2 differ in their float32 rounding (Vulkan, as GLSL, allows
#: pow the error of exp2(y log2 x)); measured on Mesa 22.3 (lavapipe against llvmpipe)
#: 2.1e-5 after a Phong pow(x, 64), 2.5e-6 for GGX, ≤ 2.4e-7 elsewhere.
DEVICE_TOLERANCE = 1e-4
#: A lookup's direction against the GLSL's: degrees, and the share of samples allowed
#: beyond it (the reflect effect's own GPU-against-JAX limits; a secant step between
#: nearly equal residuals amplifies one ulp: measured 8.4e-4 degrees at most).
TARGET_ANGLE = 1e-3
TARGET_SHARE = 1e-3
#: Cosines c = i / 1024.
SAMPLES = 1025
#: What is checked of each language, in the words of the report.
CHECKED = {
    "glsl": "compiled and run on the GL device as emitted",
    "hlsl": "compiled by glslang's HLSL front end (glslangValidator -D) to SPIR-V, turned "
    "back into GLSL 330 by spirv-cross, run on the GL device",
    "wgsl": "run as a compute shader by {runner}, over the same samples",
    "msl": "compiled as C++17 by g++ against glrun/msl/metal_stdlib (a float32 CPU stand-in "
    "for the Metal functions it calls) and run on the CPU; no Metal compiler runs on "
    "Linux, so Metal's own front end, address spaces and Apple's library are not checked",
}


@dataclass(frozen=True)
class TargetAgreement:
    """One function in one target: its largest absolute difference from the GLSL on the
    GPU and from the float64 model (the VPL functions': relative to the GLSL's largest
    value)."""

    target: str
    metal: str
    model: str
    function: str
    glsl_difference: float
    reference_difference: float | None  # None: no float64 twin of this function's value
    #: A lookup's share of samples whose direction or code differs from the GLSL's.
    share: float | None = None
    #: What the gate row's measure (:attr:`measured`) must not exceed.
    limit: float = TARGET_TOLERANCE
    #: What ran it (:func:`glrun.target_runner`: the WebGPU adapter for WGSL).
    runner: str = ""

    @property
    def checked(self) -> str:
        return checked(self.target)

    @property
    def measured(self) -> float:
        """The gate row's measure: the share for a lookup, else the GLSL difference."""
        return self.glsl_difference if self.share is None else self.share


def checked(target: str) -> str:
    """What is checked of ``target``'s functions, in the words of the report (WGSL's
    names the WebGPU adapter, or says that naga's translation ran it instead)."""
    language = target_language(target)[0].name
    if language == "wgsl":
        if not isinstance(glrun.webgpu_adapter(), glrun.WebGPUAdapter):
            return (
                "parsed and validated by naga, translated by naga to GLSL 330, run on the "
                f"GL device: {glrun.wgsl_runner()}"
            )
        return CHECKED["wgsl"].format(runner=glrun.wgsl_runner())
    return CHECKED[language]


def _cosines() -> np.ndarray:
    """The sample inputs ``c = i / 1024``, float32."""
    return np.arange(SAMPLES, dtype=np.float32) / np.float32(SAMPLES - 1)


def _at_cosines(target: str, files: Mapping[str, str], call: str, name: str) -> np.ndarray:
    """``call`` (a three-vector expression of ``c = a.x``) in ``files[target]`` at every
    cosine (:func:`glrun.run_samples`): ``(SAMPLES, 3)`` float32."""
    language, _ = target_language(target)
    column = np.zeros((SAMPLES, 3), np.float32)
    column[:, 0] = _cosines()
    four = f"{language.type_name('vec4')}({call}, 1.0)"
    return glrun.run_samples(language.name, files[target], four, [column], name=name)[:, :3]


def _per_target(targets: Sequence[str], run: Callable[[str], np.ndarray]) -> dict[str, np.ndarray]:
    """``run(target)`` for every target of ``targets``. Metal's (g++, then the compiled
    program, on the CPU) runs on a worker thread while the others run here on the GL
    device, so that its build overlaps their work (issue 27); an interrupt cancels it if
    it has not started."""
    cpu = [t for t in targets if target_language(t)[0].name == "msl"]
    if not cpu or len(cpu) == len(targets):
        return {t: run(t) for t in targets}
    with ThreadPoolExecutor(1) as pool:
        futures: dict[str, Future[np.ndarray]] = {t: pool.submit(run, t) for t in cpu}
        try:
            out = {t: run(t) for t in targets if t not in futures}
        except BaseException:
            for future in futures.values():
                future.cancel()
            raise
        out.update({t: future.result() for t, future in futures.items()})
    return {t: out[t] for t in targets}


def check_targets(
    metals: Sequence[FittedMetal], provenance: Provenance, targets: Sequence[str]
) -> list[TargetAgreement]:
    """Every model of every metal in every target of ``targets``."""
    files = {t: emit_glsl(metals, provenance, t) for t in {*targets, "glsl330"}}
    cosines = _cosines()
    out = []
    for item in metals:
        for fit in item.fits:
            function = f"fresnel_{item.identifier}_{fit.model}"
            call = f"{function}(a.x)"
            glsl = _at_cosines("glsl330", files, call, function)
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
            per_target = _per_target(
                targets, partial(_at_cosines, files=files, call=call, name=function)
            )
            for target in targets:
                values = per_target[target]
                out.append(
                    TargetAgreement(
                        target,
                        item.metal.label,
                        fit.model,
                        function,
                        float(np.max(np.abs(values.astype(np.float64) - glsl))),
                        float(np.max(np.abs(values - reference))),
                        runner=glrun.target_runner(target_language(target)[0].name),
                    )
                )
    return out


#: The VPL functions' sample inputs, in GLSL (``c = a.x`` in [0, 1]): a Lambertian VPL and
#: an isotropic one moving over a receiver, and the shadow-ray test crossing τ.
_VPL_CALLS = {
    "vpl_contribution": "vpl_contribution(vec3(0.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0), "
    "vec3(0.8, 0.6, 0.4), vec3(a.x - 0.5, 1.0 - 0.5 * a.x, 0.3), vec3(0.1, -1.0, 0.2 * a.x), "
    "vec3(1.0, 2.0, 3.0))",
    "vpl_contribution_isotropic": "vpl_contribution(vec3(0.0, 0.0, 0.0), "
    "vec3(0.0, 1.0, 0.0), vec3(0.8, 0.6, 0.4), vec3(0.2, 0.05 + a.x, -0.1), "
    "vec3(0.0, 0.0, 0.0), vec3(1.0, 2.0, 3.0))",
    "vpl_marked": "vpl_marked(vec3(a.x, a.x, a.x), vec3(1.0, 1.0, 1.0))",
}


def _vpl_call(name: str, language: Language) -> str:
    call = _VPL_CALLS[name].replace("vec3(", f"{language.float3}(")
    if name != "vpl_marked":
        return call
    one, zero = (f"{language.float3}({v}, {v}, {v})" for v in ("1.0", "0.0"))
    if language.name == "wgsl":
        return f"select({zero}, {one}, {call})"
    return f"({call} ? {one} : {zero})"


def _vpl_at_cosines(target: str, files: Mapping[str, str], name: str) -> np.ndarray:
    return _at_cosines(target, files, _vpl_call(name, target_language(target)[0]), name)


def _vpl_reference(name: str, c: np.ndarray, tau: float, epsilon: float) -> np.ndarray:
    """The float64 value of a sample call (``vpl.pair_contributions``; the τ test)."""
    from shadefit import vpl as vpl_module

    n = len(c)
    ones = np.ones(n)
    zero = np.zeros((n, 3))
    if name == "vpl_marked":
        return np.repeat((c > tau)[:, None], 3, axis=1).astype(np.float64)
    if name == "vpl_contribution":
        y = np.stack([c - 0.5, 1.0 - 0.5 * c, 0.3 * ones], axis=1)
        ny = np.stack([0.1 * ones, -ones, 0.2 * c], axis=1)
    else:
        y = np.stack([0.2 * ones, 0.05 + c, -0.1 * ones], axis=1)
        ny = zero
    return vpl_module.pair_contributions(
        zero,
        np.tile([0.0, 1.0, 0.0], (n, 1)),
        np.tile([0.8, 0.6, 0.4], (n, 1)),
        y,
        ny,
        np.tile([1.0, 2.0, 3.0], (n, 1)),
        epsilon,
    )


def check_vpl_targets(item: EmittedVpl, targets: Sequence[str]) -> list[TargetAgreement]:
    """The VPL functions of ``item`` in every target of ``targets``, over sample inputs,
    against the GLSL on the GPU and the float64 gather."""
    settings = ColourSettings()
    files = {
        t: assemble_shader(
            [vpl_part(item, t)], version="check", command="check", settings=settings, target=t
        )
        for t in {*targets, "glsl330"}
    }
    cosines = _cosines()
    out = []
    for name in _VPL_CALLS:
        glsl = _at_cosines("glsl330", files, _vpl_call(name, LANGUAGES["glsl"]), name)
        reference = _vpl_reference(
            name, cosines.astype(np.float64), float(np.float32(item.tau)), item.epsilon
        )
        per_target = _per_target(targets, partial(_vpl_at_cosines, files=files, name=name))
        for target in targets:
            values = per_target[target]
            scale = max(float(np.max(np.abs(glsl))), 1e-30)
            out.append(
                TargetAgreement(
                    target,
                    "vpl",
                    item.mode,
                    name,
                    float(np.max(np.abs(values.astype(np.float64) - glsl))) / scale,
                    float(np.max(np.abs(values - reference))) / scale,
                    runner=glrun.target_runner(target_language(target)[0].name),
                )
            )
    return out


#: A sample function's call in a language: a four-vector expression of the inputs
#: ``a`` … ``d`` and of the textures (:func:`glrun.run_samples`).
SampleCall = Callable[[Language], str]


def check_sample_function(
    files: Mapping[str, str],
    targets: Sequence[str],
    function: str,
    call: SampleCall,
    inputs: Sequence[np.ndarray],
    glsl_value: np.ndarray,
    *,
    item: str,
    candidate: str,
    textures: Mapping[str, np.ndarray] | None = None,
    cubes: Mapping[str, np.ndarray] | None = None,
    reference: np.ndarray | None = None,
    direction: bool = False,
    branching: bool = False,
) -> list[TargetAgreement]:
    """A function that reads textures (thesis II's cube maps, thesis III's cluster
    texture) in every target of ``targets`` (``files[target]``: the whole shader file in
    that target), over the samples ``inputs`` with the same textures bound, against
    ``glsl_value`` (the call's ``(N, 4)`` value from the GLSL file on the GPU) and, where
    given, its float64 ``reference``. Differences are relative to the GLSL value's
    largest magnitude. A ``direction`` function (a lookup: direction and fallback code)
    is also judged by the share of samples whose direction is more than
    :data:`TARGET_ANGLE` from the GLSL's or whose code differs. A ``branching`` function
    (a refraction: where a ray meets the glass near the critical angle or a box's edge,
    float32 rounding decides between two paths) is judged by the share of samples whose
    value differs from the GLSL's by more than the target's tolerance (relative), against
    :data:`TARGET_SHARE`."""
    glsl = np.asarray(glsl_value, np.float64)
    scale = max(float(np.max(np.abs(glsl))), 1e-30)
    out = []

    def run(target: str) -> np.ndarray:
        language, _ = target_language(target)
        return glrun.run_samples(
            language.name,
            files[target],
            call(language),
            inputs,
            textures=textures,
            cubes=cubes,
            name=function,
        )

    per_target = _per_target(targets, run)
    for target in targets:
        language, _ = target_language(target)
        values = per_target[target].astype(np.float64)[:, : glsl.shape[1]]
        share = None
        if direction:
            same = np.all(values[:, :3] == glsl[:, :3], axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):  # a zero or NaN is away
                angle = reflect.angles_between(values[:, :3], glsl[:, :3])
            away = ~same & ~(angle <= TARGET_ANGLE)
            share = float(np.mean(away | (np.rint(values[:, 3]) != np.rint(glsl[:, 3]))))
        elif branching:
            off = np.max(np.abs(values - glsl), axis=1) / scale
            share = float(np.mean(~(off <= sample_tolerance(target))))
        out.append(
            TargetAgreement(
                target,
                item,
                candidate,
                function,
                float(np.max(np.abs(values - glsl))) / scale,
                None
                if reference is None
                else float(np.max(np.abs(values[:, : reference.shape[1]] - reference))) / scale,
                share=share,
                limit=TARGET_SHARE if direction or branching else sample_tolerance(target),
                runner=glrun.target_runner(language.name),
            )
        )
    return out


def sample_tolerance(target: str) -> float:
    """The agreement a texture-reading function's value reaches in ``target``: the
    cross-compiled languages run on the GL device as the GLSL does
    (:data:`TARGET_TOLERANCE`); Metal runs on the CPU, whose ``powf`` and ``atan2f`` are
    correctly rounded where the GPU's are not (:data:`CPU_TOLERANCE`); WGSL on a WebGPU
    adapter runs on another driver stack (:data:`DEVICE_TOLERANCE`)."""
    language = target_language(target)[0].name
    if language == "msl":
        return CPU_TOLERANCE
    if language == "wgsl" and isinstance(glrun.webgpu_adapter(), glrun.WebGPUAdapter):
        return DEVICE_TOLERANCE
    return TARGET_TOLERANCE


def glsl_call(call: SampleCall) -> str:
    """``call`` written in GLSL (the file the GPU checks run)."""
    return call(LANGUAGES["glsl"])
