"""Benchmark: the main job, ``shadefit run`` on the shipped default scene, in two cases,
and the refusal of a bad scene (issue 27's targets on a 2-core machine without a GPU:
cold at most 40 s, an unchanged scene's second run at most 10 s, a refusal at most 1 s).

    .venv/bin/python benchmarks/bench_run.py [--repeats 3] [--out FILE]

cold
    each repeat the whole command in a fresh process with an empty shadefit cache, as on
    a fresh clone: the refractiveindex.info database is extracted again, every XLA
    executable compiled, every SPIR-V cost measured.
warm
    each repeat the whole command in a fresh process with the caches an earlier run left
    (the extraction cache, XLA's persistent compilation cache, the SPIR-V costs and the
    run results of shadefit.data.memo): the second run of an unchanged scene.
refusal
    ``shadefit run`` of the default scene with one unknown metal, in a fresh process with
    an empty cache (exit 2 before any work).

The phases of each case come from a further fresh process that runs
:func:`reports.run_scene` with a progress callback, as the command line sets it up.
Figures are medians of one run of this script (benchmarks/results_run.json), both cases
interleaved. matplotlib's font cache is built once per machine before the first repeat
and is not counted.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
SHADEFIT = Path(sys.executable).with_name("shadefit")


def child(out: str) -> dict[str, float]:
    """Phase durations of one cold run (in this fresh process)."""
    start = time.perf_counter()
    from shadefit import __version__, fresnel, reports

    fresnel.enable_compilation_cache()  # as the command line does

    marks: list[tuple[str, float]] = [("imports", time.perf_counter())]
    scene = reports.load_scene()
    reports.run_scene(
        scene,
        Path(out),
        "bench_run",
        __version__,
        lambda message: marks.append((message.split(" ")[0], time.perf_counter())),
        workers=reports.figure_workers(),  # as the command line does
    )
    marks.append(("end", time.perf_counter()))
    phases = {"imports": marks[0][1] - start}
    names = {
        "tracing": "geometry_trace",
        "rasterising": "geometry_gpu",
        "fitting": "fits",
        "measuring": "spirv_costs",
        "running": "gpu_checks",
        "rendering": "report",
        "writing": "write",
    }
    for (name, t0), (_, t1) in itertools.pairwise(marks[1:]):
        key = names.get(name, name.rstrip(":"))  # an effect's steps: "reflect: ..."
        phases[key] = phases.get(key, 0.0) + t1 - t0  # every step of a phase, summed
    phases["total"] = marks[-1][1] - start
    return phases


def _environment(cache: str) -> dict[str, str]:
    return os.environ | {"SHADEFIT_CACHE_DIR": cache}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "results_run.json"))
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.child)))
        return
    subprocess.run(  # matplotlib's one-time font cache, outside the timings
        [sys.executable, "-c", "import matplotlib.pyplot"], check=True
    )
    walls: dict[str, list[float]] = {"cold": [], "warm": []}
    phases: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as scratch:

        def run(cache: str, out: str) -> float:
            t0 = time.perf_counter()
            subprocess.run(
                [str(SHADEFIT), "run", "--out", out, "--quiet"],
                check=True,
                stdout=subprocess.DEVNULL,
                env=_environment(cache),
            )
            return time.perf_counter() - t0

        warm_cache = tempfile.mkdtemp(dir=scratch)
        run(warm_cache, f"{scratch}/primed")  # the earlier run whose caches are reused
        for index in range(args.repeats):  # interleaved, so load drift hits both alike
            walls["cold"].append(run(tempfile.mkdtemp(dir=scratch), f"{scratch}/c{index}"))
            walls["warm"].append(run(warm_cache, f"{scratch}/w{index}"))
        for case, cache in (("cold", tempfile.mkdtemp(dir=scratch)), ("warm", warm_cache)):
            phases[case] = json.loads(
                subprocess.run(
                    [sys.executable, __file__, "--child", f"{scratch}/phases_{case}"],
                    check=True,
                    capture_output=True,
                    text=True,
                    env=_environment(cache),
                ).stdout
            )
        report = Path(scratch, "c0", "report.html").stat().st_size
        scene = (HERE.parent / "data" / "scene.toml").read_text(encoding="utf-8")
        bad = Path(scratch, "bad.toml")
        bad.write_text(scene.replace('metal = "Au"', 'metal = "Aux"', 1), encoding="utf-8")
        refusals = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            done = subprocess.run(
                [str(SHADEFIT), "run", str(bad), "--out", f"{scratch}/refused", "--quiet"],
                capture_output=True,
                env=_environment(tempfile.mkdtemp(dir=scratch)),
                check=False,
            )
            refusals.append(time.perf_counter() - t0)
            assert done.returncode == 2, done.stderr
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    from shadefit import glrun

    result = {
        "what": "shadefit run on data/scene.toml: cold (fresh process, empty cache) and "
        "warm (fresh process, the caches of an earlier run)",
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
        "gl": glrun.gl_context().info.describe(),
        "python": platform.python_version(),
        "repeats": args.repeats,
        "cores": len(os.sched_getaffinity(0)),
        "wall_s": walls,
        "wall_median_s": {case: statistics.median(v) for case, v in walls.items()},
        "phases_s": phases,
        "refusal_s": refusals,
        "refusal_median_s": statistics.median(refusals),
        "peak_rss_mb": peak,  # the largest of every run above (the cold ones)
        "report_html_bytes": report,
        "target_s": {"cold": 40.0, "warm": 10.0, "refusal": 1.0},
    }
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
