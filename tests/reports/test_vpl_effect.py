"""The vpl effect in scene files and in ``shadefit run``: bad tables named with file,
line and field before any work; a small run of the shipped Cornell box that chooses the
cheapest setting within its budget, emits the VPL functions, checks them on the GPU,
and writes the images from which every statistic of results.json can be recomputed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shadefit import data
from shadefit.cli import main
from shadefit.fresnel import DataError
from shadefit.reports import load_scene

SHIPPED = data.read_text("cornell.toml")
#: The shipped box, small: 32² pixels, two counts, three τ, 64 reference samples.
SMALL = SHIPPED.replace(
    SHIPPED[SHIPPED.index("[vpl]") : SHIPPED.index("[room]")],
    """[vpl]
budget = { relative_rmse = 0.6, added_rmse = 0.2, rays_saved = 0.3 }
counts = [64, 128]
taus = [0.0, 0.005, 0.02]
modes = ["unoccluded", "skip:0.5", "ratio:4"]
epsilon = 0.01
resolution = [32, 32]
reference_samples = 64
seed = 3

""",
)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_shipped_box_reads() -> None:
    scene = load_scene(Path(data.__file__).parent / "cornell.toml")
    assert scene.effects == ("vpl",)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("relative_rmse = 0.6, ", "rmse = 0.6, ", r"`vpl.budget.rmse`: unknown key"),
        ("added_rmse = 0.2", "added_rmse = 0", r"`vpl.budget.added_rmse`: expected a"),
        ("rays_saved = 0.3", "rays_saved = 1.0", r"`vpl.budget.rays_saved`: a floor .* below 1"),
        ("relative_rmse = 0.6", "relative_rmse = -1", r"`vpl.budget.relative_rmse`: expected a"),
        ("counts = [64, 128]", "counts = [0]", r"`vpl.counts.0`: expected a whole number in \[1,"),
        ("counts = [64, 128]", "counts = [64, 64]", r"`vpl.counts.1`: 64 is listed twice"),
        ("taus = [0.0, 0.005, 0.02]", "taus = [1.5]", r"`vpl.taus.0`: expected a number in"),
        (
            '"skip:0.5"',
            '"skip:x"',
            r"`vpl.modes.1`: 'skip:x': skip takes a probability, skip:P; a mode",
        ),
        ('"skip:0.5"', '"skip:2"', r"`vpl.modes.1`: 'skip:2': skip takes a probability"),
        ('"skip:0.5"', '"sometimes"', r"`vpl.modes.1`: unknown mode 'sometimes'; a mode is"),
        ('"ratio:4"', '"ratio:0"', r"`vpl.modes.2`: 'ratio:0': ratio takes a stride"),
        ('"ratio:4"', '"ratio:x"', r"`vpl.modes.2`: 'ratio:x': ratio takes a stride"),
        ("epsilon = 0.01", "epsilon = -0.01", r"`vpl.epsilon`: expected a number in"),
        ("resolution = [32, 32]", "resolution = [512, 512]", r"`vpl.resolution`: at most 65536"),
        ("reference_samples = 64", "reference_samples = 0", r"`vpl.reference_samples`: expected"),
        ("seed = 3", "seed = -1", r"`vpl.seed`: expected a whole number"),
        ("seed = 3", "seeds = 3", r"`vpl.seeds`: unknown key"),
    ],
)
def test_bad_vpl_tables_name_file_line_and_field(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    assert old in SMALL
    with pytest.raises(DataError, match=message) as error:
        load_scene(_write(tmp_path, SMALL.replace(old, new, 1)))
    assert "scene.toml" in str(error.value)


def test_pixels_times_vpls_and_samples_are_bounded(tmp_path: Path) -> None:
    big = SMALL.replace("resolution = [32, 32]", "resolution = [256, 256]")
    with pytest.raises(DataError, match=r"`vpl.counts`: 65536 pixels × 2048 VPLs is over"):
        load_scene(_write(tmp_path, big.replace("counts = [64, 128]", "counts = [2048]")))
    with pytest.raises(DataError, match=r"`vpl.reference_samples`: 65536 pixels × 2048 samples"):
        load_scene(
            _write(tmp_path, big.replace("reference_samples = 64", "reference_samples = 2048"))
        )


def test_vpl_needs_lights_a_camera_and_diffuse_surfaces(tmp_path: Path) -> None:
    start, end = SMALL.index("[[lights]]"), SMALL.index("[camera]")
    with pytest.raises(DataError, match=r"`vpl`: vpl shoots light paths from the scene's"):
        load_scene(_write(tmp_path, SMALL[:start] + SMALL[end:]))
    with pytest.raises(DataError, match=r"`vpl`: vpl renders the \[camera\]"):
        load_scene(_write(tmp_path, SMALL[: SMALL.index("[camera]")]))
    black = SMALL
    for albedo in ("[0.73, 0.73, 0.73]", "[0.63, 0.07, 0.05]", "[0.14, 0.45, 0.09]"):
        black = black.replace(f"albedo = {albedo}", "albedo = [0.0, 0.0, 0.0]")
    with pytest.raises(DataError, match=r"none with albedo > 0"):
        load_scene(_write(tmp_path, black))
    with pytest.raises(DataError, match=r"vpl needs the scene's geometry"):
        load_scene(_write(tmp_path, SMALL[: SMALL.index("[room]")]))


def test_gate_files_send_vpl_to_its_scene(tmp_path: Path) -> None:
    gate = tmp_path / "gate.toml"
    gate.write_text('[gate]\neffects = ["vpl"]\n[vpl]\nbudget = 1\n', encoding="utf-8")
    from shadefit.reports import load_budgets

    with pytest.raises(DataError, match=r"vpl is gated through its scene"):
        load_budgets(gate)


@pytest.mark.gl
@pytest.mark.slow
def test_a_run_chooses_emits_gates_and_writes_recomputable_images(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, SMALL)), "--out", str(out), "--quiet"]) == 0
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    part = results["effects"]["vpl"]
    chosen = part["chosen"]
    candidates = part["candidates"]
    assert len(candidates) == 2 * (1 + 2 * 3)
    cost = candidates[chosen]["cost"]
    for knob, c in candidates.items():  # nothing cheaper meets the budget
        meets = c["relative_rmse"] <= 0.6 and c["added_rmse"] <= 0.2 and c["rays_saved"] >= 0.3
        assert not (meets and c["cost"] < cost), knob
        assert np.isfinite(c["relative_rmse"]) and 0.0 <= c["rays_saved"] <= 1.0
    assert candidates[chosen]["relative_rmse"] <= 0.6
    assert candidates[chosen]["rays_saved"] >= 0.3
    # Candidates are swept together: no seconds of their own; the run's are in
    # `computed` (docs/vpl.md), and every shadow ray was read from full visibility's.
    assert not any(k.endswith("_s") for c in candidates.values() for k in c)
    computed = part["computed"]
    assert computed["sweep_rays_traced"] == 0
    assert set(computed["sweeps"]) == {str(n) for n in (64, 128)}
    for sweep in computed["sweeps"].values():
        assert sweep["candidates"] == 1 + 2 * 3
        assert sweep["wall_s"] >= sweep["cpu_s"] >= 0 and sweep["gpu_s"] >= 0
    assert computed["reference_s"] > 0 and computed["full_visibility_s"] > 0
    # Every statistic from the NPZ alone.
    images = np.load(out / part["samples_file"])
    valid = images["valid"]
    reference = images["reference"][valid]
    noise = float((images["reference_standard_error"][valid] ** 2).mean())
    for knob, c in candidates.items():
        key = knob.replace(":", "_").replace(".", "p")
        ours = images[f"image_{key}"][valid]
        full = images[f"full_{knob.split(':')[0]}"][valid]
        squared = max(float(((ours - reference) ** 2).mean()) - noise, 0.0)
        assert np.sqrt(squared) / reference.mean() == pytest.approx(c["relative_rmse"], rel=1e-9)
        added = np.sqrt(((ours - full) ** 2).mean()) / full.mean()
        assert added == pytest.approx(c["added_rmse"], rel=1e-9, abs=1e-15)
        assert images[f"traced_{key}"].sum() == c["rays"]
        if knob.endswith(":0"):  # τ = 0 is full visibility
            assert c["rays_saved"] == 0.0 and c["added_rmse"] < 1e-12
    chosen_key = chosen.replace(":", "_").replace(".", "p")
    np.testing.assert_allclose(images["image_gpu"], images[f"image_{chosen_key}"])
    # The GPU rows' statistics from the GPU's image alone.
    gpu_rows = {r["check"]: r["measured"] for r in results["gate"] if r["effect"] == "vpl"}
    gpu = images["image_gpu"][valid]
    full = images[f"full_{chosen.split(':')[0]}"][valid]
    squared = max(float(((gpu - reference) ** 2).mean()) - noise, 0.0)
    assert np.sqrt(squared) / reference.mean() == pytest.approx(gpu_rows["relative_rmse"], rel=1e-9)
    added = np.sqrt(((gpu - full) ** 2).mean()) / full.mean()
    assert added == pytest.approx(gpu_rows["added_rmse"], rel=1e-9, abs=1e-15)
    pairs = candidates[chosen]["pairs"]
    assert images["traced_gpu"].sum() / pairs == pytest.approx(gpu_rows["rays_traced"])
    chosen_image = images[f"image_{chosen_key}"]
    mirror = np.abs(images["image_gpu"] - chosen_image).max() / np.abs(chosen_image).max()
    assert mirror == pytest.approx(gpu_rows["mirror"], rel=1e-9, abs=1e-15)
    glsl = (out / "fresnel.glsl").read_text(encoding="utf-8")
    assert "vec3 vpl_contribution(vec3 x, vec3 nx, vec3 albedo, vec3 y, vec3 ny" in glsl
    assert "bool vpl_marked(vec3 c, vec3 total)" in glsl and "const float SF_VPL_TAU" in glsl
    rows = [r for r in results["gate"] if r["effect"] == "vpl"]
    assert {r["check"] for r in rows} == {
        "finite",
        "mirror",
        "total",
        "relative_rmse",
        "added_rmse",
        "rays_traced",
        "target_hlsl",  # the shipped box lists HLSL, Metal and WGSL besides its GLSL
        "target_msl",
        "target_wgsl",
    }
    assert all(r["passed"] for r in rows)
    for name in ("images", "tau", "rays", "counts", "pareto", "parallel"):
        assert (out / "figures" / f"vpl_{name}.png").is_file()
    assert "contribution-driven visibility" in (out / "report.html").read_text(encoding="utf-8")
    # The frame: the path-traced reference, the GPU's chosen image, every VPL unoccluded.
    import OpenEXR

    width, height = results["effects"]["image"]["resolution"]

    def exr(name: str) -> np.ndarray:
        pixels = OpenEXR.File(str(out / f"image_{name}.exr")).channels()["RGB"].pixels
        return np.asarray(pixels, np.float64)[::-1].reshape(-1, 3)  # row 0 at the bottom

    np.testing.assert_allclose(exr("reference")[valid], reference, rtol=1e-6)
    np.testing.assert_allclose(exr("emitted")[valid], images["image_gpu"][valid], rtol=1e-6)
    assert width * height == len(valid) and not exr("default")[~valid].any()
    full_n = images[f"full_{chosen.split(':')[0]}"][valid]
    assert np.all(exr("default")[valid] >= full_n * (1 - 1e-4))  # no shadow: never darker
    frame = results["effects"]["image"]
    assert 0.0 < frame["emitted"]["flip_mean"] <= 1.0 and 0.0 < frame["default"]["flip_mean"]
    assert frame["tone_map"]["exposure"] == pytest.approx(0.5 / reference.mean(), rel=1e-9)


@pytest.mark.gl
def test_the_emitted_functions_compile_on_every_target(glslang: None) -> None:
    from shadefit import glrun
    from shadefit.fits import GLSL_TARGETS, EmittedVpl, assemble_glsl, vpl_part
    from shadefit.fresnel import ColourSettings

    part = vpl_part(EmittedVpl(100, 40, 0.005, 0.01, "ward", "*/ evil\nname"), "330")
    assert "\nname" not in part.header[0] and "*/" in part.header[0]
    for target in GLSL_TARGETS:
        source = assemble_glsl(
            [part], version="test", command="test", settings=ColourSettings(), target=target
        )
        glrun.validate_glsl(source + "\nvoid main() {}\n", "frag")


@pytest.mark.gl
def test_a_run_writes_the_vpl_functions_in_every_target(tmp_path: Path) -> None:
    text = SMALL.replace('glsl = "330"', 'glsl = ["glsl330", "hlsl", "msl", "wgsl"]')
    text = text.replace("counts = [64, 128]", "counts = [64]")
    assert 'glsl = ["glsl330"' in text
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, text)), "--out", str(out), "--quiet"]) == 0
    for name, needle in (
        ("fresnel.hlsl", "float3 vpl_contribution(float3 x, float3 nx"),
        ("fresnel.metal", "constant float SF_VPL_TAU"),
        ("fresnel.wgsl", "fn vpl_marked(c: vec3<f32>, total: vec3<f32>) -> bool {"),
    ):
        assert needle in (out / name).read_text(encoding="utf-8")
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    rows = [r for r in results["gate"] if r["check"].startswith("target_")]
    assert {r["function"] for r in rows} == {
        "vpl_contribution",
        "vpl_contribution_isotropic",
        "vpl_marked",
    }
    assert len(rows) == 9 and all(r["passed"] for r in rows)
    assert results["targets"] == ["hlsl", "msl", "wgsl"]
    targets = results["effects"]["vpl"]["targets"]
    assert set(targets) == {"hlsl", "msl", "wgsl"}
    assert all(t["functions"] == 3 and t["passed"] for t in targets.values())
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "The same contribution and marking functions in the scene" in page
