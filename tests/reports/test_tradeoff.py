"""``shadefit tradeoff``: costs measured in one run, the Pareto front, the outputs."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

import reports
from shadefit.cli import EXIT_BAD_INPUT, EXIT_OK, main

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def tradeoff() -> reports.Tradeoff:
    return reports.measure_tradeoff(["Ag", "Fe"], ["schlick", "lazanyi", "exact_rgb"], repeats=3)


def test_rows_and_costs(tradeoff: reports.Tradeoff) -> None:
    rows = {r.model: r for r in tradeoff.rows}
    assert rows["schlick"].gpu_ratio == 1.0 and tradeoff.device and tradeoff.clock
    assert rows["schlick"].spirv.transcendental == 0
    assert rows["lazanyi"].spirv.transcendental == 2  # one log2, one vec3 exp2
    assert rows["exact_rgb"].spirv.division >= 1
    assert rows["exact_rgb"].gpu_ns > rows["schlick"].gpu_ns
    assert rows["lazanyi"].worst_max_abs < rows["schlick"].worst_max_abs
    assert all(r.jax_evaluations_per_s > 0 for r in tradeoff.rows)
    assert set(rows["lazanyi"].max_abs_by_metal) == {"Ag@McPeak", "Fe@Johnson"}


def test_pareto_front(tradeoff: reports.Tradeoff) -> None:
    front = tradeoff.pareto
    assert "schlick" in front  # the cheapest is never dominated
    best = min(tradeoff.rows, key=lambda r: r.worst_max_abs)
    assert best.model in front


def test_outputs(tradeoff: reports.Tradeoff) -> None:
    table = list(csv.DictReader(io.StringIO(tradeoff.as_csv())))
    assert [r["model"] for r in table] == ["schlick", "lazanyi", "exact_rgb"]
    data = json.loads(tradeoff.as_json())
    assert data["device"] == tradeoff.device and len(data["rows"]) == 3
    assert tradeoff.plot_png().startswith(b"\x89PNG\r\n\x1a\n")


def test_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t"
    argv = ["tradeoff", "--metals", "Al", "--model", "schlick,f82", "--repeats", "1"]
    assert main([*argv, "--out", str(out)]) == EXIT_OK
    assert {p.name for p in out.iterdir()} == {"tradeoff.csv", "tradeoff.json", "tradeoff.png"}
    assert main(["tradeoff", "--metals", "Xx", "--out", str(tmp_path / "bad")]) == EXIT_BAD_INPUT
    assert not (tmp_path / "bad").exists()
    assert "unknown metal 'Xx'" in capsys.readouterr().err
