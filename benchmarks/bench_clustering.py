"""GPU cost of thesis III against the cluster count: the emitted shading function of
each variant and lobe over the default scene's copper-ball points (tiled to 2^14
samples), and the reduction of the 128² cube map at ``centre``, timed on this machine's
GL device (median of repeats, the pass rendered and read back, interleaved so that load
drifts hit every setting alike), with ratios to the cheapest setting measured in the
same run; and the static SPIR-V cost of each variant's and lobe's loop body (glslang,
spirv-opt -O). Writes benchmarks/results_clustering.json.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_clustering.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from shadefit import clustering, fits, geometry, glrun
from shadefit.reports import load_scene

SIDES = (1, 2, 4, 8, 16)
SETTINGS = (("classical", "diffuse"), ("oriented", "diffuse"), ("oriented", "ggx:0.3"))
SAMPLES = 1 << 14


def _glsl(side: int, variant: str, lobe: str, origin: np.ndarray) -> str:
    parsed = clustering.Lobe.parse(lobe)
    item = fits.EmittedReceiver(
        "bench",
        "centre",
        tuple(float(v) for v in origin),  # type: ignore[arg-type]
        side,
        variant,
        parsed,
        "fresnel_one" if parsed.glossy else None,
        None if parsed.glossy else (0.8, 0.8, 0.8),
        128,
        "-",
    )
    part = fits.clustering_part([item], "330")
    return (
        "#version 330\nvec3 fresnel_one(float c) { return vec3(1.0); }\n" + part.library + part.body
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scene = load_scene().geometry
    assert scene is not None
    compiled = scene.compile()
    names = compiled.shape_names
    dropped = compiled.reflector.copy()
    for receiver in ("copper_ball", "aluminium_ball", "plaster_ball", "tall_crate"):
        dropped[names.index(receiver)] = True
    environment = compiled.without(dropped)
    point = scene.point("centre")
    origin = np.asarray(point.position)
    views = geometry.ViewSet(
        "cube", tuple(geometry.cube_views(point.position, point.cube_size)), environment
    )
    texels = clustering.cube_texels(geometry.gpu_set(views), point.position)
    camera = geometry.view_set(scene, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    mask = image.shape.reshape(-1) == names.index("copper_ball")
    x = image.position.reshape(-1, 3)[mask]
    n = image.normal.reshape(-1, 3)[mask]
    view = x - camera.views[0].eye
    view /= np.linalg.norm(view, axis=1, keepdims=True)
    tile = -(-SAMPLES // len(x))
    inputs = [np.tile(a, (tile, 1))[:SAMPLES] for a in (x, n, view)]
    textures = {side: clustering.run_reduction(texels, side)[1] for side in SIDES}
    jobs = [(side, v, lobe) for side in SIDES for v, lobe in SETTINGS]
    sources = {job: _glsl(job[0], job[1], job[2], origin) for job in jobs}
    call = "vec4(clustering_bench_lobe(sf_clusters, a, b, c), 1.0)"

    def shade(job: tuple[int, str, str]) -> None:
        clustering.run_shading(sources[job], call, textures[job[0]], inputs, f"bench_{job}")

    def reduce(side: int) -> None:
        clustering.run_reduction(texels, side)

    for job in jobs:  # warm: compile each program once
        shade(job)
    for side in SIDES:
        reduce(side)
    shading: dict[tuple[int, str, str], list[float]] = {job: [] for job in jobs}
    reduction: dict[int, list[float]] = {side: [] for side in SIDES}
    for _ in range(args.repeats):
        for job in jobs:
            start = time.perf_counter()
            shade(job)
            shading[job].append(time.perf_counter() - start)
        for side in SIDES:
            start = time.perf_counter()
            reduce(side)
            reduction[side].append(time.perf_counter() - start)
    base = statistics.median(shading[(1, "classical", "diffuse")])
    spirv: dict[str, object] = {}
    for variant in clustering.VARIANTS:
        for lobe in ("diffuse", "phong:64", "ggx:0.3"):
            source = _glsl(4, variant, lobe, origin).replace("#version 330\n", "")
            declared = source + "\nlayout(binding = 0) uniform sampler2D sf_clusters;\n"
            expression = (
                "clustering_bench_lobe(sf_clusters, vec3(x), vec3(0.0, 1.0, 0.0), "
                "vec3(0.0, -1.0, 0.0))"
            )
            try:
                cost = glrun.spirv_cost(declared, expression, name=f"{variant}_{lobe}")
                spirv[f"{variant} {lobe}"] = {
                    "instructions": cost.instructions,
                    "weighted": cost.weighted,
                }
            except Exception as error:
                spirv[f"{variant} {lobe}"] = {"error": str(error).splitlines()[0]}
    result = {
        "device": glrun.gl_context().info.describe(),
        "samples": SAMPLES,
        "repeats": args.repeats,
        "cube_size": point.cube_size,
        "shading_median_s": {
            f"{v} {lobe} M={side}": statistics.median(t) for (side, v, lobe), t in shading.items()
        },
        "shading_ratio_to_classical_diffuse_m1": {
            f"{v} {lobe} M={side}": statistics.median(t) / base
            for (side, v, lobe), t in shading.items()
        },
        "reduction_median_s": {f"M={s}": statistics.median(t) for s, t in reduction.items()},
        "spirv_m4": spirv,
    }
    out = Path(__file__).with_name("results_clustering.json")
    out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
