"""Scenes and ``shadefit run``: validation with file, line and field; the choice of the
cheapest model within budget; atomic, reproducible outputs; the exit statuses."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from shadefit import reports
from shadefit.cli import EXIT_BAD_INPUT, EXIT_BREACH, EXIT_INTERRUPTED, EXIT_OK, main
from shadefit.fresnel import DataError
from tests.reports.rooms import CHECKER_ROOM

SCENE = """name = "tiny"
glsl = "300es"

[fresnel]
budget = { max_abs = 0.02, delta_e = 1.0 }

[materials.silver]
metal = "Ag"

[materials.gold]
metal = "Au"
budget = { max_abs = 0.001, delta_e = 1.0 }
"""


def write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


def _files(folder: Path) -> dict[Path, bytes]:
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_shipped_scene() -> None:
    scene = reports.load_scene()
    assert scene.name == "metals" and scene.effects == ("fresnel", "reflect", "clustering")
    scene_geometry, fresnel, mirrors, clusters = scene.setups  # the room's checks first
    assert scene_geometry.effect == "geometry" and scene.geometry is not None
    assert {p.name for p in scene.geometry.points} == {"centre", "gold", "silver"}
    assert [(r.shape, r.point, r.fresnel) for r in mirrors.reflectors] == [
        ("gold_ball", "gold", "fresnel_au"),
        ("silver_ball", "silver", "fresnel_ag"),
    ]
    assert [(r.shape, r.point, r.lobe.name, r.fresnel) for r in clusters.receivers] == [
        ("plaster_ball", "centre", "diffuse", None),
        ("tall_crate", "centre", "diffuse", None),
        ("copper_ball", "centre", "ggx:0.3", "fresnel_cu"),
        ("aluminium_ball", "centre", "phong:64", "fresnel_al"),
    ]
    assert [m.metal for m in fresnel.items] == ["Au", "Ag", "Cu", "Al", "Fe", "Cr"]
    assert fresnel.items[1].budget["max_abs"] == 0.005


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name = 'x'\ncolor = 1\n", r"line 2: `color`: unknown key; did you mean 'colour'"),
        (
            "[materials.gold]\nmetal = 'Aux'\n",
            r"line 2: `materials.gold.metal`: unknown metal 'Aux'",
        ),
        (
            "[fresnel]\nbudget = { max_abs = -0.1, delta_e = 1 }\n[materials.a]\nmetal = 'Au'\n",
            r"line 2: `fresnel.budget.max_abs`: expected a finite positive number, got -0.1",
        ),
        ("glsl = 330\n", r"line 1: `glsl`: expected text, got int 330"),
        ("effects = ['vpl']\n", r"missing `vpl` \(the vpl effect's table\)"),
        ("effects = ['fog']\n", r"unknown effect 'fog'"),
        ("[materials.gold]\nmetal = 'Au'\n", r"line 1: `materials.gold`: no budget"),
        ("name = 'x'\n", r"`materials`: a scene needs at least one material"),
        (
            "[fresnel]\nmodels = ['lazany']\n",
            r"line 2: `fresnel.models.0`: unknown model 'lazany'; did you mean 'lazanyi'",
        ),
        ("[materials.Gold]\nmetal = 'Au'\n", r"materials.Gold`: material names must match"),
        (
            "[materials.gold]\nmetal = 'Au'\ndataset = 'Nobody'\n"
            "budget = { max_abs = 1, delta_e = 1 }\n",
            r"line 3: `materials.gold.dataset`: unknown dataset of Au 'Nobody'",
        ),
        ("name = [\n", "not valid TOML"),
        # Found by the review of issue 10 and the reliability issue: multi-line arrays,
        # '#' inside strings, infinite budgets, repeated models, unknown illuminants.
        (
            "[fresnel]\nmodels = [\n  'schlick',\n  # a comment [with brackets]\n  'schlick',\n]\n",
            r"line 5: `fresnel.models.1`: model 'schlick' is listed twice",
        ),
        (
            "effects = ['fresnel'] # ['vpl']\n[fresnel]\nbudget = { max_abs = inf, delta_e = 1 }\n",
            r"line 3: `fresnel.budget.max_abs`: expected a finite positive number, got inf",
        ),
        (
            "[colour]\nspace = 'srgb'\nilluminant = 'D66'\n",
            r"line 3: `colour.illuminant`: unknown illuminant 'D66'",
        ),
        (
            "[fresnel]\nmodels = [\n  'schlick', # ']'\n  'f82', 'lazanyi', 7 ]\n",
            r"line 4: `fresnel.models.3`: expected text, got int 7",
        ),
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\nmetal = 'Au'\n"
            "[materials.b]\nmetal = 'Au'\ndataset = 'McPeak'\n",
            r"line 7: `materials.b.dataset`: Au@McPeak is already material 'a'",
        ),
        # A glass material (issue 29): what it is made of, once, and nothing of a metal's.
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\nmetal = 'Au'\n"
            "glass = 'BK7'\n",
            r"`materials.a`: give what it is made of: metal = .* or glass = .* \(one of them\)",
        ),
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\ndataset = 'McPeak'\n",
            r"`materials.a`: give what it is made of",
        ),
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\nglass = 'BK8'\n",
            r"line 4: `materials.a.glass`: unknown glass 'BK8': a key of data/glasses.toml",
        ),
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\nglass = 'BK7'\n"
            "dataset = 'N-BK7'\n",
            r"line 5: `materials.a.dataset`: a glass has one dataset",
        ),
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\nglass = 'BK7'\n"
            "[materials.b]\nglass = 'borosilicate crown'\n",
            r"line 6: `materials.b.glass`: BK7@N-BK7 is already material 'a'",
        ),
        (
            "[fresnel]\nbudget = { max_abs = 1, delta_e = 1 }\n[materials.a]\nglass = 'none.yml'\n",
            r"line 4: `materials.a.glass`: no glass file .*none.yml",
        ),
    ],
)
def test_bad_scenes_name_file_line_and_field(tmp_path: Path, text: str, message: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(DataError, match=message) as caught:
        reports.load_scene(path)
    assert str(caught.value).startswith(path)


@pytest.mark.gl
def test_run_chooses_writes_and_exits_1_on_an_unmeetable_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()  # empty: a run may write there
    code = main(["run", write(tmp_path, SCENE), "--out", str(out), "--quiet"])
    printed = capsys.readouterr().out
    assert code == EXIT_BREACH
    assert sorted(p.name for p in out.iterdir()) == [
        ".shadefit-run.json",
        "figures",
        "fresnel.glsl",
        "report.html",
        "results.json",
        "summary.md",
    ]
    data = json.loads((out / "results.json").read_text())
    silver, gold = data["effects"]["fresnel"]["materials"]
    assert silver["chosen"] is not None and gold["chosen"] is None
    assert "no model meets max abs 0.001" in gold["reason"] and "gold" in printed
    assert gold["emitted"] == min(gold["candidates"], key=lambda c: c["max_abs"])["model"]
    # The chosen model is the cheapest that meets the budget.
    meeting = [c for c in silver["candidates"] if c["meets"]]
    assert silver["chosen"] == min(meeting, key=lambda c: c["spirv_weighted"])["model"]
    glsl = (out / "fresnel.glsl").read_text()
    assert glsl.startswith("#version 300 es") and f"fresnel_ag_{silver['chosen']}" in glsl
    assert glsl.count("vec3 fresnel_ag_") == 1  # only what the scene uses
    report = (out / "report.html").read_text()
    assert "no model meets max abs 0.001" in report and 'class="verdict fail"' in report
    # Same scene, same versions, same command: the same bytes, figures included; an
    # earlier run's folder is replaced.
    first = _files(out)
    assert main(["run", write(tmp_path, SCENE), "--out", str(out), "--quiet"]) == EXIT_BREACH
    capsys.readouterr()
    assert _files(out) == first
    manifest = json.loads((out / ".shadefit-run.json").read_text())
    assert sorted(manifest["files"]) == sorted(
        str(p) for p in first if p.name != ".shadefit-run.json"
    )


@pytest.mark.gl
def test_a_failed_run_keeps_the_previous_outputs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    scene = write(tmp_path, SCENE.replace("0.001", "1.0"))
    assert main(["run", scene, "--out", str(out), "--quiet"]) == EXIT_OK
    before = _files(out)

    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(reports._run, "_summary", broken)
    assert main(["run", scene, "--out", str(out), "--quiet"]) == EXIT_BAD_INPUT
    assert _files(out) == before
    # Interrupted while writing the figures: still the previous outputs, no staging left.
    monkeypatch.undo()
    real_write = Path.write_bytes

    def interrupted(self: Path, data: bytes) -> int:
        if self.suffix == ".png":
            raise KeyboardInterrupt
        return real_write(self, data)

    monkeypatch.setattr(Path, "write_bytes", interrupted)
    assert main(["run", scene, "--out", str(out), "--quiet"]) == EXIT_INTERRUPTED
    monkeypatch.undo()
    assert _files(out) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]
    err = capsys.readouterr().err
    assert "interrupted; earlier outputs left as they were" in err and "Traceback" not in err


def test_progress_only_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    """The reliability issue, 16: a spinner with the step on a terminal; nothing on a
    pipe or with --quiet."""
    import io
    import sys

    from shadefit._progress import progress

    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    with progress("run", quiet=False) as say:
        say("fitting")
    terminal = io.StringIO()
    with progress("run", quiet=True, stream=terminal) as say:
        say("fitting")
    assert terminal.getvalue() == ""
    with progress("gate", quiet=False, stream=terminal) as say:
        say("running the emitted shaders on the GPU")
    assert "shadefit gate: running the emitted shaders on the GPU" in terminal.getvalue()


def test_the_output_folder_is_there_at_every_instant(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 10: the swap renamed the old folder aside before renaming the new one in.
    Every rename and delete during the replacement now finds the folder in place."""
    from shadefit.reports import _folders

    folder = tmp_path / "out"
    _folders.write_folder(folder, {"a.txt": "old"})
    seen: list[bool] = []
    real_rename, real_rmtree = Path.rename, _folders.shutil.rmtree

    def rename(self: Path, target: str | Path) -> Path:
        result = real_rename(self, target)
        seen.append(folder.is_dir())
        return result

    def rmtree(path: str | Path, *args: object, **kwargs: object) -> None:
        seen.append(folder.is_dir())
        real_rmtree(path, *args, **kwargs)  # type: ignore[arg-type]
        seen.append(folder.is_dir())

    monkeypatch.setattr(Path, "rename", rename)
    monkeypatch.setattr(_folders.shutil, "rmtree", rmtree)
    _folders.write_folder(folder, {"a.txt": "new", "b/c.txt": "more"})
    assert seen and all(seen)
    assert (folder / "a.txt").read_text() == "new" and (folder / "b" / "c.txt").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging left


