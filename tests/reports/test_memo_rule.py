"""The dependency rule of the run's memo (issue 27), proved by counting recomputations,
never by timing: a second run of an unchanged scene recomputes nothing; a changed
material's metal recomputes that material's fits and nothing of the room; a changed
reflector budget recomputes no trace, reference or lookup; a changed wall colour
recomputes the room's traces and references and no fit."""

from __future__ import annotations

import copy
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

import shadefit
from shadefit.data import memo

SCENE: dict[str, Any] = {
    "name": "memo-rule",
    "glsl": "330",
    "effects": ["fresnel", "reflect", "clustering"],
    "fresnel": {"models": ["schlick", "f82"], "budget": {"max_abs": 0.1, "delta_e": 5.0}},
    "materials": {"gold": {"metal": "Au"}, "silver": {"metal": "Ag"}},
    "reflect": {
        "budget": {"p99_angle": 5.0, "radiance_rmse": 0.5},
        "methods": ["classical", "fixed_point:1", "robust:8x1"],
        "reflectors": {"ball": {"point": "p"}},
    },
    "clustering": {
        "budget": {"irradiance_error": 0.5},
        "sides": [2, 4],
        "variants": ["point", "oriented"],
        "receivers": {"plaster": {"point": "p"}},
    },
    "room": {"min": [-2.0, 0.0, -2.0], "max": [2.0, 3.0, 2.0], "surface": "wall", "back": "warm"},
    "surfaces": {
        "wall": {
            "kind": "emitter",
            "radiance": {
                "pattern": "checker",
                "colours": [[0.9, 0.8, 0.7], [0.1, 0.2, 0.4]],
                "size": 0.5,
            },
        },
        "warm": {"kind": "emitter", "radiance": {"pattern": "constant", "colour": [0.9, 0.5, 0.3]}},
        "gold": {"kind": "metal", "material": "gold"},
        "silver": {"kind": "metal", "material": "silver"},
        "plaster": {
            "kind": "diffuse",
            "albedo": [0.8, 0.8, 0.8],
            "radiance": {"pattern": "constant", "colour": [0.5, 0.5, 0.5]},
        },
    },
    "shapes": [
        {
            "name": "ball",
            "kind": "sphere",
            "radius": 0.3,
            "surface": "gold",
            "transform": {"translate": [-0.4, 1.2, 0.0]},
        },
        {
            "name": "plaster",
            "kind": "sphere",
            "radius": 0.25,
            "surface": "plaster",
            "transform": {"translate": [0.5, 1.2, 0.0]},
        },
        {
            "name": "spoon",
            "kind": "sphere",
            "radius": 0.1,
            "surface": "silver",
            "transform": {"translate": [0.0, 0.3, 1.0]},
        },
    ],
    "camera": {
        "position": [0.0, 1.4, 1.8],
        "look_at": [0.0, 1.2, 0.0],
        "fov": 45.0,
        "resolution": [48, 36],
    },
    "points": {"p": {"position": [0.0, 1.2, 0.0], "cube_size": 16}},
}
#: The memo kinds of what the room's geometry computes (traces, references, lookups).
ROOM_KINDS = (
    "geometry.traced_set",
    "geometry.corner_hits",
    "reflect.reference",
    "reflect.evaluate",
    "clustering.texel_reference",
    "clustering.shade",
    "clustering.reduce",
)


def _run(scene: dict[str, Any]) -> Counter[tuple[str, str]]:
    """The memo's counts of one in-process run of ``scene`` (nothing written)."""
    before = Counter(memo.STATS)
    results = shadefit.run_scene(scene, studies=False)
    assert results["verdict"]  # a verdict, met or not
    after = Counter(memo.STATS)
    after.subtract(before)
    return +after


def _misses(counts: Counter[tuple[str, str]], kind: str) -> int:
    return counts[kind, "miss"]


@pytest.mark.slow
@pytest.mark.gl
def test_each_change_recomputes_only_what_reads_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(tmp_path / "cache"))
    first = _run(SCENE)
    for kind in ("fits.fit_models", *ROOM_KINDS):
        assert _misses(first, kind) > 0, kind  # the first run computed each kind

    again = _run(copy.deepcopy(SCENE))
    assert {k: n for k, n in again.items() if k[1] != "hit"} == {}  # nothing recomputed
    assert sum(again.values()) > 0

    metal = copy.deepcopy(SCENE)
    metal["materials"]["silver"] = {"metal": "Ag", "dataset": "Johnson"}
    changed = _run(metal)
    assert _misses(changed, "fits.fit_models") == 1  # silver's, not gold's
    for kind in ROOM_KINDS:
        assert _misses(changed, kind) == 0, kind

    budget = copy.deepcopy(SCENE)
    budget["reflect"]["reflectors"]["ball"]["budget"] = {"p99_angle": 4.0, "radiance_rmse": 0.4}
    changed = _run(budget)
    for kind in ("fits.fit_models", *ROOM_KINDS):
        assert _misses(changed, kind) == 0, kind

    wall = copy.deepcopy(SCENE)
    wall["surfaces"]["warm"]["radiance"]["colour"] = [0.3, 0.5, 0.9]
    changed = _run(wall)
    assert _misses(changed, "fits.fit_models") == 0
    for kind in ("geometry.traced_set", "reflect.reference", "clustering.texel_reference"):
        assert _misses(changed, kind) > 0, kind
