"""Thesis IV's wall time on the shipped Cornell box: the serial path (every GPU batch,
then every CPU batch) against the parallel one (each batch's shadow rays traced on a
worker while the GPU marks the next), at two VPL counts and three settings, interleaved so
that load drifts hit both alike (median of repeats, ratio measured in the same run);
the cost of one GPU pair evaluation against one Embree shadow ray with its NumPy
set-up (render's CPU batches at τ = 0, every pair traced), whose ratio is the run's
``PAIRS_PER_RAY``; and the shipped box's candidates of each count (3 τ × 4 modes, as
``shadefit run`` measures them) rendered one by one against one :func:`vpl.sweep` that
reads full visibility's shadow rays (the run's way; the images are the same).

llvmpipe's "GPU" runs on the same cores as Embree. Each setting is measured twice, in a
process of its own: with every core shared (llvmpipe and Embree each take them all),
and with one core each (``LP_NUM_THREADS=1``, one Embree thread), where the two sides
can overlap as a GPU and a CPU would. The run results' cache is off
(``SHADEFIT_CACHE=off``: it would hand the GPU passes of a repeat back). Writes
benchmarks/results_vpl.json.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_vpl.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

from shadefit import vpl
from shadefit.reports._geometry_scene import read_geometry
from shadefit.reports._schema import read_toml
from shadefit.reports._vpl_scene import parse_mode

SIZE = (64, 64)
COUNTS = (1024, 4096)
#: τ and mode: every pair, the thesis's, and the shipped box's choice.
SETTINGS = ((0.0, "unoccluded", 1), (0.005, "unoccluded", 1), (0.02, "ratio", 8))
EPSILON = 0.01


def measure(repeats: int, workers: int | None) -> list[dict[str, object]]:
    """The rows of one configuration (in this process)."""
    geometry = read_geometry(read_toml(None, "cornell.toml"), ())
    assert geometry is not None and geometry.camera is not None
    scene = vpl.VplScene.from_compiled(geometry.compile(), geometry.lights)
    scene = dataclasses.replace(scene, workers=workers)
    shot = vpl.shoot(scene, max(COUNTS), 1)
    gbuffer = vpl.camera_gbuffer(scene, geometry.camera, SIZE)
    rows = []
    for count in COUNTS:
        vpls = shot.first(count)
        pairs = vpl.nonzero_pairs(gbuffer, vpls, EPSILON)
        vpl.render(scene, gbuffer, vpls, vpl.Settings(0.01, EPSILON), pairs=pairs)  # warm
        for tau, mode, stride in SETTINGS:
            settings = vpl.Settings(tau, EPSILON, mode, stride=stride)
            times: dict[str, list[float]] = {"serial": [], "parallel": [], "gpu": [], "cpu": []}
            rays = 0
            for _ in range(repeats):
                for name, parallel in (("serial", False), ("parallel", True)):
                    image = vpl.render(
                        scene, gbuffer, vpls, settings, parallel=parallel, pairs=pairs
                    )
                    times[name].append(image.wall_seconds)
                    if parallel:
                        times["gpu"].append(image.gpu_seconds)
                        times["cpu"].append(image.cpu_seconds)
                    rays = image.rays
            median = {k: statistics.median(v) for k, v in times.items()}
            gpu_pairs = 2 * int(gbuffer.valid.sum()) * len(vpls)
            row = {
                "size": list(SIZE),
                "vpls": len(vpls),
                "settings": settings.label,
                "rays": rays,
                "pairs": pairs,
                "serial_s": median["serial"],
                "parallel_s": median["parallel"],
                "parallel_over_serial": median["parallel"] / median["serial"],
                "gpu_s": median["gpu"],
                "cpu_s": median["cpu"],
                "gpu_ns_per_pair": 1e9 * median["gpu"] / gpu_pairs,
                "cpu_ns_per_ray": 1e9 * median["cpu"] / max(rays, 1),
            }
            rows.append(row)
    return rows


def measure_sweep(repeats: int) -> list[dict[str, object]]:
    """Each count's candidates of the shipped box: one render each against one sweep
    (interleaved, medians), the sweep reading the rays full visibility kept."""
    table = read_toml(None, "cornell.toml")
    geometry = read_geometry(table, ())
    assert geometry is not None and geometry.camera is not None
    scene = vpl.VplScene.from_compiled(geometry.compile(), geometry.lights)
    shot = vpl.shoot(scene, max(COUNTS), 1)
    gbuffer = vpl.camera_gbuffer(scene, geometry.camera, SIZE)
    modes = [parse_mode(m) for m in table.value["vpl"]["modes"]]
    candidates = [
        vpl.Settings(tau, EPSILON, m.mode, m.p, m.stride)
        for tau in table.value["vpl"]["taus"]
        for m in (modes if tau > 0 else modes[:1])
    ]
    rows = []
    for count in COUNTS:
        vpls = shot.first(count)
        visibility = vpl.Visibility.of(gbuffer, vpls)
        full = vpl.full_visibility(scene, gbuffer, vpls, EPSILON, (len(vpls),), visibility)
        pairs = full[len(vpls)].pairs
        times: dict[str, list[float]] = {"renders": [], "sweep": []}
        for _ in range(repeats):
            times["renders"].append(
                sum(
                    vpl.render(scene, gbuffer, vpls, c, seed=1, pairs=pairs).wall_seconds
                    for c in candidates
                )
            )
            swept = vpl.sweep(
                scene, gbuffer, vpls, candidates, seed=1, pairs=pairs, visibility=visibility
            )
            times["sweep"].append(swept.wall_seconds)
        median = {k: statistics.median(v) for k, v in times.items()}
        rows.append(
            {
                "vpls": len(vpls),
                "candidates": len(candidates),
                "full_visibility_s": full[len(vpls)].wall_seconds,
                "renders_s": median["renders"],
                "sweep_s": median["sweep"],
                "renders_over_sweep": median["renders"] / median["sweep"],
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--one-core-each", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    os.environ["SHADEFIT_CACHE"] = "off"  # every GPU pass runs (glrun.on_device keeps them)
    if args.child:  # one configuration, its rows on stdout
        rows = measure(args.repeats, 1 if args.one_core_each else None)
        print(json.dumps(rows))
        return
    sweeps = measure_sweep(max(1, min(args.repeats, 3)))
    for row in sweeps:
        print("sweep", json.dumps(row))
    configurations = {}
    for name, flag, env in (
        ("shared cores", [], {}),
        ("one core each", ["--one-core-each"], {"LP_NUM_THREADS": "1"}),
    ):
        command = [sys.executable, __file__, "--child", "--repeats", str(args.repeats), *flag]
        done = subprocess.run(
            command, env={**os.environ, **env}, capture_output=True, text=True, check=True
        )
        configurations[name] = json.loads(done.stdout.strip().splitlines()[-1])
        for row in configurations[name]:
            print(name, json.dumps(row))
    rows = configurations["shared cores"]
    per_pair = statistics.median(r["gpu_ns_per_pair"] for r in rows)
    per_ray = statistics.median(
        r["cpu_ns_per_ray"] for r in rows if r["settings"].startswith("τ=0 ")
    )
    out = {
        "machine": f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores, llvmpipe",
        "repeats": args.repeats,
        "rows": rows,
        "one_core_each": configurations["one core each"],
        "pairs_per_ray": per_ray / per_pair,
        "sweeps": sweeps,
    }
    path = Path(__file__).with_name("results_vpl.json")
    path.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
    print(f"pairs per ray {per_ray / per_pair:.1f}; wrote {path}")


if __name__ == "__main__":
    main()
