"""``shadefit run --no-studies`` (issue 27): the studies are neither computed (the memo's
counts of their kinds stay zero, with an empty cache) nor reported, the choices and the
GPU checks are the full run's, and the report, summary.md and results.json say what
was left out."""

from __future__ import annotations

import copy
import json
from collections import Counter
from pathlib import Path

import pytest

import shadefit
from shadefit.data import memo
from shadefit.reports._effect import STUDIES_LEFT_OUT
from tests.reports.test_memo_rule import SCENE

#: The memo kinds only the studies compute.
STUDY_KINDS = (
    "reports.reflect_visible",
    "reports.clustering_offsets",
    "reports.clustering_box_study",
    "clustering.traced_irradiance",
)


def _choices(results: dict[str, object]) -> dict[str, object]:
    effects = results["effects"]
    assert isinstance(effects, dict)
    return {
        "reflect": {k: v["emitted"] for k, v in effects["reflect"]["reflectors"].items()},
        "clustering": {k: v["emitted"] for k, v in effects["clustering"]["receivers"].items()},
        "fresnel": {m["material"]: m["emitted"] for m in effects["fresnel"]["materials"]},
    }


@pytest.mark.slow
@pytest.mark.gl
def test_no_studies_leaves_them_out_and_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(tmp_path / "cache"))
    before = Counter(memo.STATS)
    out = tmp_path / "gate"
    lean = shadefit.run_scene(copy.deepcopy(SCENE), out=out, studies=False)
    counts = Counter(memo.STATS)
    counts.subtract(before)
    for kind in STUDY_KINDS:
        assert counts[kind, "miss"] == 0 and counts[kind, "hit"] == 0, kind
    assert lean["studies_left_out"] == {k: STUDIES_LEFT_OUT[k] for k in ("reflect", "clustering")}
    reflector = lean["effects"]["reflect"]["reflectors"]["ball"]
    assert reflector["size_study"] is None and reflector["offset_study"] is None
    assert reflector["resolution_p99_angle"] == {}
    assert lean["effects"]["clustering"]["box_study"] is None
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert not [f for f in figures if f.endswith(("_size.png", "_offset.png", "_resolution.png"))]
    assert "clustering_box.png" not in figures
    assert "Left out (--no-studies)" in (out / "summary.md").read_text(encoding="utf-8")
    assert (out / "report.html").read_text(encoding="utf-8").count("Left out (--no-studies)") == 2
    assert json.loads((out / "results.json").read_text())["studies_left_out"]

    full = shadefit.run_scene(copy.deepcopy(SCENE))
    counts = Counter(memo.STATS)
    counts.subtract(before)
    for kind in STUDY_KINDS:
        assert counts[kind, "miss"] > 0, kind  # the full run computes them
    assert full["studies_left_out"] == {}
    studied = full["effects"]["reflect"]["reflectors"]["ball"]
    assert studied["size_study"] and studied["offset_study"] and studied["resolution_p99_angle"]
    box = full["effects"]["clustering"]["box_study"]["irradiance_error"]
    assert box["oriented:8"][-1] <= 0.02  # s = 0.85 in the prototype's box (the thesis)
    assert _choices(full) == _choices(lean)
    assert full["gate"] == lean["gate"]  # the same checks


@pytest.mark.gl
def test_a_vpl_scene_is_rendered_once_and_its_timings_are_a_study(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The reference, full visibility and every candidate's image come from the memo on
    a second run (the same metrics, the same choice); the serial/parallel timings are
    measured in each run unless --no-studies leaves them out."""
    from tests.reports.test_vpl_effect import SMALL

    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(tmp_path / "cache"))
    scene = tmp_path / "scene.toml"
    scene.write_text(SMALL, encoding="utf-8")
    runs = []
    for studies in (True, True, False):
        before = Counter(memo.STATS)
        results = shadefit.run_scene(scene, studies=studies)
        counts = Counter(memo.STATS)
        counts.subtract(before)
        runs.append((results["effects"]["vpl"], counts["reports.vpl_candidates", "miss"]))
    (first, computed), (second, again), (lean, _) = runs
    assert computed == 1 and again == 0
    assert first["candidates"] == second["candidates"] == lean["candidates"]
    assert first["chosen"] == second["chosen"] == lean["chosen"]
    assert first["timings"] and second["timings"] and lean["timings"] == {}
