"""The effect interface is the whole seam: a second effect, defined here and knowing
nothing of Fresnel, plugs into ``shadefit run`` and ``shadefit gate`` beside Fresnel, and
shares the shader file, the checks, results.json, the summary and the page."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shadefit import glrun, reports
from shadefit.fits import Budget, Candidate, Choice, ShaderPart, choose, glsl_float
from shadefit.reports import CheckRow, ChoiceRow, Node, RunContext, Section

pytestmark = pytest.mark.gl

#: A constant rounded to one decimal is the cheap candidate; the exact one costs more.
VALUE = 0.4375


@dataclass(frozen=True)
class ToySetup:
    value: float
    budget: Budget
    effect: str = "toy"

    def measure(self, context: RunContext) -> ToyMeasured:
        candidates = [
            Candidate("rounded", {"error": abs(self.value - round(self.value, 1))}, 1.0),
            Candidate("exact", {"error": 0.0}, 2.0),
        ]
        return ToyMeasured(self, choose(candidates, self.budget))


@dataclass(frozen=True)
class ToyMeasured:
    setup: ToySetup
    choice: Choice
    effect: str = "toy"
    values: list[float] = field(default_factory=list)

    @property
    def emitted_value(self) -> float:
        exact = self.choice.emitted.knob == "exact"
        return self.setup.value if exact else round(self.setup.value, 1)

    @property
    def failures(self) -> list[str]:
        return [] if self.choice.chosen else ["toy: no candidate meets the budget"]

    def shader(self, context: RunContext) -> ShaderPart:
        literal = glsl_float(self.emitted_value)
        return ShaderPart(
            "a toy constant",
            (f"toy: {self.choice.emitted.knob}",),
            "",
            f"\nvec3 toy_value(float x) {{ return vec3({literal} + x); }}",
        )

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        out = glrun.evaluate(glsl, {"y": "toy_value(x)"}, {"x": np.zeros(8, np.float32)})
        self.values[:] = [float(v) for v in out["y"][:, 0]]
        error = float(np.max(np.abs(out["y"] - self.setup.value)))
        return [
            CheckRow(
                "toy",
                "toy",
                self.choice.emitted.knob,
                "toy_value",
                "error",
                error,
                self.setup.budget["error"],
            )
        ]

    def section(self, glsl: str, rows: Any, context: RunContext) -> Section:
        return Section(
            "table.html.j2",
            {
                "title": "Toy <effect>",
                "paragraphs": ["A constant."],
                "head": ["candidate", "error"],
                "rows": [[c.knob, c.metrics["error"]] for c in self.choice.candidates],
                "figures": [],
            },
            (),
            self.results(),
        )

    def summary_rows(self) -> list[str]:
        return ["", f"toy: {self.choice.emitted.knob}"]

    def choice_rows(self) -> list[ChoiceRow]:
        pick = self.choice.emitted
        return [ChoiceRow("toy", "toy", "error 0.1", pick.knob, True, f"{pick.cost:g}", "<error>")]

    def results(self) -> dict[str, Any]:
        return {"emitted": self.choice.emitted.knob, "gpu": self.values}


class ToyEffect:
    name = "toy"
    scene_tables: tuple[str, ...] = ("toy",)

    def read_scene(self, root: Node, scene: object = None) -> ToySetup:
        table = root.require("toy", "the toy table").table(("value", "budget"))
        return ToySetup(
            table.require("value", "a number").number(),
            table.require("budget", "a budget").budget(("error",)),
        )

    def read_gate(self, table: Node) -> ToySetup:
        return self.read_scene(Node({"toy": table.value}, (), table.source, {}))


SCENE = f"""name = "seam"
effects = ["fresnel", "toy"]

[fresnel]
models = ["schlick", "f82"]
budget = {{ max_abs = 0.1, delta_e = 5.0 }}

[materials.silver]
metal = "Ag"

[toy]
value = {VALUE}
budget = {{ error = 0.1 }}
"""


@pytest.fixture
def toy(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(reports.EFFECTS, "toy", ToyEffect())


def test_a_second_effect_runs_beside_fresnel(toy: None, tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(SCENE, encoding="utf-8")
    scene = reports.load_scene(path)
    assert scene.effects == ("fresnel", "toy")
    result = reports.run_scene(scene, tmp_path / "out", "test", "0")
    assert result.passed and [o.measured.effect for o in result.outcomes] == ["fresnel", "toy"]
    glsl = (tmp_path / "out" / reports.SHADER_FILE).read_text()
    assert glsl.count("#version") == 1 and "fresnel_ag(" in glsl and "toy_value(" in glsl
    assert "Fresnel approximations for metals (thesis result I); a toy constant." in glsl
    document = json.loads((tmp_path / "out" / "results.json").read_text())
    assert document["effects"]["toy"] == {"emitted": "rounded", "gpu": [float(np.float32(0.4))] * 8}
    assert {row["effect"] for row in document["gate"]} == {"fresnel", "toy"}
    page = (tmp_path / "out" / "report.html").read_text()
    assert "<h2>Toy &lt;effect&gt;</h2>" in page and "Fresnel: choices" in page
    assert "toy: rounded" in (tmp_path / "out" / "summary.md").read_text()
    first = page.split('<nav class="contents">')[0]  # the first screen: the choices table
    assert "<td>rounded</td>" in first and "&lt;error&gt;" in first
    assert '<a href="#effect-toy">toy</a>' in page and '<section id="effect-toy">' in page


def test_a_second_effect_in_a_gate_file(toy: None, tmp_path: Path) -> None:
    path = tmp_path / "gate.toml"
    path.write_text(
        f'[gate]\neffects = ["toy"]\n[toy]\nvalue = {VALUE}\nbudget = {{ error = 0.01 }}\n',
        encoding="utf-8",
    )
    spec = reports.load_budgets(path)
    result = reports.run_gate(spec, "test", "0")
    (row,) = result.rows
    assert (row.effect, row.candidate, row.passed) == ("toy", "exact", True)
    assert row.measured == abs(float(np.float32(VALUE)) - VALUE)
