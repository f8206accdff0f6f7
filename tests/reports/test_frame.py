"""The frame (issue 28): the camera view drawn by the emitted shader file, against the
exact image and the engine's default.

The references here are independent of the frame's assembly: the tone map and Schlick's
approximation in closed form, FLIP on images whose difference is known, and the frame's
pixels against the effects' own samples (the same functions at the same pixels: the GPU
colours the effects' checks recorded, and the references they measured against).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from shadefit.cli import main
from shadefit.fresnel import DataError
from shadefit.reports import load_scene
from shadefit.reports._frame import EXPOSURE, default_shader, flip, tone_map
from tests.reports.rooms import CHECKER_ROOM

SCENE = (
    """name = "frame"
effects = ["fresnel", "reflect", "clustering"]
[fresnel]
models = ["schlick", "f82"]
budget = { max_abs = 0.1, delta_e = 5.0 }
[materials.gold]
metal = "Au"
[materials.copper]
metal = "Cu"
[reflect]
budget = { p99_angle = 2.0, radiance_rmse = 0.3 }
methods = ["classical", "fixed_point:1"]
[reflect.reflectors.mirror]
point = "m"
[clustering]
budget = { irradiance_error = 0.2, glossy_rmse = 0.1 }
sides = [2, 4]
[clustering.receivers.ball]
point = "p"
lobe = "ggx:0.3"
[clustering.receivers.plaster]
point = "p"
"""
    + CHECKER_ROOM
    + """[surfaces.gold]
