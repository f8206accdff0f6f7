"""The distribution as a user gets it: ``pip wheel`` builds it without warnings, and an
install outside the repository (not editable) finds its data files, GLSL library and
report templates through importlib.resources and runs."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: What pip printed for the first pyproject.toml (issue 10): a license table deprecated
#: (an error from 2027-02-18) and fresnel/glsl installed as data without being listed.
#: Seconds for the wheel build (pip fetches the build backend into an isolated folder).
BUILD_TIMEOUT_S = 600
CHECK = """
import json, sys
from pathlib import Path
import data, fits, fresnel, reports, shadefit
site = Path(sys.argv[1]).resolve()
for module in (data, fits, fresnel, reports, shadefit):
    assert Path(module.__file__).resolve().is_relative_to(site), module.__file__
scene = reports.load_scene()
gate = reports.load_budgets()
assert scene.name == "metals" and gate.effects == ("fresnel",)
assert "vec3 sf_conductor(" in fresnel.glsl_source(["sf_exact_rgb"])
from reports._html import _environment
for name in ("report.html.j2", "fresnel.html.j2", "table.html.j2", "macros.html.j2"):
    _environment().get_template(name)
from shadefit.cli import main
sys.exit(main(["glsl", "--metals", "Ag", "--model", "schlick", "--bare"]))
"""


@pytest.mark.slow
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


def test_a_wheel_installed_outside_the_repository_runs(tmp_path: Path) -> None:
    source = _source_tree(tmp_path / "source")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-v", "-w", str(tmp_path), str(source)],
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
    (wheel,) = tmp_path.glob("shadefit-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for expected in (
        "data/scene.toml",
        "data/budgets.toml",
        "data/metals.toml",
        "fresnel/glsl/sf_conductor.glsl",
        "reports/templates/report.html.j2",
    ):
        assert expected in names
    site = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--target",
            str(site),
            str(wheel),
        ],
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
