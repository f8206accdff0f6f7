"""The clustering effect in scene files and in ``shadefit run``: bad tables named with
file, line and field before any work; a small run that chooses, emits one file with the
Fresnel functions its glossy lobe calls, gates on the GPU, and writes the shaded points
from which every statistic of results.json can be recomputed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shadefit.cli import main
from shadefit.fresnel import DataError
from shadefit.reports import load_scene
from tests.reports.rooms import CHECKER_ROOM

SCENE = (
    """name = "glossy"
effects = ["fresnel", "clustering"]
[fresnel]
models = ["schlick", "f82"]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.copper]
metal = "Cu"
[clustering]
budget = { irradiance_error = 0.05, glossy_rmse = 0.05 }
sides = [1, 2, 4, 8]
[clustering.receivers.ball]
point = "p"
lobe = "ggx:0.3"
[clustering.receivers.plaster]
point = "p"
"""
    + CHECKER_ROOM
    + """[surfaces.copper]
kind = "metal"
material = "copper"
[surfaces.white]
kind = "diffuse"
albedo = [0.8, 0.8, 0.8]
[[shapes]]
name = "ball"
kind = "sphere"
radius = 0.3
surface = "copper"
transform = { translate = [-0.4, 1.2, 0.0] }
[[shapes]]
name = "plaster"
kind = "sphere"
radius = 0.25
surface = "white"
transform = { translate = [0.45, 1.2, 0.0] }
[[shapes]]
name = "crate"
kind = "box"
size = [0.5, 0.5, 0.5]
surface = "wall"
transform = { translate = [1.0, 0.25, -1.0] }
[camera]
position = [0.0, 1.4, 1.8]
look_at = [0.0, 1.2, 0.0]
fov = 45.0
resolution = [64, 48]
[points.p]
position = [0.0, 1.5, 0.0]
cube_size = 32
"""
)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "[clustering.receivers.plaster]",
            "[clustering.receivers.crate]",
            r"`clustering.receivers.crate`: 'crate' has surface 'wall' \(emitter\): a receiver",
        ),
        (
            "[clustering.receivers.plaster]",
            "[clustering.receivers.plinth]",
            r"`clustering.receivers.plinth`: no shape 'plinth'",
        ),
        ('lobe = "ggx:0.3"\n', "", r"`clustering.receivers.ball`: .*a glossy lobe"),
        ('lobe = "ggx:0.3"', 'lobe = "diffuse"', r"`clustering.receivers.ball.lobe`: .*is a metal"),
        ('lobe = "ggx:0.3"', 'lobe = "ggx:2"', r"`clustering.receivers.ball.lobe`: .*\(0, 1\]"),
        ('lobe = "ggx:0.3"', 'lobe = "blinn:3"', r"`clustering.receivers.ball.lobe`: unknown lobe"),
        (
            '[clustering.receivers.plaster]\npoint = "p"',
            '[clustering.receivers.plaster]\npoint = "p"\nlobe = "phong:8"',
            r"`clustering.receivers.plaster.lobe`: .*its lobe is diffuse",
        ),
        (
            'point = "p"\nlobe',
            'point = "q"\nlobe',
            r"`clustering.receivers.ball.point`: no reference point 'q'",
        ),
        (
            "sides = [1, 2, 4, 8]",
            "sides = [1, 3]",
            r"`clustering.sides.1`: 3 clusters a side do not divide",
        ),
        (
            "sides = [1, 2, 4, 8]",
            "sides = [0]",
            r"`clustering.sides.0`: expected a whole number in \[1, 64\]",
        ),
        (
            "sides = [1, 2, 4, 8]",
            "sides = [2, 2]",
            r"`clustering.sides.1`: 2 clusters a side is listed twice",
        ),
        (
            "sides = [1, 2, 4, 8]",
            'variants = ["nearest"]',
            r"`clustering.variants.0`: unknown variant",
        ),
        (
            "budget = { irradiance_error = 0.05, glossy_rmse = 0.05 }",
            "budget = { irradiance_error = 0.05 }",
            r"`clustering.receivers.ball`: no glossy_rmse budget",
        ),
        (
            "budget = { irradiance_error = 0.05, glossy_rmse = 0.05 }",
            "budget = { irradiance_error = -1.0 }",
            r"`clustering.budget.irradiance_error`: expected a finite positive",
        ),
        (
            "budget = { irradiance_error = 0.05, glossy_rmse = 0.05 }",
            "budget = { irradiance = 0.05 }",
            r"`clustering.budget.irradiance`: unknown key",
        ),
        (
            'effects = ["fresnel", "clustering"]',
            'effects = ["clustering"]',
            r"`effects`: clustering calls the fresnel effect's shader functions",
        ),
    ],
)
def test_bad_clustering_tables_name_file_line_and_field(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    assert old in SCENE
    with pytest.raises(DataError, match=message) as error:
        load_scene(_write(tmp_path, SCENE.replace(old, new, 1)))
    assert "scene.toml" in str(error.value)


def test_the_default_sides_must_divide_the_cube_map(tmp_path: Path) -> None:
    text = SCENE.replace("sides = [1, 2, 4, 8]\n", "").replace("cube_size = 32", "cube_size = 24")
    with pytest.raises(DataError, match=r"16 clusters a side do not divide .*the default sides"):
        load_scene(_write(tmp_path, text))


def test_clustering_needs_a_camera_and_a_room(tmp_path: Path) -> None:
    start, end = SCENE.index("[camera]"), SCENE.index("[points.p]")
    with pytest.raises(DataError, match=r"`clustering`: clustering shades the receivers"):
        load_scene(_write(tmp_path, SCENE[:start] + SCENE[end:]))
    head = SCENE[: SCENE.index("[clustering.receivers.ball]")]
    with pytest.raises(DataError, match="clustering needs the scene's geometry"):
        load_scene(_write(tmp_path, head + '[clustering.receivers.x]\npoint = "p"\n'))


def test_gate_files_send_clustering_to_its_scene(tmp_path: Path) -> None:
    gate = tmp_path / "gate.toml"
    gate.write_text(
        '[gate]\neffects = ["clustering"]\n[clustering]\nbudget = 1\n', encoding="utf-8"
    )
    from shadefit.reports import load_budgets

    with pytest.raises(DataError, match=r"clustering is gated through its scene"):
        load_budgets(gate)


@pytest.mark.gl
@pytest.mark.slow
def test_a_run_chooses_emits_gates_and_writes_recomputable_points(tmp_path: Path) -> None:
    """The choices, the shader, the gate and the points files (the studies, which none
    of these reads, are run and checked by tests/reports/test_no_studies.py)."""
    out = tmp_path / "out"
    command = ["run", str(_write(tmp_path, SCENE)), "--out", str(out), "--quiet"]
    assert main([*command, "--no-studies"]) == 0
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    part = results["effects"]["clustering"]
    glsl = (out / "fresnel.glsl").read_text(encoding="utf-8")
    for name, metric in (("ball", "glossy_rmse"), ("plaster", "irradiance_error")):
        receiver = part["receivers"][name]
        chosen = receiver["chosen"]
        cost = receiver["candidates"][chosen]["reads"]
        for knob, c in receiver["candidates"].items():  # nothing cheaper meets the budget
            assert not (c[metric] <= 0.05 and c["reads"] < cost), knob
        variant = chosen.partition(":")[0]
        assert f"sf_cluster_{variant}(clusters" in glsl
        # every statistic from the NPZ alone
        points = np.load(out / receiver["samples_file"])
        reference, texel_sum = points["reference"], points["texel_sum"]

        def metric_of(estimate: np.ndarray, against: np.ndarray, metric: str = metric) -> float:
            if metric == "glossy_rmse":
                return float(np.sqrt(np.mean((estimate - against) ** 2)))
            size = np.linalg.norm(against, axis=1)
            return float(np.mean(np.linalg.norm(estimate - against, axis=1) / size))

        for knob, c in receiver["candidates"].items():
            estimate = points[f"estimate_{knob.replace(':', '_')}"]
            value = metric_of(estimate, reference)
            assert value == pytest.approx(c[metric], rel=1e-9, abs=1e-12), knob
            own = receiver["candidates_against_texel_sum"][knob][metric]
            assert metric_of(estimate, texel_sum) == pytest.approx(own, rel=1e-9, abs=1e-12)
        # the two parts of the chosen knob's error: the map's and the clustering's
        parts = receiver["error_parts"]
        assert metric_of(texel_sum, reference) == pytest.approx(parts["map"], rel=1e-9)
        emitted = points[f"estimate_{receiver['emitted'].replace(':', '_')}"]
        assert metric_of(emitted, texel_sum) == pytest.approx(parts["clustering"], rel=1e-9)
        refinement = receiver["reference"]
        assert refinement["factor"] in (4, 8) and refinement["steps"]
        assert refinement["convergence"] == refinement["steps"][-1]["change_from_previous"]
        gpu = points["estimate_gpu"]
        assert np.all(np.isfinite(gpu))
        # the GPU row's statistic from what the GPU computed
        gpu_rows = [r for r in results["gate"] if r["item"] == name and r["check"] == metric]
        assert metric_of(gpu, reference) == pytest.approx(gpu_rows[0]["measured"], rel=1e-9)
        assert (out / "figures" / f"clustering_{name}_images.png").is_file()
    assert "vec3 clustering_ball(sampler2D clusters" in glsl and "fresnel_cu(w.y)" in glsl
    assert "vec3 clustering_plaster(sampler2D clusters" in glsl
    rows = [r for r in results["gate"] if r["effect"] == "clustering"]
    assert {r["check"] for r in rows} == {
        "finite",
        "reduction",
        "mirror",
        "glossy_rmse",
        "irradiance_error",
    }
    assert all(r["passed"] for r in rows)
    assert "clustered cube maps" in (out / "report.html").read_text(encoding="utf-8")
