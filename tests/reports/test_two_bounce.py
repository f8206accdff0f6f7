"""Two bounces (issue 29): two metal spheres facing each other, each ``bounces = 2``.
The second-pass map's texels on the other sphere, shaded by its lookup on a fine map of
its own, against the exact two-bounce radiance traced from the point in the same
directions (a second algorithm: rays, not maps); and a run that reports the share of
pixels that see the other reflector, chooses on the second-pass map against the exact
two-bounce trace, gates on the GPU, and writes samples from which its statistics
recompute."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shadefit import geometry, reflect
from shadefit.cli import main
from shadefit.fresnel import ColourSettings, float64, load_metal, rgb_reflectance
from shadefit.reports import load_scene
from shadefit.reports._two_bounce import Bouncer, two_bounce_map
from tests.reports.rooms import CHECKER_ROOM, write_scene

SCENE = (
    """name = "facing"
effects = ["fresnel", "reflect"]
[fresnel]
models = ["schlick", "f82"]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.gold]
metal = "Au"
[materials.silver]
metal = "Ag"
[reflect]
budget = { p99_angle = 30.0, radiance_rmse = 0.3 }
methods = ["classical", "fixed_point:2", "robust:8x2"]
[reflect.reflectors.left]
point = "l"
bounces = 2
[reflect.reflectors.right]
point = "r"
bounces = 2
"""
    + CHECKER_ROOM
    + """[surfaces.gold]
kind = "metal"
material = "gold"
[surfaces.silver]
kind = "metal"
material = "silver"
[[shapes]]
name = "left"
kind = "sphere"
radius = 0.3
surface = "gold"
transform = { translate = [-0.4, 1.2, 0.0] }
[[shapes]]
name = "right"
kind = "sphere"
radius = 0.3
surface = "silver"
transform = { translate = [0.4, 1.2, 0.0] }
[camera]
position = [0.0, 1.4, 1.8]
look_at = [0.0, 1.2, 0.0]
fov = 45.0
resolution = [64, 48]
[points.l]
position = [-0.4, 1.2, 0.0]
cube_size = 32
[points.r]
position = [0.4, 1.2, 0.0]
cube_size = 32
"""
)


def test_the_second_pass_agrees_with_the_exact_two_bounce_trace(tmp_path: Path) -> None:
    scene = load_scene(write_scene(tmp_path, SCENE)).geometry
    assert scene is not None
    compiled = scene.compile()
    environment = compiled.without_reflectors()
    left, right = compiled.shape_names.index("left"), compiled.shape_names.index("right")
    point_l, point_r = np.array([-0.4, 1.2, 0.0]), np.array([0.4, 1.2, 0.0])
    fine = geometry.ViewSet(
        "cube:r",
        tuple(geometry.cube_views(tuple(point_r), 256)),
        environment,  # type: ignore[arg-type]
    )
    other = Bouncer(
        right,
        reflect.cube_map(geometry.traced_set(fine)),
        point_r,
        reflect.Method.parse("robust:16x4"),
        "Ag",
    )
    views = geometry.ViewSet(
        "cube:l",
        tuple(geometry.cube_views(tuple(point_l), 32)),
        environment,  # type: ignore[arg-type]
    )
    room = (np.array(scene.room_min), np.array(scene.room_max))
    cube, position, normal, towards, texels = two_bounce_map(
        views, compiled, left, [other], room, ColourSettings()
    )
    assert 0.01 < texels.mean() < 0.2  # the right sphere fills part of the left's map
    assert np.all(np.asarray(cube.shape).reshape(-1)[texels] == right)
    # the exact answer along the same directions: trace to the sphere, reflect, trace on
    on_sphere = geometry.trace(
        compiled.without(compiled.reflector & (np.arange(len(compiled.shape_names)) != right)),
        point_l,
        towards,
    )
    np.testing.assert_allclose(on_sphere.point, position, atol=1e-9)
    np.testing.assert_allclose(on_sphere.normal, normal, atol=1e-9)
    cos = np.clip(-np.sum(towards * on_sphere.normal, axis=1), 0, 1)
    mirror = towards + 2 * cos[:, None] * on_sphere.normal
    seen = geometry.trace(environment, on_sphere.point + 1e-7 * on_sphere.normal, mirror)
    with float64():
        exact = seen.radiance * np.asarray(
            rgb_reflectance(load_metal("Ag").constants, cos, ColourSettings())
        )
    shaded = np.asarray(cube.rgba).reshape(-1, 4)[texels, :3]
    difference = np.max(np.abs(shaded - exact), axis=1)
    # the lookup reads the fine map's texel where the true hit lands: a checker edge
    # between them flips a few texels, the rest agree to the map's sampling
    assert np.mean(difference < 1e-6) > 0.9
    assert np.mean(difference > 0.05) < 0.05


@pytest.mark.gl
def test_a_two_bounce_run_reports_the_share_and_chooses_on_the_second_pass(
    tmp_path: Path,
) -> None:
    out = tmp_path / "out"
    command = ["run", str(write_scene(tmp_path, SCENE)), "--out", str(out), "--quiet"]
    assert main([*command, "--no-studies"]) == 0  # the second pass is no study
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    reflectors: dict[str, Any] = results["effects"]["reflect"]["reflectors"]
    for name, r in reflectors.items():
        two = r["second_bounce"]
        assert r["bounces"] == 2 and two is not None, name
        assert 0.0 < two["sees_another_reflector"] < 0.5
        assert set(two["shaded_by"]) == {"left", "right"} - {name}
        one = two["one_bounce_choice"]
        # the second pass helps the same method: its error on the second-pass map is
        # below the one-bounce map's, against the same two-bounce trace
        assert (
            r["candidates"][one]["radiance_rmse"]
            < two["one_bounce_map_on_two_bounces"]["radiance_rmse"]
        )
        samples = np.load(out / r["samples_file"])
        origin = samples["origin"]
        for knob, c in r["candidates"].items():
            rad = samples[f"radiance_{knob.replace(':', '_')}"]
            rmse = np.sqrt(np.mean((rad - samples["hit_radiance"]) ** 2))
            assert rmse == pytest.approx(c["radiance_rmse"], rel=1e-9, abs=1e-12)
            found = samples[f"found_{knob.replace(':', '_')}"]
            angle = reflect.angles_between(found - origin, samples["hit"] - origin)
            assert np.percentile(angle, 99) == pytest.approx(c["p99_angle"], rel=1e-9, abs=1e-12)
        other = "right" if name == "left" else "left"
        other_id = 6 + ["left", "right"].index(other)  # the room's six faces come first
        assert np.mean(samples["hit_shape"] == other_id) == pytest.approx(
            two["sees_another_reflector"], abs=1e-12
        )
    rows = [r for r in results["gate"] if r["effect"] == "reflect"]
    assert rows and all(r["passed"] for r in rows)
