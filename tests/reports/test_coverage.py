"""A reflector, receiver or glass the camera does not see is refused before any effect
measures (issue 27: say what is wrong with an input before doing any work): the
refusal names its table, writes no output, and comes before the Fresnel fits, which
these tests forbid outright."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from shadefit.cli import main
from shadefit.reports import _effect, load_scene
from tests.reports import test_clustering_effect, test_reflect_effect, test_refract_effect
from tests.reports.rooms import write_scene

#: Each effect's test scene, and the edit that puts its shape behind the camera (every
#: camera there looks along -z from z >= 1.6, inside a room that ends at z = 2).
HIDDEN = {
    "reflect": (
        test_reflect_effect.SCENE,
        [
            ("translate = [0.0, 1.2, 0.0] }", "translate = [0.0, 1.2, 1.9] }"),
            ("radius = 0.3", "radius = 0.05"),
        ],
        r"line \d+: `reflect.reflectors.ball`: reflector 'ball' covers no pixel of the camera",
    ),
    "clustering": (
        test_clustering_effect.SCENE,
        [
            ("translate = [0.45, 1.2, 0.0]", "translate = [0.45, 1.2, 1.95]"),
            ("radius = 0.25", "radius = 0.02"),
        ],
        r"line \d+: `clustering.receivers.plaster`: receiver 'plaster' covers no pixel",
    ),
    "refract": (
        test_refract_effect.SCENE,
        [("centre = [-0.4, 1.2, 0.0], radius = 0.3", "centre = [-0.4, 1.2, 1.9], radius = 0.05")],
        r"line \d+: `refract.glasses.ball`: glass 'ball' \(where the room does not hide it\) "
        r"covers no pixel",
    ),
}


@pytest.mark.gl
@pytest.mark.parametrize("effect", sorted(HIDDEN))
def test_a_shape_the_camera_cannot_see_is_refused_before_any_work(
    tmp_path: Path,
    effect: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    text, edits, message = HIDDEN[effect]
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)

    def measured(*_: Any) -> None:
        raise AssertionError("an effect measured before the scene was refused")

    scene = load_scene(write_scene(tmp_path, text))
    for setup in scene.setups:  # no setup may measure: the refusal comes first
        monkeypatch.setattr(type(setup), "measure", measured)
    out = tmp_path / "out"
    code = main(["run", str(tmp_path / "scene.toml"), "--out", str(out), "--quiet"])
    assert code == 2
    assert not out.exists()
    assert re.search(message, capsys.readouterr().err), message


@pytest.mark.parametrize("effect", sorted(HIDDEN))
def test_a_shape_the_camera_sees_passes_the_preflight(tmp_path: Path, effect: str) -> None:
    scene = load_scene(write_scene(tmp_path, HIDDEN[effect][0]))
    checked = [s for s in scene.setups if isinstance(s, _effect.Preflighted)]
    assert [s.effect for s in checked] == [effect]
    checked[0].preflight()
