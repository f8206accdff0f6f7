"""Thesis II's fixed point against its safeguarded variant (issue 25 §8): p99 hit-point
angle of ``fixed_point:N`` and ``guarded:N`` for N = 0…6 over a reflector's camera
pixels, with exact distances (what the search does, no texels) and on the cube map traced
at the reference point's resolution, on the default scene's two mirrors and on a
cluttered room (6 × 2.8 × 4.2 m, a 0.4 m silver ball, a pillar, a stool and an orb
between it and the walls). Deterministic (no timing): writes
benchmarks/results_guarded.json.

    .venv/bin/python benchmarks/bench_guarded.py
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from shadefit import geometry, reflect
from shadefit.fresnel import float64
from shadefit.reports import load_scene

ITERATIONS = range(7)
CLUTTERED: dict[str, Any] = {
    "name": "cluttered",
    "effects": [],
    "materials": {"silver": {"metal": "Ag"}},
    "room": {"min": [-3.0, 0.0, -2.1], "max": [3.0, 2.8, 2.1], "surface": "walls"},
    "surfaces": {
        "walls": {
            "kind": "emitter",
            "radiance": {
                "pattern": "checker",
                "colours": [[0.8, 0.7, 0.6], [0.2, 0.3, 0.5]],
                "size": 0.4,
            },
        },
        "stone": {"kind": "emitter", "radiance": {"pattern": "constant", "colour": [0.6] * 3}},
        "red": {"kind": "emitter", "radiance": {"pattern": "constant", "colour": [0.9, 0.2, 0.1]}},
        "silver": {"kind": "metal", "material": "silver"},
    },
    "shapes": [
        {
            "name": "ball",
            "kind": "sphere",
            "radius": 0.4,
            "surface": "silver",
            "transform": {"translate": [0.0, 1.1, 0.0]},
        },
        {
            "name": "pillar",
            "kind": "box",
            "size": [0.35, 2.8, 0.35],
            "surface": "stone",
            "transform": {"translate": [1.1, 1.4, -0.6]},
        },
        {
            "name": "stool",
            "kind": "box",
            "size": [0.5, 0.6, 0.5],
            "surface": "red",
            "transform": {"translate": [-0.9, 0.3, 0.7]},
        },
        {
            "name": "orb",
            "kind": "sphere",
            "radius": 0.25,
            "surface": "red",
            "transform": {"translate": [-1.2, 1.6, -0.9]},
        },
    ],
    "camera": {
        "position": [0.0, 1.5, 2.0],
        "look_at": [0.0, 1.1, 0.0],
        "fov": 40.0,
        "resolution": [240, 180],
    },
    "points": {"ball": {"position": [0.0, 1.1, 0.0], "cube_size": 128}},
}


def _study(scene: geometry.SceneGeometry, shape: str, point: str) -> dict[str, Any]:
    compiled = scene.compile()
    environment = compiled.without_reflectors()
    camera = geometry.view_set(scene, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    reference = scene.point(point)
    origin = np.asarray(reference.position, np.float64)
    room = (np.asarray(scene.room_min, np.float64), np.asarray(scene.room_max, np.float64))
    samples = reflect.camera_samples(
        environment, origin, image, camera.views[0].eye, compiled.shape_names.index(shape)
    )
    with float64():
        exact = reflect.ExactEnvironment(geometry.scene_arrays(environment), jnp.asarray(origin))
    cube = reflect.cube_map(
        geometry.traced_set(geometry.view_set(scene, compiled, f"cube:{point}"))
    )
    out: dict[str, Any] = {
        "rays": len(samples),
        "cube_size": reference.cube_size,
        # Rays whose true hit the reference point cannot see: no lookup finds those.
        "hidden_share": float(np.mean(samples.hidden)),
    }
    for label, env in (("exact", exact), ("map", cube)):
        for method in ("fixed_point", "guarded"):
            out[f"{method} {label}"] = [
                reflect.measure(reflect.Method(method, n), env, samples, origin, room).p99_angle
                for n in ITERATIONS
            ]
    return out


def main() -> None:
    default = load_scene().geometry
    cluttered = load_scene(CLUTTERED).geometry
    assert default is not None and cluttered is not None
    results = {
        "iterations": list(ITERATIONS),
        "metric": "p99 angle (degrees) over the reflector's camera pixels",
        "default gold_ball": _study(default, "gold_ball", "gold"),
        "default silver_ball": _study(default, "silver_ball", "silver"),
        "cluttered ball": _study(cluttered, "ball", "ball"),
    }
    path = Path(__file__).with_name("results_guarded.json")
    path.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    for name, study in results.items():
        if isinstance(study, dict):
            for key, values in study.items():
                if isinstance(values, list):
                    print(f"{name:22s} {key:18s} " + " ".join(f"{v:6.3f}" for v in values))


if __name__ == "__main__":
    main()
