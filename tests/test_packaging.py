"""The distribution as a user gets it: ``pip wheel`` builds it without warnings; the wheel
installs one top-level package, ``shadefit`` (its subpackages ``shadefit.fresnel``, … map
to the repository's top-level folders, issue 26); and an install outside the repository
(not editable), in a fresh virtual environment beside packages of its own named ``data``
and ``reports``, finds its data files, shader libraries and report templates through
importlib.resources and runs the default scene from another folder."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from tests.conftest import seeded_cache

ROOT = Path(__file__).resolve().parent.parent
#: Seconds for the wheel build (pip fetches the build backend into an isolated folder),
#: and for the default scene's run in the fresh environment.
BUILD_TIMEOUT_S = 600
#: The folders the project keeps at its top level, installed as ``shadefit.<folder>``.
SUBPACKAGES = ("fresnel", "fits", "geometry", "glrun", "reflect", "clustering", "vpl")
SUBPACKAGES += ("reports", "data")
#: A user's own package of a generic name, installed beside shadefit: importing it from
#: shadefit would end the run (exit 70, the traceback naming it).
FOREIGN_PACKAGE = 'raise ImportError("the user\'s own {name!r} package was imported")\n'
CHECK = """
import json, sys
from pathlib import Path
import shadefit
from shadefit import data, fits, fresnel, reports
site = Path(sys.argv[1]).resolve()
for module in (data, fits, fresnel, reports, shadefit):
    assert Path(module.__file__).resolve().is_relative_to(site), module.__file__
scene = reports.load_scene()
gate = reports.load_budgets()
assert scene.name == "metals" and gate.effects == ("fresnel",)
assert "vec3 sf_conductor(" in fresnel.glsl_source(["sf_exact_rgb"])
from shadefit.reports._html import _environment
for name in ("report.html.j2", "fresnel.html.j2", "table.html.j2", "macros.html.j2"):
    _environment().get_template(name)
from shadefit.cli import main
sys.exit(main(["glsl", "--metals", "Ag", "--model", "schlick", "--bare"]))
"""


def _source_tree(folder: Path) -> Path:
    """The project's files as a fresh clone has them (no build/ or egg-info left over from
    an earlier build, which setuptools would reuse)."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
        timeout=60,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        source = ROOT / name
        if source.is_file():
            target = folder / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(source.read_bytes())
    return folder


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel ``pip wheel`` builds from a fresh copy of the sources; no warnings."""
    folder = tmp_path_factory.mktemp("wheel")
    source = _source_tree(folder / "source")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-v", "-w", str(folder), str(source)],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
        check=False,
    )
    assert build.returncode == 0, build.stderr[-4000:]
    warnings = [
        line
        for line in (build.stdout + build.stderr).splitlines()
        if ("warning" in line.lower() or "deprecat" in line.lower())
        and "byte-compiling is disabled" not in line  # PYTHONDONTWRITEBYTECODE, not ours
    ]
    assert not warnings, "\n".join(warnings)
    (built,) = folder.glob("shadefit-*.whl")
    return built


@pytest.mark.slow
def test_the_wheel_installs_one_top_level_package(wheel: Path) -> None:
    archive = zipfile.ZipFile(wheel)
    names = archive.namelist()
    (info,) = {n.split("/")[0] for n in names if n.split("/")[0].endswith(".dist-info")}
    assert {n.split("/")[0] for n in names} == {"shadefit", info}
    assert archive.read(f"{info}/top_level.txt").decode().split() == ["shadefit"]
    recorded = {line.split(",")[0] for line in archive.read(f"{info}/RECORD").decode().splitlines()}
    assert {n.split("/")[0] for n in recorded} == {"shadefit", info}
    for package in SUBPACKAGES:
        assert f"shadefit/{package}/__init__.py" in names, package
    for expected in (
        "shadefit/data/scene.toml",
        "shadefit/data/budgets.toml",
        "shadefit/data/metals.toml",
        "shadefit/fresnel/glsl/sf_conductor.glsl",
        "shadefit/reflect/wgsl/sf_reflect_finite.wgsl",
        "shadefit/glrun/msl/metal_stdlib",
        "shadefit/reports/templates/report.html.j2",
    ):
        assert expected in names, expected


@pytest.mark.slow
def test_a_wheel_installed_outside_the_repository_runs(wheel: Path, tmp_path: Path) -> None:
    site = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), wheel],
        check=True,
        timeout=BUILD_TIMEOUT_S,
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = os.environ | {"PYTHONPATH": str(site)}
    run = subprocess.run(
        [sys.executable, "-c", CHECK, str(site)],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-4000:]
    assert "vec3 fresnel_ag(float cos_theta)" in run.stdout


def _fresh_environment(folder: Path, wheel: Path) -> Path:
    """A new virtual environment holding the wheel (not editable) and, beside it, packages
    of the user's named ``data`` and ``reports``; shadefit's dependencies are read from
    this test's environment (a path entry, so its editable install's hook stays out)."""
    subprocess.run(
        [sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True, timeout=120
    )
    python = folder / "bin" / "python"
    install = ["install", "-q", "--no-deps", "--disable-pip-version-check", str(wheel)]
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), *install],
        check=True,
        timeout=BUILD_TIMEOUT_S,
    )
    purelib = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout.strip()
    site = Path(purelib)
    for name in ("data", "reports"):
        (site / name).mkdir()
        (site / name / "__init__.py").write_text(FOREIGN_PACKAGE.format(name=name))
    (site / "zz_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return folder


@pytest.mark.slow
@pytest.mark.gl
def test_a_fresh_environment_runs_the_default_scene_beside_a_data_package(
    wheel: Path, tmp_path: Path
) -> None:
    venv = _fresh_environment(tmp_path / "venv", wheel)
    python = venv / "bin" / "python"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    # The installed copy has the checkout's files, so the user's results of the default
    # scene (CI runs it first) are its results too: seeded, they are read, not computed.
    env["SHADEFIT_CACHE_DIR"] = str(seeded_cache(tmp_path / "cache"))
    where = subprocess.run(
        [python, "-c", "import shadefit.data as d, data; print(d.__file__)"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert "the user's own 'data' package was imported" in where.stderr  # theirs, not ours
    run = subprocess.run(
        [venv / "bin" / "shadefit", "run", "--out", "out", "--quiet"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
        check=False,
    )
    assert run.returncode == 0, (run.stdout[-2000:], run.stderr[-4000:])
    results = (elsewhere / "out" / "results.json").read_text(encoding="utf-8")
    assert '"name": "metals"' in results
    assert str(ROOT) not in results  # the installed copy ran, not the checkout
    # Issue 28: on the default scene the emitted shaders' frame is nearer the exact one
    # than the engine default's, over the frame and on every shape the effects draw.
    frame = json.loads(results)["effects"]["image"]
    emitted, default = frame["emitted"], frame["default"]
    assert emitted["flip_mean"] < default["flip_mean"]
    assert set(emitted["shapes"]) == {
        "gold_ball",
        "silver_ball",
        "plaster_ball",
        "tall_crate",
        "copper_ball",
        "aluminium_ball",
    }
    for shape, stats in emitted["shapes"].items():
        assert stats["flip_mean"] < default["shapes"][shape]["flip_mean"], shape
