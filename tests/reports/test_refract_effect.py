"""The refract effect in scene files and in ``shadefit run``: bad tables named with file,
line and field before any work; a small run that chooses the cheapest method within the
budget, emits one file with the refraction functions, gates them on the GPU, and writes
sample rays from which every statistic of results.json is recomputed."""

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
    """name = "glassy"
effects = ["refract"]
[refract]
budget = { p99_angle = 20.0, radiance_rmse = 0.3 }
methods = ["classical", "box/fixed_point:2", "fixed_point:0/fixed_point:2", "robust:8x2/box"]
[refract.glasses.ball]
glass = "BK7"
sphere = { centre = [-0.4, 1.2, 0.0], radius = 0.3 }
point = "p"
map_size = 32
[refract.glasses.cube]
glass = "SF11"
box = { min = [0.2, 0.95, -0.25], max = [0.7, 1.45, 0.25] }
point = "q"
map_size = 32
budget = { p99_angle = 30.0, radiance_rmse = 0.3 }
"""
    + CHECKER_ROOM
    + """[[shapes]]
name = "crate"
kind = "box"
size = [0.5, 0.5, 0.5]
surface = "wall"
transform = { translate = [1.0, 0.25, -1.0] }
[camera]
position = [0.0, 1.4, 1.8]
look_at = [0.0, 1.2, 0.0]
fov = 50.0
resolution = [64, 48]
[points.p]
position = [-0.4, 1.2, 0.0]
cube_size = 32
[points.q]
position = [0.45, 1.2, 0.0]
cube_size = 32
"""
)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('glass = "BK7"', 'glass = "window"', r"`refract.glasses.ball.glass`: unknown glass"),
        ('glass = "BK7"', 'glass = "nowhere.yml"', r"`refract.glasses.ball.glass`: no glass file"),
        (
            "sphere = { centre = [-0.4, 1.2, 0.0], radius = 0.3 }",
            "",
            r"`refract.glasses.ball`: give the glass's shape",
        ),
        (
            'point = "p"\nmap_size = 32\n[refract.glasses.cube]',
            'point = "p"\nmap_size = 32\nbox = { min = [0, 1, 0], max = [1, 2, 1] }\n'
            "[refract.glasses.cube]",
            r"`refract.glasses.ball`: give the glass's shape.*one of them",
        ),
        ("radius = 0.3", "radius = 0.0001", r"`refract.glasses.ball.sphere.radius`: a glass is"),
        ("radius = 0.3", "radius = -1", r"expected a finite positive number"),
        ("radius = 0.3", "radius = 3.0", r"`refract.glasses.ball.sphere`: the glass must lie"),
        (
            "max = [0.7, 1.45, 0.25]",
            "max = [0.7, 0.5, 0.25]",
            r"`refract.glasses.cube.box`: max must exceed min",
        ),
        ("[refract.glasses.ball]", "[refract.glasses.crate]", r"already a shape of the room"),
        ('point = "p"', 'point = "z"', r"`refract.glasses.ball.point`: no reference point 'z'"),
        (
            "map_size = 32\n[refract.glasses.cube]",
            "map_size = 4\n[refract.glasses.cube]",
            r"8, 1024",
        ),
        ('"robust:8x2/box"]', '"robust:8x2"]', r"`refract.methods.3`: .*EXIT/ENVIRONMENT"),
        ('"robust:8x2/box"]', '"classical/box"]', r"`refract.methods.3`: .*cannot find an exit"),
        ("budget = { p99_angle = 20.0, radiance_rmse = 0.3 }\n", "", r"no budget"),
        ("[refract.glasses.cube]", '[refract.glasses."ball "]', r"share the shader name"),
        ("[camera]\n", "[unused]\n", r"unknown key"),
        # what it is made of: a glass here or a glass of [materials] (issue 29)
        ('glass = "BK7"', 'glass = "BK7"\nmaterial = "crown"', r"`refract.glasses.ball`: give"),
        ('glass = "BK7"', "", r"`refract.glasses.ball`: give what it is made of.*one of them"),
        (
            'glass = "BK7"',
            'material = "crown"',
            r"`refract.glasses.ball.material`: no glass material 'crown'.*fresnel in effects",
        ),
    ],
)
def test_bad_refract_tables_name_file_line_and_field(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    assert old in SCENE
    with pytest.raises(DataError, match=message) as error:
        load_scene(write_scene(tmp_path, SCENE.replace(old, new, 1)))
    assert "scene.toml" in str(error.value)


#: The scene with the fresnel effect and its materials, the ball made of one.
WITH_MATERIALS = (
    SCENE.replace('effects = ["refract"]', 'effects = ["fresnel", "refract"]')
    .replace(
        "[refract]\n",
        "[fresnel]\nmodels = ['lazanyi_int']\nbudget = { max_abs = 0.05, delta_e = 5.0 }\n"
        "[materials.crown]\nglass = 'BK7'\n"
        "[refract]\n",
        1,
    )
    .replace('glass = "BK7"', 'material = "crown"', 1)
)


@pytest.mark.parametrize(
    ("material", "message"),
    [
        (
            "flint",
            r"`refract.glasses.ball.material`: no glass material 'flint': .*"
            r"\(the scene's: crown, gold\)",
        ),
        ("gold", r"`refract.glasses.ball.material`: material 'gold' is a metal"),
    ],
)
def test_a_glass_of_materials_must_be_one(tmp_path: Path, material: str, message: str) -> None:
    text = WITH_MATERIALS.replace('material = "crown"', f'material = "{material}"', 1).replace(
        "[refract]\n", "[materials.gold]\nmetal = 'Au'\n[refract]\n", 1
    )
    with pytest.raises(DataError, match=message):
        load_scene(write_scene(tmp_path, text))


def test_a_glass_of_materials_calls_its_fresnel_function(tmp_path: Path) -> None:
    scene = load_scene(write_scene(tmp_path, WITH_MATERIALS))
    setup = next(s for s in scene.setups if s.effect == "refract")
    ball, cube = setup.glasses
    assert (ball.glass, ball.material, ball.fresnel) == ("BK7", "crown", "fresnel_bk7")
    assert (cube.glass, cube.material, cube.fresnel) == ("SF11", "", "")


def _glass_file(folder: Path, name: str, rows: list[tuple[float, float, float]]) -> None:
    lines = "".join(f"{w},{n},{k}\n" for w, n, k in rows)
    (folder / name).write_text("wavelength_nm,n,k\n" + lines, encoding="utf-8")


def test_a_users_glass_file_is_read_beside_the_scene_and_checked_before_any_work(
    tmp_path: Path,
) -> None:
    _glass_file(tmp_path, "crown.csv", [(350, 1.53, 0.0), (800, 1.51, 0.0)])
    scene = load_scene(write_scene(tmp_path, SCENE.replace('glass = "BK7"', 'glass = "crown.csv"')))
    setup = next(s for s in scene.setups if s.effect == "refract")
    assert setup.glasses[0].glass == str(tmp_path / "crown.csv")  # type: ignore[attr-defined]
    _glass_file(tmp_path, "ink.csv", [(350, 1.5, 0.0), (800, 1.5, 1e-6)])
    with pytest.raises(DataError, match=r"`refract.glasses.ball.glass`: .*ink\.csv.*absorbs"):
        load_scene(write_scene(tmp_path, SCENE.replace('glass = "BK7"', 'glass = "ink.csv"')))


def test_the_number_of_glasses_is_bounded(tmp_path: Path) -> None:
    from shadefit.reports._refract_scene import MAX_GLASSES

    one = SCENE[SCENE.index("[refract.glasses.ball]") : SCENE.index("[refract.glasses.cube]")]
    many = "".join(one.replace(".ball]", f".g{i}]") for i in range(MAX_GLASSES))
    text = SCENE.replace(one, many)
    with pytest.raises(DataError, match=rf"`refract.glasses`: at most {MAX_GLASSES} glasses"):
        load_scene(write_scene(tmp_path, text))


def test_refract_needs_a_camera_and_a_room(tmp_path: Path) -> None:
    start, end = SCENE.index("[camera]"), SCENE.index("[points.p]")
    with pytest.raises(DataError, match=r"`refract`: refract samples the glasses' pixels"):
        load_scene(write_scene(tmp_path, SCENE[:start] + SCENE[end:]))
    gate = tmp_path / "gate.toml"
    gate.write_text('[gate]\neffects = ["refract"]\n[refract]\nbudget = 1\n', encoding="utf-8")
    from shadefit.reports import load_budgets

    with pytest.raises(DataError, match=r"refract is gated through its scene"):
        load_budgets(gate)


@pytest.mark.gl
def test_a_run_chooses_emits_gates_and_writes_recomputable_samples(tmp_path: Path) -> None:
    out = tmp_path / "out"
    scene = write_scene(tmp_path, WITH_MATERIALS)  # the ball of [materials.crown]
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    glasses = results["effects"]["refract"]["glasses"]
    glsl = (out / "fresnel.glsl").read_text(encoding="utf-8")
    # the ball weighs by the fresnel effect's choice for crown, the cube by Schlick from n
    (crown,) = results["effects"]["fresnel"]["materials"]
    assert glasses["ball"]["fresnel"] == {"function": "fresnel_bk7", "model": crown["emitted"]}
    assert glasses["cube"]["fresnel"] == {"function": None, "model": "schlick_from_n"}
    ball = glsl[glsl.index("vec4 refract_ball_ray(") :]
    assert "dot(fresnel_bk7(" in ball[: ball.index("\n}")]
    budgets = {"ball": (20.0, 0.3), "cube": (30.0, 0.3)}
    for name, glass in glasses.items():
        chosen = glass["chosen"]
        assert chosen is not None, name
        reads = glass["candidates"][chosen]["reads"]
        p99_limit, rmse_limit = budgets[name]
        for knob, c in glass["candidates"].items():  # nothing cheaper meets the budget
            meets = c["p99_angle"] <= p99_limit and c["radiance_rmse"] <= rmse_limit
            assert not (meets and c["reads"] < reads), (name, knob)
        assert f"vec3 refract_{name}(samplerCube glass_map, samplerCube environment" in glsl
        # every statistic from the NPZ alone
        samples = np.load(out / glass["samples_file"])
        origin, hit, trapped = samples["origin"], samples["hit"], samples["trapped"]
        # `pixel` = row · width + column, row 0 at the bottom (docs/scenes.md): the eye
        # rays rise with the row and turn right (+x here) with the column
        row, column = np.divmod(samples["pixel"], 64)
        assert np.corrcoef(row, samples["view"][:, 1])[0, 1] > 0.9
        assert np.corrcoef(column, samples["view"][:, 0])[0, 1] > 0.9
        for knob, c in glass["candidates"].items():
            key = knob.replace("/", "__").replace(":", "_")
            direction = samples[f"direction_{key}"]
            angles = np.concatenate(
                [
                    reflect.angles_between(
                        direction[~trapped[:, k], k], hit[~trapped[:, k], k] - origin
                    )
                    for k in range(3)
                ]
            )
            assert np.percentile(angles, 99) == pytest.approx(c["p99_angle"], rel=1e-9, abs=1e-12)
            rmse = np.sqrt(np.mean((samples[f"colour_{key}"] - samples["colour"]) ** 2))
            assert rmse == pytest.approx(c["radiance_rmse"], rel=1e-9, abs=1e-12)
        # the reference's colour is its parts'
        parts = (
            samples["reflectance"] * samples["reflected"]
            + samples["transmittance"] * samples["transmitted"]
        )
        np.testing.assert_allclose(samples["colour"], parts, rtol=1e-12)
        gpu_rmse = np.sqrt(np.mean((samples["colour_gpu"] - samples["colour"]) ** 2))
        assert gpu_rmse == pytest.approx(glass["gpu"]["radiance_rmse"], rel=1e-9)
    assert glasses["cube"]["candidates"]["classical"]["internal"] > 0.1  # a cube reflects inside
    assert glasses["ball"]["candidates"]["classical"]["internal"] == 0.0  # a sphere never does
    rows = [r for r in results["gate"] if r["effect"] == "refract"]
    assert {r["check"] for r in rows} == {"finite", "mirror", "p99_angle", "radiance_rmse"}
    assert all(r["passed"] for r in rows)
    # The frame draws each glass over the scene: its reference is the exact colour of
    # the NPZ at its pixels, its emitted image the GPU colour of the check (the same
    # function on the same entry points), and it beats classical refraction there.
    from tests.reports.test_frame import _exr

    image = results["effects"]["image"]
    reference, _ = _exr(out / "image_reference.exr")
    emitted, _ = _exr(out / "image_emitted.exr")
    for name, glass in glasses.items():
        samples = np.load(out / glass["samples_file"])
        pixel = samples["pixel"]
        assert image["emitted"]["shapes"][name]["pixels"] == len(pixel) == glass["samples"]
        assert image["parts"][name]["every_nth_pixel"] == 1  # every glass pixel sampled
        np.testing.assert_allclose(
            reference.reshape(-1, 3)[pixel], samples["colour"], rtol=1e-6, atol=1e-7
        )
        np.testing.assert_allclose(
            emitted.reshape(-1, 3)[pixel], samples["colour_gpu"], rtol=1e-6, atol=1e-7
        )
        shapes = (image["emitted"]["shapes"][name], image["default"]["shapes"][name])
        assert shapes[0]["flip_mean"] < shapes[1]["flip_mean"], name
    report = (out / "report.html").read_text(encoding="utf-8")
    assert "Refraction" in report
    for name in glasses:
        assert (out / "figures" / f"refract_{name}_images.png").is_file()
