"""Static cost of every library function in GLSL and in HLSL: each compiled to SPIR-V
(glslang's GLSL and HLSL front ends), optimised by ``spirv-opt -O`` and counted alike
(:mod:`glrun._spirv`), so the same function should cost the same in both; where it does
not, the difference is printed. Deterministic (no timing): the counts depend only on the
sources and the tools' versions. Writes benchmarks/results_target_costs.json.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_target_costs.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from shadefit import clustering, fits, fresnel, glrun, reflect

GLSL, HLSL = fits.LANGUAGES["glsl"], fits.LANGUAGES["hlsl"]
F0, A = (0.9, 0.6, 0.3), (0.1, 0.1, 0.1)


def _fresnel(function: str, arguments: str, language: fits.Language) -> glrun.SpirvCost:
    library = fresnel.shader_source([function], language.name)
    call = f"{function}({arguments})"
    if language.name == "glsl":
        return glrun.spirv_cost(library, call, name=function)
    return glrun.spirv_cost_hlsl(library, call, name=function)


def _vector(language: fits.Language, values: tuple[float, ...]) -> str:
    return language.vector(np.asarray(values), False)


def fresnel_costs() -> dict[str, list[glrun.SpirvCost]]:
    out = {}
    for function, extra in (
        ("sf_schlick", [F0]),
        ("sf_f82", [F0, A]),
        ("sf_lazanyi", [F0, A, (5.0, 5.5, 6.0)]),
        ("sf_exact_rgb", [(0.2, 0.4, 1.2), (3.0, 2.5, 2.0)]),
        ("sf_gulbrandsen", [F0, (0.5, 0.6, 0.7)]),
    ):
        out[function] = [
            _fresnel(function, ", ".join(["x", *(_vector(L, v) for v in extra)]), L)
            for L in (GLSL, HLSL)
        ]
    return out


def reflect_costs() -> dict[str, list[glrun.SpirvCost]]:
    out = {}
    for knob in ("classical", "box", "fixed_point:2", "secant:2", "robust:8x2"):
        method = reflect.Method.parse(knob)
        function = reflect.method_function(method.name)
        costs = []
        for L in (GLSL, HLSL):
            call = reflect.method_call(
                method,
                "a",
                "normalize(b)",
                _vector(L, (-2.0, -1.0, -2.0)),
                _vector(L, (2.0, 2.0, 2.0)),
                L.texture_argument("sf_environment", cube=True),
            )
            library = reflect.shader_source([function], L.name)
            costs.append(
                glrun.spirv_cost_samples(
                    L.name, library, call, inputs=2, cubes=["sf_environment"], name=knob
                )
            )
        out[knob] = costs
    return out


def clustering_costs() -> dict[str, list[glrun.SpirvCost]]:
    out = {}
    for variant in clustering.VARIANTS:
        function = clustering.variant_function(variant)
        out[function] = [
            glrun.spirv_cost_samples(
                L.name,
                clustering.shader_source([function], L.name),
                f"{function}(sf_clusters, 4, 7, a, b)",
                inputs=2,
                textures=["sf_clusters"],
                name=function,
            )
            for L in (GLSL, HLSL)
        ]
    for function, extra in (
        ("sf_lobe_diffuse", ""),
        ("sf_lobe_phong", ", 40.0, 0.1"),
        ("sf_lobe_ggx", ", 0.2, 0.1"),
    ):
        out[function] = [
            glrun.spirv_cost_samples(
                L.name,
                clustering.shader_source([function], L.name),
                f"{L.type_name('vec4')}({function}(a, b, c, 0.3{extra}), 0.0, 1.0)",
                name=function,
            )
            for L in (GLSL, HLSL)
        ]
    out["sf_cluster_reduce"] = []
    for L in (GLSL, HLSL):
        pixel = f"{L.type_name('ivec2')}({L.type_name('int')}(b.x), {L.type_name('int')}(b.y))"
        out["sf_cluster_reduce"].append(
            glrun.spirv_cost_samples(
                L.name,
                clustering.shader_source(["sf_cluster_reduce"], L.name),
                f"sf_cluster_reduce(sf_r, sf_p, sf_n, 64, 8, a, {pixel})",
                inputs=2,
                textures=["sf_r", "sf_p", "sf_n"],
                name="sf_cluster_reduce",
            )
        )
    return out


def main() -> None:
    result: dict[str, dict[str, dict[str, dict[str, int]]]] = {}
    for effect, costs in (
        ("fresnel", fresnel_costs()),
        ("reflect", reflect_costs()),
        ("clustering", clustering_costs()),
    ):
        result[effect] = {}
        for function, (glsl, hlsl) in costs.items():
            result[effect][function] = {"glsl": glsl.as_dict(), "hlsl": hlsl.as_dict()}
            same = glsl.instructions == hlsl.instructions
            print(
                f"{effect:10} {function:22} GLSL {glsl.instructions:4} HLSL {hlsl.instructions:4}"
                f"  transcendentals {glsl.transcendental}/{hlsl.transcendental}"
                + ("" if same else f"  (HLSL {hlsl.instructions - glsl.instructions:+d})")
            )
    out = Path(__file__).with_name("results_target_costs.json")
    out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