@pytest.mark.gl
def test_the_command_runs_clean_in_its_own_process(tmp_path: Path) -> None:
    """The whole command as a user starts it, figure workers and interpreter exit
    included: exit 0, the summary on stdout and nothing on stderr (an exit handler of
    the worker pool once printed "Bad file descriptor" there)."""
    import os
    import subprocess
    import sys

    scene = write(tmp_path, SCENE.replace("0.001", "1.0").replace('glsl = "300es"', ""))
    command = [sys.executable, "-m", "shadefit", "run", scene, "--out", str(tmp_path / "o")]
    env = {**os.environ, "SHADEFIT_FIGURE_WORKERS": "1"}  # a worker, whatever the suite's
    done = subprocess.run(
        command, capture_output=True, text=True, timeout=600, check=False, env=env
    )
    assert (done.returncode, done.stderr) == (EXIT_OK, "")
    assert "# shadefit run: tiny" in done.stdout


def _untouched(path: Path) -> dict[str, bytes | str]:
    """Every entry under ``path`` (links and FIFOs by what they are), to compare."""
    entries: dict[str, bytes | str] = {}
    for p in (
        sorted([path, *path.rglob("*")]) if path.is_dir() and not path.is_symlink() else [path]
    ):
        if p.is_symlink():
            entries[str(p)] = f"link to {p.readlink()}"
        elif p.is_fifo():
            entries[str(p)] = "fifo"
        elif p.is_file():
            entries[str(p)] = p.read_bytes()
        else:
            entries[str(p)] = "folder"
    return entries


