"""GPU cost of thesis II's lookups: each method's full-screen pass over the default
scene's gold-ball reflected rays (tiled to 2^18 samples), timed on this machine's GL
device (median of repeats, the pass rendered and read back), as a ratio to classical
measured in the same run; and the static SPIR-V cost of each lookup (glslang, spirv-opt
-O). Writes benchmarks/results_reflect.json.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_reflect.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from shadefit import geometry, glrun, reflect
from shadefit.reports import load_scene

KNOBS = ("classical", "box", "fixed_point:1", "fixed_point:2", "secant:1", "robust:8x2")
SAMPLES = 1 << 18


def _v3(a: np.ndarray) -> str:
    return "vec3({}, {}, {})".format(*(repr(float(np.float32(t))) for t in a))


def _call(knob: str, origin: np.ndarray, low: np.ndarray, high: np.ndarray) -> str:
    method = reflect.Method.parse(knob)
    return reflect.method_call(
        method, f"a - {_v3(origin)}", "b", _v3(low), _v3(high), "sf_environment"
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    scene = load_scene().geometry
    assert scene is not None
    compiled = scene.compile()
    camera = geometry.view_set(scene, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    point = scene.point("gold")
    origin = np.asarray(point.position)
    env = compiled.without_reflectors()
    samples = reflect.camera_samples(
        env, origin, image, camera.views[0].eye, compiled.shape_names.index("gold_ball")
    )
    tile = -(-SAMPLES // len(samples))
    x = np.tile(samples.x, (tile, 1))[:SAMPLES]
    r = np.tile(samples.r, (tile, 1))[:SAMPLES]
    cube = reflect.cube_map(geometry.gpu_set(geometry.view_set(scene, compiled, "cube:gold")))
    low, high = np.asarray(scene.room_min) - origin, np.asarray(scene.room_max) - origin
    library = reflect.glsl_source([reflect.method_function(m) for m in reflect.METHODS])
    glsl = "#version 330 core\n" + library
    times: dict[str, list[float]] = {k: [] for k in KNOBS}
    for knob in KNOBS:  # warm: compile each program once
        reflect.run_reflection(glsl, _call(knob, origin, low, high), cube, [x, r], knob)
    for _ in range(args.repeats):  # interleaved, so load drifts hit every method alike
        for knob in KNOBS:
            start = time.perf_counter()
            reflect.run_reflection(glsl, _call(knob, origin, low, high), cube, [x, r], knob)
            times[knob].append(time.perf_counter() - start)
    medians = {k: statistics.median(v) for k, v in times.items()}
    spirv = {}
    for knob in KNOBS:
        declared = library + "\nlayout(binding = 0) uniform samplerCube sf_environment;\n"
        call = reflect.method_call(
            reflect.Method.parse(knob),
            f"vec3(x) - {_v3(origin)}",
            "vec3(0.0, 0.0, 1.0)",
            _v3(low),
            _v3(high),
            "sf_environment",
        )
        try:
            cost = glrun.spirv_cost(declared, f"{call}.xyz", name=knob)
            spirv[knob] = {"instructions": cost.instructions, "weighted": cost.weighted}
        except Exception as error:
            spirv[knob] = {"error": str(error).splitlines()[0]}
    result = {
        "device": glrun.gl_context().info.describe(),
        "samples": SAMPLES,
        "repeats": args.repeats,
        "median_s": medians,
        "ratio_to_classical": {k: medians[k] / medians["classical"] for k in KNOBS},
        "reads": {k: reflect.fetches(reflect.Method.parse(k)) for k in KNOBS},
        "spirv": spirv,
    }
    out = Path(__file__).with_name("results_reflect.json")
    out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
