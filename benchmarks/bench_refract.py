"""Refraction by distance impostors against the exact trace (issue 29): a glass sphere
(radius 0.3 m) and a glass cube (0.5 m) in the default room, where the silver ball is
(the room's map rendered from the silver point without the metals, 6 x 128²), seen
through the default camera's pixels (480 x 270). Deterministic (no timing): writes
benchmarks/results_refract.json; docs/reflect.md "Refraction" quotes it.

- ``methods``: every exit search (with the environment's fixed_point:2) and a few
  environment lookups, N-BK7's dispersion (n at each channel's wavelength,
  fresnel.channel_wavelengths), glass map 6 x 64²;
- ``iterations``: the exit searches' step counts 0-4 on the cube (a sphere's exit is
  exact from the start: its chord);
- ``resolution``: the glass map's side 16-256;
- ``index``: n = 1.4-2.4 (one n for every channel) and the glass's size: the p99 angle,
  the transmitted RMSE and the share of pixels with a total internal reflection.

    .venv/bin/python benchmarks/bench_refract.py
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from shadefit import geometry, reflect
from shadefit.fresnel import ColourSettings, channel_wavelengths, load_glass
from shadefit.reports import load_scene

CENTRE = (0.0, 1.0, -0.8)  # the default scene's silver ball
ENVIRONMENT = "fixed_point:2"
EXITS = ("box", "fixed_point:0", "fixed_point:2", "guarded:3", "secant:2", "robust:8x2")
ENVIRONMENTS = ("classical", "box", "fixed_point:2", "secant:2", "robust:8x2")
MAP_SIZE = 64
RESOLUTIONS = (16, 32, 64, 128, 256)
INDICES = (1.4, 1.6, 1.8, 2.0, 2.4)
SIZES = (0.15, 0.3, 0.5)  # sphere radius; the cube's half side


def _sphere(size: float) -> geometry.GlassSphere:
    return geometry.GlassSphere(CENTRE, size)


def _cube(size: float) -> geometry.GlassBox:
    c = np.asarray(CENTRE)
    return geometry.GlassBox(tuple(c - size), tuple(c + size))  # type: ignore[arg-type]


class Study:
    def __init__(self) -> None:
        scene = load_scene().geometry
        assert scene is not None and scene.camera is not None
        compiled = scene.compile()
        self.room = compiled.without_reflectors()
        self.probe = np.asarray(scene.point("silver").position, np.float64)
        self.box = (np.asarray(scene.room_min, np.float64), np.asarray(scene.room_max, np.float64))
        self.room_map = reflect.cube_map(
            geometry.traced_set(geometry.view_set(scene, compiled, "cube:silver"))
        )
        self.rays = geometry.view_rays(geometry.camera_view(scene.camera))
        self.maps: dict[Any, reflect.CubeMap] = {}

    def measure(
        self,
        glass: geometry.GlassSphere | geometry.GlassBox,
        knobs: tuple[str, ...],
        etas: tuple[float, float, float],
        size: int = MAP_SIZE,
    ) -> dict[str, Any]:
        samples = reflect.glass_samples(glass, *self.rays)
        reference = reflect.glass_reference(glass, self.room, samples, etas)
        key = (glass, size)
        if key not in self.maps:
            self.maps[key] = reflect.glass_map(glass, size)
        out: dict[str, Any] = {"pixels": len(samples)}
        for knob in knobs:
            metrics = reflect.refract_measure(
                reflect.RefractMethod.parse(knob),
                self.maps[key],
                glass,
                self.room_map,
                self.probe,
                self.box,
                samples,
                etas,
                reference,
            ).metrics
            out[knob] = {k: round(v, 5) for k, v in metrics.as_dict().items()}
            print(f"  {type(glass).__name__} {size:4d} {etas[1]:.3f} {knob:28s} {out[knob]}")
        return out


def main() -> None:
    study = Study()
    bk7 = load_glass("BK7")
    wavelengths = channel_wavelengths(ColourSettings())
    etas = tuple(float(n) for n in bk7.index(np.asarray(wavelengths)))
    exits = ("classical", *(f"{e}/{ENVIRONMENT}" for e in EXITS))
    environments = {"sphere": "fixed_point:0", "cube": "robust:8x2"}
    results: dict[str, Any] = {
        "scene": "data/scene.toml without its mirrors; glass centred at the silver ball",
        "glass": {"key": "BK7", "channel_nm": wavelengths, "eta": etas},
        "room_map": 128,
        "metrics": "p99_angle degrees from the probe; RMSE over channels and pixels",
    }
    for label, glass in (("sphere", _sphere(0.3)), ("cube", _cube(0.25))):
        knobs = exits + tuple(f"{environments[label]}/{e}" for e in ENVIRONMENTS)
        results[f"methods {label}"] = study.measure(glass, tuple(dict.fromkeys(knobs)), etas)  # type: ignore[arg-type]
    searches = ("fixed_point", "guarded", "secant")
    results["iterations cube"] = study.measure(
        _cube(0.25),
        tuple(f"{m}:{n}/{ENVIRONMENT}" for m in searches for n in range(5)),
        etas,  # type: ignore[arg-type]
    )
    for label, glass in (("sphere", _sphere(0.3)), ("cube", _cube(0.25))):
        knob = f"{environments[label]}/{ENVIRONMENT}"
        results[f"resolution {label}"] = {
            str(n): study.measure(glass, (knob,), etas, n)[knob]
            for n in RESOLUTIONS  # type: ignore[arg-type]
        }
    for label, make in (("sphere", _sphere), ("cube", _cube)):
        knob = f"{environments[label]}/{ENVIRONMENT}"
        table: dict[str, Any] = {}
        for size in SIZES:
            for n in INDICES:
                table[f"{size} {n}"] = study.measure(make(size), ("classical", knob), (n, n, n))
        results[f"index {label}"] = table
    path = Path(__file__).with_name("results_refract.json")
    path.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