kind = "metal"
material = "gold"
[surfaces.copper]
kind = "metal"
material = "copper"
[surfaces.white]
kind = "diffuse"
albedo = [0.8, 0.8, 0.8]
[[shapes]]
name = "mirror"
kind = "sphere"
radius = 0.3
surface = "gold"
transform = { translate = [-0.7, 1.2, 0.0] }
[[shapes]]
name = "ball"
kind = "sphere"
radius = 0.3
surface = "copper"
transform = { translate = [0.0, 1.2, 0.0] }
[[shapes]]
name = "plaster"
kind = "sphere"
radius = 0.25
surface = "white"
transform = { translate = [0.7, 1.2, 0.0] }
[camera]
position = [0.0, 1.4, 1.8]
look_at = [0.0, 1.2, 0.0]
fov = 45.0
resolution = [64, 48]
[points.p]
position = [0.0, 1.5, 0.0]
cube_size = 32
[points.m]
position = [-0.7, 1.2, 0.0]
cube_size = 32
"""
)


def test_tone_map_is_the_srgb_transfer_of_the_clipped_exposure() -> None:
    linear = np.array([0.0, 0.002, 0.0031308, 0.18, 1.0, 3.0, -1.0, np.nan, np.inf])
    expected = [0.0, 0.002 * 12.92, 0.0031308 * 12.92, 1.055 * 0.18 ** (1 / 2.4) - 0.055]
    expected += [1.0, 1.0, 0.0, 0.0, 1.0]
    np.testing.assert_allclose(tone_map(linear / EXPOSURE), expected, rtol=1e-12, atol=1e-12)


def test_flip_is_zero_on_equal_images_and_lies_where_they_differ() -> None:
    rng = np.random.default_rng(7)
    image = rng.uniform(0.05, 0.9, (40, 60, 3))
    assert np.all(flip(image, image) == 0.0)
    changed = image.copy()
    changed[:10, :15] = 1.0 - changed[:10, :15]  # row 0 is the bottom row
    error = flip(image, changed)
    assert error.shape == (40, 60)
    assert error[:10, :15].mean() > 0.3
    assert error[25:, 35:].max() < 1e-3  # far from the change, beyond FLIP's filters
    black, white = np.zeros((32, 32, 3)), np.ones((32, 32, 3))
    assert flip(black, white).mean() > 0.9  # the largest difference reads near 1


def test_the_engine_default_is_schlick_with_the_clipped_f0(gl: object) -> None:
    from types import SimpleNamespace

    from shadefit import glrun
    from shadefit.fresnel import ColourSettings

    context = SimpleNamespace(version="test", command="test", settings=ColourSettings(), glsl="330")
    f0 = np.array([1.05, 0.78, 0.34])
    glsl = default_shader([], {"sf_default_fresnel_gold": f0}, context)  # type: ignore[arg-type]
    cos = np.linspace(0.0, 1.0, 33)
    inputs = [np.stack([cos, cos, cos], 1)]
    value = glrun.render_samples(glsl, "vec4(sf_default_fresnel_gold(a.x), 1.0)", inputs)
    clipped = np.clip(f0, 0.0, 1.0)
    expected = clipped + (1.0 - clipped) * (1.0 - cos[:, None]) ** 5
    np.testing.assert_allclose(value[:, :3], expected, atol=2e-6)
    with pytest.raises(ValueError, match="not a GLSL function name"):
        default_shader([], {"x(); } void evil() {": f0}, context)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("[image]\nbudget = { flip_mean = -1.0 }\n", "finite positive"),
        ("[image]\nbudget = { flip = 0.1 }\n", "flip"),
        ("[image]\nbudgett = { flip_mean = 0.1 }\n", "budgett"),
        ("[image]\n", "budget"),
    ],
)
def test_bad_image_tables_name_the_field(tmp_path: Path, table: str, message: str) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(SCENE + table, encoding="utf-8")
    with pytest.raises(DataError, match=message) as error:
        load_scene(path)
    assert "scene.toml" in str(error.value)


def test_an_image_table_needs_a_camera(tmp_path: Path) -> None:
    room = SCENE[SCENE.index("[room]") : SCENE.index("[surfaces.gold]")]
    text = 'name = "bare"\neffects = []\n' + room
    path = tmp_path / "scene.toml"
    path.write_text(text + "[image]\nbudget = { flip_mean = 0.1 }\n", encoding="utf-8")
    with pytest.raises(DataError, match=r"\[camera\]"):
        load_scene(path)


def _exr(path: Path) -> tuple[np.ndarray, np.ndarray]:
    import OpenEXR

    channels = OpenEXR.File(str(path)).channels()
    rgb = np.asarray(channels["RGB"].pixels, np.float64)[::-1]  # row 0 at the bottom
    return rgb, np.asarray(channels["id"].pixels)[::-1]


@pytest.fixture(scope="module")
def frame_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, int]:
    """The small scene run once, with an [image] budget no image can meet (the studies
    left out: the frame draws from the choices and the checks, tests/reports/
    test_no_studies.py runs them)."""
    folder = tmp_path_factory.mktemp("frame")
    path = folder / "scene.toml"
    path.write_text(SCENE + "[image]\nbudget = { flip_mean = 1e-9 }\n", encoding="utf-8")
    out, junit = folder / "out", folder / "junit.xml"
    code = main(
        ["run", str(path), "--out", str(out), "--quiet", "--junit", str(junit), "--no-studies"]
    )
    return path, out, code


@pytest.mark.gl
def test_the_image_budget_is_gated_like_every_budget(frame_run: tuple[Path, Path, int]) -> None:
    path, out, code = frame_run
    assert code == 1  # the frame's budget is breached, and only it
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    failed = [row for row in results["gate"] if not row["passed"]]
    assert [(r["effect"], r["check"]) for r in failed] == [("image", "flip_mean")]
    assert failed[0]["measured"] == results["effects"]["image"]["emitted"]["flip_mean"]
    junit = (path.parent / "junit.xml").read_text(encoding="utf-8")
    assert "flip_mean" in junit and "failure" in junit


@pytest.mark.gl
def test_the_report_and_summary_open_with_the_frame(frame_run: tuple[Path, Path, int]) -> None:
    _, out, _ = frame_run
    page = (out / "report.html").read_text(encoding="utf-8")
    verdict, frame, choices = (
        page.index('class="verdict'),
        page.index('<section id="effect-image">'),
        page.index('<h2 id="choices">'),
    )
    assert verdict < frame < choices < page.index('<nav class="contents">')
    assert 'data-file="figures/image_frame.png"' in page[frame:choices]
    assert (out / "figures" / "image_frame.png").is_file()
    summary = (out / "summary.md").read_text(encoding="utf-8")
    headings = [line for line in summary.splitlines() if line.startswith("## ")]
    assert headings[0] == "## The frame: the camera view drawn three ways"


@pytest.mark.gl
def test_the_frame_is_drawn_from_the_effects_own_samples(frame_run: tuple[Path, Path, int]) -> None:
    path, out, _ = frame_run
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    image = results["effects"]["image"]
    assert image["resolution"] == [64, 48]
    for name in ("emitted", "default"):
        assert 0.0 <= image[name]["flip_mean"] <= 1.0
        assert set(image[name]["shapes"]) == {"mirror", "ball", "plaster"}
    for name in image["files"]:
        assert (out / name).is_file(), name
    reference, ids = _exr(out / "image_reference.exr")
    emitted, _ = _exr(out / "image_emitted.exr")
    shapes = list(load_scene(path).geometry.compile().shape_names)  # type: ignore[union-attr]
    flat_ref, flat_emit = reference.reshape(-1, 3), emitted.reshape(-1, 3)

    # The mirror: the reflect effect's samples are every one of its pixels.
    samples = np.load(out / "reflect_mirror.npz")
    pixel = samples["pixel"]
    assert np.all(ids.reshape(-1)[pixel] == shapes.index("mirror") + 1)
    np.testing.assert_allclose(
        flat_ref[pixel], samples["hit_radiance"] * samples["fresnel"], rtol=1e-6, atol=1e-7
    )
    # The emitted image draws the raster's pixels: the GPU colour of the effect's check
    # at the traced ones, but for a nearest texel flipped by float32 rounding.
    close = np.all(np.abs(flat_emit[pixel] - samples["colour_gpu"]) < 1e-3, axis=1)
    assert close.mean() > 0.97

    # The receivers: the effect's points are a subset of the frame's pixels.
    for receiver, albedo in (("plaster", 0.8 / math.pi), ("ball", 1.0)):
        points = np.load(out / f"clustering_{receiver}.npz")
        pixel = points["pixel"]
        gpu = points["estimate_gpu"] * albedo  # the diffuse check records the irradiance
        np.testing.assert_allclose(flat_emit[pixel], gpu, rtol=2e-3, atol=2e-4)
        truth = points["reference"] * albedo
        agreement = image["parts"][receiver]["against_effect"]
        scale = np.mean(np.abs(truth)) + 1e-12
        assert np.mean(np.abs(flat_ref[pixel] - truth)) / scale <= agreement["tolerance"]
    # Elsewhere the three images are the traced and the rasterised patterns.
    default, _ = _exr(out / "image_default.exr")
    drawn = [shapes.index(name) + 1 for name in ("mirror", "ball", "plaster")]
    walls = ~np.isin(ids.reshape(-1), drawn)
    assert walls.any()
    np.testing.assert_array_equal(flat_emit[walls], default.reshape(-1, 3)[walls])


@pytest.mark.gl
def test_a_scene_without_a_camera_draws_no_frame(tmp_path: Path) -> None:
    text = """name = "plain"
[fresnel]
budget = { max_abs = 0.1, delta_e = 5.0 }
models = ["schlick"]
[materials.gold]
metal = "Au"
"""
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--no-studies"]) == 0
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert "image" not in results["effects"]
    assert not list(out.glob("image_*"))
