"""Benchmark: the cold main job, ``shadefit run`` on the shipped default scene (issue 5's
target: under 60 s on a 2-core machine without a GPU).

    .venv/bin/python benchmarks/bench_run.py [--repeats 3] [--out FILE]

Each repeat is the whole command in a fresh process with an empty shadefit cache (the
refractiveindex.info database is extracted again): imports, JIT compilation, fits,
SPIR-V, GPU checks, swatches, figures and the page. The phases come from a further fresh
process that runs :func:`reports.run_scene` with a progress callback. Figures are
medians of one run of this script (benchmarks/results_run.json). matplotlib's font cache
is built once per machine before the first repeat and is not counted.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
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
    import reports
    from shadefit import __version__

    marks: list[tuple[str, float]] = [("imports", time.perf_counter())]
    scene = reports.load_scene()
    reports.run_scene(
        scene,
        Path(out),
        "bench_run",
        __version__,
        lambda message: marks.append((message.split(" ")[0], time.perf_counter())),
    )
    marks.append(("end", time.perf_counter()))
    phases = {"imports": marks[0][1] - start}
    names = {
        "fitting": "fits",
        "measuring": "spirv_costs",
        "running": "gpu_checks",
        "rendering": "report",
        "writing": "write",
    }
    for (name, t0), (_, t1) in itertools.pairwise(marks[1:]):
        phases[names.get(name, name)] = t1 - t0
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
    walls = []
    with tempfile.TemporaryDirectory() as scratch:
        for index in range(args.repeats):
            cache = tempfile.mkdtemp(dir=scratch)
            t0 = time.perf_counter()
            subprocess.run(
                [str(SHADEFIT), "run", "--out", f"{scratch}/out{index}", "--quiet"],
                check=True,
                stdout=subprocess.DEVNULL,
                env=_environment(cache),
            )
            walls.append(time.perf_counter() - t0)
        cache = tempfile.mkdtemp(dir=scratch)
        phases = json.loads(
            subprocess.run(
                [sys.executable, __file__, "--child", f"{scratch}/phases"],
                check=True,
                capture_output=True,
                text=True,
                env=_environment(cache),
            ).stdout
        )
        report = Path(scratch, "out0", "report.html").stat().st_size
    import glrun

    result = {
        "what": "shadefit run on data/scene.toml, cold (fresh process, empty cache)",
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
        "gl": glrun.gl_context().info.describe(),
        "python": platform.python_version(),
        "repeats": args.repeats,
        "wall_s": walls,
        "wall_median_s": statistics.median(walls),
        "phases_s": phases,
        "report_html_bytes": report,
        "target_s": 60.0,
    }
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
