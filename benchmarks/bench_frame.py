"""Benchmark: the frame's cost on the shipped default scene (issue 28).

    .venv/bin/python benchmarks/bench_frame.py [--repeats 3] [--out FILE]

receivers
    each clustering receiver's frame reference (:func:`clustering.frame_reference`) at
    every one of its camera pixels, computed with the run cache off (what a first run
    pays): its pixels, seconds and milliseconds per pixel, median of ``--repeats``.
pass
    the rest of the frame in a run whose references are cached: the mirrors' split
    renders, the three images' GPU passes, FLIP and the image files (the run's ``frame``
    phase, from its progress messages), median of ``--repeats`` runs in this process.

Figures are medians of one run of this script (benchmarks/results_frame.json).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import statistics
import time
from pathlib import Path

HERE = Path(__file__).parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "results_frame.json"))
    args = parser.parse_args()

    from shadefit import __version__, clustering, fresnel, geometry, glrun, reports
    from shadefit.data import memo
    from shadefit.reports._clustering_effect import _camera_points, _fresnel_table

    fresnel.enable_compilation_cache()
    scene = reports.load_scene()
    assert scene.geometry is not None and scene.geometry.camera is not None
    setup = next(s for s in scene.setups if s.effect == "clustering")
    compiled = scene.geometry.compile()
    names = compiled.shape_names
    dropped = compiled.reflector.copy()
    for r in setup.receivers:  # type: ignore[attr-defined]
        dropped[names.index(r.shape)] = True
    environment = compiled.without(dropped)
    camera = geometry.view_set(scene.geometry, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    eye = camera.views[0].eye
    receivers: dict[str, dict[str, float | str]] = {}
    memo.disable()
    for r in setup.receivers:  # type: ignore[attr-defined]
        pixel, _, x, normal, view = _camera_points(image, eye, names.index(r.shape), None)
        table = _fresnel_table(r.metal, scene.settings) if r.lobe.glossy else None
        point = scene.geometry.point(r.point)
        seconds = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            clustering.frame_reference(
                environment, point.position, point.cube_size, r.lobe, x, normal, view, table
            )
            seconds.append(time.perf_counter() - t0)
        median = statistics.median(seconds)
        receivers[r.shape] = {
            "lobe": r.lobe.name,
            "pixels": len(pixel),
            "seconds": median,
            "ms_per_pixel": 1e3 * median / len(pixel),
        }
        print(r.shape, receivers[r.shape], flush=True)
    memo.disable(False)
    frame_seconds = []
    for _ in range(args.repeats):
        marks: list[tuple[str, float]] = []

        def mark(message: str, marks: list[tuple[str, float]] = marks) -> None:
            marks.append((message.split(" ")[0], time.perf_counter()))

        reports.run_scene(scene, None, "bench_frame", __version__, mark)
        marks.append(("end", time.perf_counter()))
        frame_seconds.append(
            sum(b[1] - a[1] for a, b in itertools.pairwise(marks) if a[0] == "frame:")
        )
    pixels = sum(int(v["pixels"]) for v in receivers.values())
    total = sum(float(v["seconds"]) for v in receivers.values())
    document = {
        "machine": f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores",
        "device": glrun.gl_context().info.describe(),
        "shadefit_version": __version__,
        "repeats": args.repeats,
        "receivers": receivers,
        "receiver_pixels": pixels,
        "receiver_seconds": total,
        "frame_pass_seconds_warm": statistics.median(frame_seconds),
        "frame_pass_seconds_each": frame_seconds,
    }
    Path(args.out).write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(document, indent=1))


if __name__ == "__main__":
    main()
