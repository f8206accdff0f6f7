"""Thesis IV's wall time on the shipped Cornell box: the serial path (every GPU batch,
then every CPU batch) against the parallel one (each batch's shadow rays traced on a
worker while the GPU marks the next), at several τ and G-buffer sizes, interleaved so
that load drifts hit both alike (median of repeats, ratio measured in the same run);
and the cost of one GPU pair evaluation against one Embree shadow ray with its NumPy
set-up, whose ratio is the run's ``PAIRS_PER_RAY``. Writes benchmarks/results_vpl.json.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_vpl.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
from pathlib import Path

import vpl
from reports._geometry_scene import read_geometry
from reports._schema import read_toml

SIZES = ((64, 64), (128, 128))
COUNT = 1024
TAUS = (0.0, 0.002, 0.005)
EPSILON = 0.01


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    geometry = read_geometry(read_toml(None, "cornell.toml"), ())
    assert geometry is not None and geometry.camera is not None
    scene = vpl.VplScene.from_compiled(geometry.compile(), geometry.lights)
    vpls = vpl.shoot(scene, COUNT, 1).first(COUNT)
    rows = []
    for size in SIZES:
        gbuffer = vpl.camera_gbuffer(scene, geometry.camera, size)
        pairs = vpl.nonzero_pairs(gbuffer, vpls, EPSILON)
        full = vpl.full_visibility(scene, gbuffer, vpls, EPSILON, (len(vpls),))[len(vpls)]
        vpl.render(scene, gbuffer, vpls, vpl.Settings(0.01, EPSILON), pairs=pairs)  # warm
        for tau in TAUS:
            times: dict[str, list[float]] = {"serial": [], "parallel": [], "gpu": [], "cpu": []}
            rays = 0
            for _ in range(args.repeats):
                for name, parallel in (("serial", False), ("parallel", True)):
                    image = vpl.render(
                        scene,
                        gbuffer,
                        vpls,
                        vpl.Settings(tau, EPSILON),
                        parallel=parallel,
                        pairs=pairs,
                    )
                    times[name].append(image.wall_seconds)
                    if parallel:
                        times["gpu"].append(image.gpu_seconds)
                        times["cpu"].append(image.cpu_seconds)
                    rays = image.rays
            median = {k: statistics.median(v) for k, v in times.items()}
            gpu_pairs = 2 * int(gbuffer.valid.sum()) * len(vpls)
            row = {
                "size": list(size),
                "vpls": len(vpls),
                "tau": tau,
                "rays": rays,
                "pairs": pairs,
                "serial_s": median["serial"],
                "parallel_s": median["parallel"],
                "parallel_over_serial": median["parallel"] / median["serial"],
                "gpu_s": median["gpu"],
                "cpu_s": median["cpu"],
                "gpu_ns_per_pair": 1e9 * median["gpu"] / gpu_pairs,
                "full_visibility_ns_per_ray": 1e9 * full.wall_seconds / max(full.rays, 1),
            }
            rows.append(row)
            print(json.dumps(row))
    per_pair = statistics.median(r["gpu_ns_per_pair"] for r in rows)
    per_ray = statistics.median(r["full_visibility_ns_per_ray"] for r in rows)
    out = {
        "machine": f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores, llvmpipe",
        "repeats": args.repeats,
        "rows": rows,
        "pairs_per_ray": per_ray / per_pair,
    }
    path = Path(__file__).with_name("results_vpl.json")
    path.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(f"pairs per ray {per_ray / per_pair:.1f}; wrote {path}")


if __name__ == "__main__":
    main()
