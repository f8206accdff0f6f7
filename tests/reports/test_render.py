"""``shadefit render``: the files it writes (EXR channels readable by OpenEXR, the
layout of a cube map's faces), its exit codes and its care of the output folder."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shadefit import geometry
from shadefit.cli import main
from shadefit.reports import load_scene

pytestmark = pytest.mark.gl


def _small_scene(tmp_path: Path) -> Path:
    """The default scene at a small camera resolution and cube size (and cluster counts
    that divide it)."""
    text = (Path(__file__).parents[2] / "data" / "scene.toml").read_text(encoding="utf-8")
    text = text.replace("resolution = [480, 270]", "resolution = [96, 54]").replace(
        "cube_size = 128", "cube_size = 24"
    )
    text = text.replace("[clustering]\n", "[clustering]\nsides = [1, 2, 4, 8]\n", 1)
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _exr(path: Path) -> dict[str, np.ndarray]:
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as image:
        return {name: channel.pixels.copy() for name, channel in image.channels().items()}


def test_camera_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = _small_scene(tmp_path)
    out = tmp_path / "render"
    assert main(["render", str(scene), "--out", str(out), "--quiet"]) == 0
    assert "passed" in capsys.readouterr().out
    names = {p.name for p in out.iterdir()}
    assert {
        "reference.exr",
        "gpu.exr",
        "difference.exr",
        "reference.png",
        "gpu.png",
        "difference.png",
        "render.json",
    } <= names
    reference = _exr(out / "reference.exr")
    assert set(reference) == {"R", "G", "B", "Z", "id"}
    assert reference["R"].shape == (54, 96) and reference["R"].dtype == np.float32
    # The file is the traced image, top row first (EXR's order).
    loaded = load_scene(scene).geometry
    assert loaded is not None
    traced = geometry.traced_images(loaded.compile(), geometry.camera_view(loaded.camera))  # type: ignore[arg-type]
    np.testing.assert_allclose(reference["Z"], traced.distance[::-1], rtol=1e-6)
    np.testing.assert_array_equal(reference["id"], (traced.shape + 1)[::-1])
    gpu = _exr(out / "gpu.exr")
    edge = _exr(out / "difference.exr")["edge"] > 0.5
    np.testing.assert_allclose(
        gpu["Z"][~edge], reference["Z"][~edge], rtol=geometry.DISTANCE_TOLERANCE
    )
    document = json.loads((out / "render.json").read_text(encoding="utf-8"))
    assert document["schema"] == "shadefit.render/1" and all(
        c["passed"] for c in document["checks"]
    )


def test_cube_map_files_stack_the_faces(tmp_path: Path) -> None:
    scene = _small_scene(tmp_path)
    out = tmp_path / "cube"
    assert main(["render", str(scene), "--view", "cube:centre", "--out", str(out), "--quiet"]) == 0
    z = _exr(out / "reference.exr")["Z"]
    assert z.shape == (6 * 24, 24)
    # Face +Y (the third) looks at the ceiling, 1.5 m above the point: its nearest texel
    # centres are half a texel (1/24 in tan) off the axis on both sides.
    up = z[2 * 24 : 3 * 24]
    assert up.min() == pytest.approx(1.5 * np.sqrt(1 + 2 / 24**2), rel=1e-7)  # float32 in the file
    assert np.all(z[:24] > up.min())  # +X looks at a wall 2.5 m away
    assert z[24 : 2 * 24].min() < 1.2  # −X sees the plaster ball, 0.9 m off
    # Each face's row t = 0 is its top row, as GL stores it: face +X's t = 0 looks up
    # (GL: t runs along −y on ±X and ±Z), so the file's first row sees the ceiling and
    # its 24th the floor; on +Y, t runs along +z, so its first row looks towards −z.
    ids = _exr(out / "reference.exr")["id"]
    ceiling, floor = 1 + 3, 1 + 2  # the room's faces are shapes 0-5: left, right, floor, ...
    for face in (0, 1, 4, 5):  # +X, −X, +Z, −Z
        block = ids[face * 24 : (face + 1) * 24]
        assert block[0, 12] == ceiling and block[-1, 12] == floor, face
    # The sky's gradient runs from warm white at z = −2.25 to blue at z = +2.25.
    red = _exr(out / "reference.exr")["R"][2 * 24 : 3 * 24]
    assert red[0, 12] > red[-1, 12] + 0.2


def test_bad_views_and_foreign_folders_exit_2_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = _small_scene(tmp_path)
    assert main(["render", str(scene), "--view", "cube:attic", "--out", str(tmp_path / "x")]) == 2
    assert (
        "no reference point 'attic' (the scene has: centre, gold, silver)"
        in capsys.readouterr().err
    )
    assert main(["render", str(scene), "--view", "top", "--out", str(tmp_path / "x")]) == 2
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep", encoding="utf-8")
    assert main(["render", str(scene), "--out", str(foreign)]) == 2
    assert (foreign / "notes.txt").read_text(encoding="utf-8") == "keep"
    assert not (tmp_path / "x").exists()
