"""The reflect effect in scene files and in ``shadefit run``: bad tables named with file,
line and field before any work; a small run that chooses, emits one file with the
Fresnel functions it calls, gates on the GPU, and writes sample rays from which every
statistic of results.json can be recomputed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shadefit import reflect
from shadefit.cli import main
from shadefit.fresnel import DataError
from shadefit.reports import load_scene
from tests.reports.rooms import CHECKER_ROOM, write_scene

SCENE = (
    """name = "mirror"
effects = ["fresnel", "reflect"]
[fresnel]
models = ["schlick", "f82"]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.gold]
metal = "Au"
[reflect]
budget = { p99_angle = 1.0, radiance_rmse = 0.3 }
methods = ["classical", "box", "fixed_point:1", "fixed_point:2", "robust:8x2"]
[reflect.reflectors.ball]
point = "p"
"""
    + CHECKER_ROOM
    + """[surfaces.gold]
kind = "metal"
material = "gold"
[[shapes]]
name = "ball"
kind = "sphere"
radius = 0.3
surface = "gold"
transform = { translate = [0.0, 1.2, 0.0] }
[[shapes]]
name = "crate"
kind = "box"
size = [0.5, 0.5, 0.5]
surface = "wall"
transform = { translate = [1.0, 0.25, -1.0] }
[camera]
position = [0.0, 1.4, 1.6]
look_at = [0.0, 1.2, 0.0]
fov = 40.0
resolution = [64, 48]
[points.p]
position = [0.0, 1.2, 0.0]
cube_size = 32
"""
)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            '[reflect.reflectors.ball]\npoint = "p"',
            '[reflect.reflectors.crate]\npoint = "p"',
            r"`reflect.reflectors.crate`: 'crate' has surface 'wall' \(emitter\), not a metal",
        ),
        (
            "[reflect.reflectors.ball]",
            "[reflect.reflectors.bowl]",
            r"`reflect.reflectors.bowl`: no shape 'bowl' \(the scene has: ball, crate\)",
        ),
        (
            'point = "p"',
            'point = "q"',
            r"`reflect.reflectors.ball.point`: no reference point 'q' \(the scene has: p\)",
        ),
        (
            "p99_angle = 1.0",
            "p99_angle = 0.0",
            r"`reflect.budget.p99_angle`: expected a finite positive number",
        ),
        (
            "p99_angle = 1.0",
            "p99_angle = nan",
            r"`reflect.budget.p99_angle`: expected a finite positive number",
        ),
        (
            'effects = ["fresnel", "reflect"]',
            'effects = ["reflect"]',
            r"`effects`: reflect calls the fresnel effect's shader functions",
        ),
        ('"robust:8x2"]', '"robust:8"]', r"`reflect.methods.4`: .*robust:STEPSxN"),
        ('"robust:8x2"]', '"mirror:2"]', r"`reflect.methods.4`: unknown method 'mirror'"),
        ("[camera]\n", "[unused]\n", r"unknown key"),
        (
            'point = "p"',
            'point = "p"\nbounces = 2',
            r"`reflect.reflectors.ball.bounces`: bounces = 2 shows the other reflectors",
        ),
        (  # a metal surface may not be a glass material (issue 29)
            '[materials.gold]\nmetal = "Au"',
            '[materials.gold]\nglass = "BK7"',
            r"`surfaces.gold.material`: material 'gold' is a glass: a metal surface needs a metal",
        ),
        (
            'point = "p"',
            'point = "p"\nbounces = 3',
            r"`reflect.reflectors.ball.bounces`: expected a whole number in \[1, 2\]",
        ),
    ],
)
def test_bad_reflect_tables_name_file_line_and_field(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    assert old in SCENE
    with pytest.raises(DataError, match=message) as error:
        load_scene(write_scene(tmp_path, SCENE.replace(old, new, 1)))
    assert "scene.toml" in str(error.value)


def test_reflect_needs_a_camera_and_a_room(tmp_path: Path) -> None:
    start, end = SCENE.index("[camera]"), SCENE.index("[points.p]")
    no_camera = SCENE[:start] + SCENE[end:]
    with pytest.raises(DataError, match=r"`reflect`: reflect samples the reflectors' pixels"):
        load_scene(write_scene(tmp_path, no_camera))
    head = SCENE[: SCENE.index("[room]")]
    with pytest.raises(DataError, match="reflect needs the scene's geometry"):
        load_scene(
            write_scene(tmp_path, head.replace('[reflect.reflectors.ball]\npoint = "p"\n', ""))
        )


def test_gate_files_send_reflect_to_its_scene(tmp_path: Path) -> None:
    gate = tmp_path / "gate.toml"
    gate.write_text('[gate]\neffects = ["reflect"]\n[reflect]\nbudget = 1\n', encoding="utf-8")
    from shadefit.reports import load_budgets

    with pytest.raises(DataError, match=r"reflect is gated through its scene"):
        load_budgets(gate)


@pytest.mark.gl
def test_a_run_chooses_emits_gates_and_writes_recomputable_samples(tmp_path: Path) -> None:
    """The choice, the shader, the gate and the samples file (the studies, which none of
    these reads, are run by tests/reports/test_no_studies.py)."""
    out = tmp_path / "out"
    command = ["run", str(write_scene(tmp_path, SCENE)), "--out", str(out), "--quiet"]
    assert main([*command, "--no-studies"]) == 0
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    ball = results["effects"]["reflect"]["reflectors"]["ball"]
    chosen = ball["chosen"]
    # the cheapest within budget: nothing cheaper meets it
    reads = ball["candidates"][chosen]["reads"]
    for knob, c in ball["candidates"].items():
        meets = c["p99_angle"] <= 1.0 and c["radiance_rmse"] <= 0.3
        assert not (meets and c["reads"] < reads), knob
    glsl = (out / "fresnel.glsl").read_text(encoding="utf-8")
    assert "vec3 reflect_ball(samplerCube environment" in glsl and "fresnel_au(cos_theta)" in glsl
    assert f"sf_reflect_{chosen.partition(':')[0]}(" in glsl
    rows = [r for r in results["gate"] if r["effect"] == "reflect"]
    assert {r["check"] for r in rows} == {"finite", "mirror", "p99_angle", "radiance_rmse"}
    assert all(r["passed"] for r in rows)
    # every statistic from the NPZ alone
    samples = np.load(out / ball["samples_file"])
    origin = samples["origin"]
    for knob, c in ball["candidates"].items():
        found = samples[f"found_{knob.replace(':', '_')}"]
        hit = samples["hit"]
        angle = reflect.angles_between(found - origin, hit - origin)
        assert np.percentile(angle, 99) == pytest.approx(c["p99_angle"], rel=1e-9, abs=1e-12)
        rad = samples[f"radiance_{knob.replace(':', '_')}"]
        rmse = np.sqrt(np.mean((rad - samples["hit_radiance"]) ** 2))
        assert rmse == pytest.approx(c["radiance_rmse"], rel=1e-9, abs=1e-12)
    gpu = ball["gpu"]["metrics"]
    angle = reflect.angles_between(samples["found_gpu"] - origin, samples["hit"] - origin)
    assert np.percentile(angle, 99) == pytest.approx(gpu["p99_angle"], rel=1e-6, abs=1e-9)
    # the GPU's radiance RMSE and wrong-surface rates, from what its lookup read
    rmse = np.sqrt(np.mean((samples["radiance_gpu"] - samples["hit_radiance"]) ** 2))
    assert rmse == pytest.approx(gpu["radiance_rmse"], rel=1e-9, abs=1e-12)
    wrong = samples["shape_gpu"] != samples["hit_shape"]
    assert np.mean(wrong) == pytest.approx(gpu["wrong_surface"], abs=1e-12)
    seen = ~samples["hidden"]
    assert np.mean(wrong[seen]) == pytest.approx(gpu["wrong_surface_visible"], abs=1e-12)
    colour = np.sqrt(
        np.mean((samples["colour_gpu"] - samples["hit_radiance"] * samples["fresnel"]) ** 2)
    )
    assert colour == pytest.approx(ball["gpu"]["colour_rmse"], rel=1e-9, abs=1e-12)
    assert (out / "figures" / "reflect_ball_images.png").is_file()
    report = (out / "report.html").read_text(encoding="utf-8")
    assert "distance impostors" in report