@pytest.mark.parametrize("case", ["user_folder", "file", "link", "fifo", "foreign_file"])
def test_run_refuses_what_it_did_not_write_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, case: str
) -> None:
    """The reliability issue, 1-4: a user's folder, an existing file, a link, a FIFO, or
    an earlier run's folder with a file a user added are refused with exit 2 before any
    fitting, and left as they were."""
    import os

    from shadefit import fits

    def no_work(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started")

    monkeypatch.setattr(fits, "fit_models", no_work)
    monkeypatch.setattr(reports._fresnel_effect, "fit_models", no_work)
    out = tmp_path / "out"
    if case == "user_folder":
        (out / "src").mkdir(parents=True)
        (out / "src" / "engine.cpp").write_text("int main() {}\n")
    elif case == "file":
        out.write_text("a user's file\n")
    elif case == "link":
        (tmp_path / "real").mkdir()
        out.symlink_to(tmp_path / "real")
    elif case == "fifo":
        os.mkfifo(out)
    else:
        out.mkdir()
        (out / ".shadefit-run.json").write_text('{"files": ["summary.md"]}')
        (out / "summary.md").write_text("a run's\n")
        (out / "notes.txt").write_text("a user's notes\n")
    before = _untouched(tmp_path)
    code = main(["run", write(tmp_path, SCENE), "--out", str(out), "--quiet"])
    assert code == EXIT_BAD_INPUT
    assert str(out) in capsys.readouterr().err
    (tmp_path / "scene.toml").unlink()
    assert _untouched(tmp_path) == {k: v for k, v in before.items() if "scene.toml" not in k}


def test_replace_asks_for_the_folder_to_be_replaced(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "src").mkdir(parents=True)
    with pytest.raises(reports._folders.OutputFolderError, match="--replace"):
        reports._folders.check_output_folder(out)
    assert reports._folders.check_output_folder(out, replace=True) == out


def test_stale_staging_folders_of_a_killed_run_are_removed(tmp_path: Path) -> None:
    """The reliability issue, 5: SIGKILL leaves a staging folder; the next run removes
    it (and leaves a live process's and anything not shadefit's)."""
    import subprocess
    import sys

    from shadefit.reports import _folders

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    stale = tmp_path / ".out.shadefit-staging-abc"
    stale.mkdir()
    (stale / ".pid").write_text(dead.stdout.strip())
    live = tmp_path / ".out.shadefit-staging-def"
    live.mkdir()
    (live / ".pid").write_text(str(os.getppid()))
    other = tmp_path / ".out.something-else"
    other.mkdir()
    _folders.write_folder(tmp_path / "out", {"a.txt": "x"})
    assert not stale.exists() and live.exists() and other.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", live.name, other.name])


def test_a_folder_from_the_first_runs_is_still_shadefit_s(tmp_path: Path) -> None:
    """Runs before the manifest wrote results.json of schema shadefit.run/1, naming its
    figures: such a folder is replaced, unless it holds anything else."""
    from shadefit.reports import _folders

    out = tmp_path / "metals"
    (out / "figures").mkdir(parents=True)
    for name in ("fresnel.glsl", "summary.md", "report.html", "figures/a.png"):
        (out / name).write_text("old")
    (out / "results.json").write_text('{"schema": "shadefit.run/1", "figures": ["figures/a.png"]}')
    assert _folders.check_output_folder(out) == out
    (out / "figures" / "mine.png").write_text("a user's")
    with pytest.raises(_folders.OutputFolderError, match=r"figures/mine\.png"):
        _folders.check_output_folder(out)


GEOMETRY_ONLY = (
    """name = "geo"
"""
    + CHECKER_ROOM
    + """[camera]
position = [0.0, 1.4, 1.6]
look_at = [0.0, 1.2, 0.0]
fov = 40.0
resolution = [64, 48]
[points.p]
position = [0.0, 1.2, 0.0]
cube_size = 32
"""
)


@pytest.mark.gl
@pytest.mark.parametrize("header", ["", "effects = []\n"], ids=["no-effects-key", "empty-effects"])
def test_a_scene_of_geometry_alone_runs_its_checks(tmp_path: Path, header: str) -> None:
    scene = write(tmp_path, header + GEOMETRY_ONLY)
    loaded = reports.load_scene(scene)
    assert loaded.effects == () and [s.effect for s in loaded.setups] == ["geometry"]
    out = tmp_path / "out"
    assert main(["run", scene, "--out", str(out), "--quiet"]) == EXIT_OK
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert list(results["effects"]) == ["geometry"] and results["passed"] is True
    assert not (out / "fresnel.glsl").exists()  # nothing to emit, no shader file
    assert main(["render", scene, "--view", "cube:p", "--out", str(tmp_path / "r"), "--quiet"]) == 0


def test_no_effects_and_no_room_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"line 1: `effects`: a scene without effects .* \[room\]"):
        reports.load_scene(write(tmp_path, 'effects = []\n[materials.a]\nmetal = "Au"\n'))
