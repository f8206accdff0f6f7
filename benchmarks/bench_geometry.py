"""Benchmark: the geometry issue's engines on the shipped default room.

    .venv/bin/python benchmarks/bench_geometry.py [--repeats 5] [--out FILE]

rays
    10^6 random rays (origins uniform in the room outside every solid, directions
    uniform on the sphere) traced warm by the JAX tracer (float64, every primitive
    tested) and by Embree (float32, BVH, split over the cores), on the triangulated
    environment (the room and the crates; the metal spheres are exact in JAX and have no
    triangles), and by the JAX tracer on the whole scene (with the spheres).
meshes
    rays/s of the float64 tracer against the triangle count: the default room's
    environment with one icosphere (20·4^k triangles, k = 1…8: 80 to 1.3 M) added as a
    shape of its own, traced warm from the same random origins (those inside the ball
    moved out) the accelerated way (Embree's candidate re-tested in float64,
    geometry/_tracer.py) and, up to 5120 triangles, the direct way (every primitive);
    with the time to build the BVH and the neighbour table. ``--rays`` for the
    accelerated way (default 10^6; the direct way gets a tenth).
gpu
    wall time, with glFinish, to rasterise the environment's cube map at 128, 256 and
    512 texels a face (six passes, four float targets each, read back) and the camera
    G-buffer at 1280×720 (spheres as impostors), warm (programs compiled), on whatever
    GL the machine has (llvmpipe without a GPU).

Medians of ``--repeats`` runs, written to benchmarks/results_geometry.json; ratios are
taken within this one run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
RAYS = 1_000_000


def _median(function: object, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default=str(HERE / "results_geometry.json"))
    parser.add_argument("--rays", type=int, default=RAYS, help="rays of the mesh curve")
    parser.add_argument("--largest", type=int, default=8, help="the finest icosphere's k")
    args = parser.parse_args()

    from shadefit import geometry, glrun
    from shadefit.reports import load_scene

    room = load_scene().geometry
    assert room is not None and room.camera is not None
    compiled = room.compile()
    environment = compiled.without_reflectors()
    rng = np.random.default_rng(1)
    low, high = np.array(room.room_min), np.array(room.room_max)
    origins = rng.uniform(low + 0.01, high - 0.01, (RAYS, 3))
    solid = np.zeros(RAYS, bool)
    for shape in room.shapes:
        if shape.kind == "box":
            lo, hi = geometry.shape_bounds(shape)
            box = np.all((origins > lo) & (origins < hi), axis=1)
            solid[box] |= [geometry.shape_contains(shape, p) for p in origins[box]]
    origins[solid] = (low + high) / 2
    directions = rng.normal(size=(RAYS, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)

    arrays_env = geometry.scene_arrays(environment)
    arrays_all = geometry.scene_arrays(compiled)
    geometry.trace(arrays_env, origins[:1000], directions[:1000])  # compile
    geometry.trace(arrays_all, origins[:1000], directions[:1000])
    jax_env = _median(lambda: geometry.trace(arrays_env, origins, directions), args.repeats)
    jax_all = _median(lambda: geometry.trace(arrays_all, origins, directions), args.repeats)
    soup, _ = environment.soup()
    tracer = geometry.EmbreeTracer(soup)
    tracer.closest(origins[:1000], directions[:1000])
    embree = _median(lambda: tracer.closest(origins, directions), args.repeats)

    meshes = _mesh_curve(environment, origins[: args.rays], directions[: args.rays], args)

    gl = glrun.gl_context()
    cube = {}
    for size in (128, 256, 512):
        views = geometry.cube_views(room.points[0].position, size)
        geometry.gpu_images(environment, views)  # compile, warm
        cube[str(size)] = _median(lambda v=views: geometry.gpu_images(environment, v), args.repeats)
    camera = dataclasses.replace(room.camera, resolution=(1280, 720))
    view = geometry.camera_view(camera)
    geometry.gpu_images(compiled, [view])
    gbuffer = _median(lambda: geometry.gpu_images(compiled, [view]), args.repeats)

    result = {
        "machine": f"{platform.machine()}, {len(os.sched_getaffinity(0))} cores",
        "gl": gl.info.describe(),
        "repeats": args.repeats,
        "rays": RAYS,
        "environment_triangles": len(environment.triangles),
        "jax_environment_rays_per_s": RAYS / jax_env,
        "jax_whole_scene_rays_per_s": RAYS / jax_all,
        "embree_environment_rays_per_s": RAYS / embree,
        "embree_over_jax": jax_env / embree,
        "meshes": meshes,
        "cube_map_s": cube,
        "gbuffer_1280x720_s": gbuffer,
    }
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=1))


def _mesh_curve(
    environment: object, origins: np.ndarray, directions: np.ndarray, args: argparse.Namespace
) -> list[dict[str, object]]:
    """Rays/s against the triangle count (module docstring, meshes)."""
    import trimesh

    from shadefit import geometry
    from shadefit.geometry import _tracer

    centre, radius = np.array([0.3, 1.0, -0.4]), 0.45
    inside = np.linalg.norm(origins - centre, axis=1) < radius + 0.01
    origins = origins.copy()
    origins[inside] = centre + np.array([0.0, 0.0, radius + 0.3])
    rows = []
    direct_limit = _tracer.DIRECT_TRIANGLES
    for level in range(1, args.largest + 1):
        ball = trimesh.creation.icosphere(subdivisions=level, radius=radius)
        mesh = np.asarray(ball.vertices)[np.asarray(ball.faces)] + centre
        scene = dataclasses.replace(
            environment,
            triangles=np.concatenate([environment.triangles, mesh]),
            triangle_uvs=np.concatenate([environment.triangle_uvs, np.zeros((len(mesh), 3, 2))]),
            triangle_shape=np.concatenate(
                [environment.triangle_shape, np.zeros(len(mesh), np.int32)]
            ),
            triangle_facet=np.concatenate(
                [environment.triangle_facet, np.arange(len(mesh), dtype=np.int32) + 10**6]
            ),
        )
        arrays = geometry.scene_arrays(scene)
        row: dict[str, object] = {"triangles": int(arrays.triangles.shape[0])}
        _tracer.DIRECT_TRIANGLES = 0  # the accelerated way at every size
        start = time.perf_counter()
        _tracer._built(arrays)
        row["build_s"] = time.perf_counter() - start
        geometry.trace(arrays, origins[:1000], directions[:1000])  # compile
        seconds = _median(lambda a=arrays: geometry.trace(a, origins, directions), args.repeats)
        row["accelerated_rays_per_s"] = len(origins) / seconds
        if len(mesh) <= 5120:
            _tracer.DIRECT_TRIANGLES = 10**9
            few = max(1000, len(origins) // 10)
            geometry.trace(arrays, origins[:1000], directions[:1000])
            o, d = origins[:few], directions[:few]
            seconds = _median(lambda a=arrays, o=o, d=d: geometry.trace(a, o, d), args.repeats)
            row["direct_rays_per_s"] = few / seconds
        _tracer.DIRECT_TRIANGLES = direct_limit
        print(row, flush=True)
        rows.append(row)
    return rows


if __name__ == "__main__":
    main()
