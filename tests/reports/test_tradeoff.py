"""``shadefit tradeoff``: costs measured in one run, the Pareto front, the outputs."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from shadefit import reports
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
    assert all(r.gpu_ns > 0 for r in tradeoff.rows)  # timings: in benchmarks, not here
    assert rows["lazanyi"].worst_max_abs < rows["schlick"].worst_max_abs
    assert all(r.jax_evaluations_per_s > 0 for r in tradeoff.rows)
    assert set(rows["lazanyi"].max_abs_by_metal) == {"Ag@McPeak", "Fe@Johnson"}


def _row(model: str, gpu_ns: float, error: float) -> reports.TradeoffRow:
    from shadefit import glrun

    cost = glrun.SpirvCost(1, 1, 0, 0, 0, 1, 0, 0)
    return reports.TradeoffRow(model, error, 0.0, {}, gpu_ns, gpu_ns, cost, 1.0, 1)


def test_pareto_front() -> None:
    """On given timings (measured ones vary with the machine's load): a model is on the
    front unless another is at least as fast and as accurate, and better in one."""
    rows = (
        _row("cheap", 1.0, 0.10),
        _row("dominated", 2.0, 0.20),
        _row("middle", 2.0, 0.05),
        _row("tie", 2.0, 0.05),
        _row("best", 9.0, 0.001),
    )
    tradeoff = reports.Tradeoff("device", "clock", ("Au",), rows, 1, 1.0)
    assert tradeoff.pareto == ["cheap", "middle", "tie", "best"]


def test_the_baseline_is_always_timed() -> None:
    only = reports.measure_tradeoff(["Al"], ["f82"], repeats=1)
    assert [r.model for r in only.rows] == ["f82"]
    # The ratio is to Schlick, timed in the same rounds though not asked for (it was the
    # fastest model measured, so 1.000 for any model alone).
    assert only.baseline_ns > 0
    assert only.rows[0].gpu_ratio == only.rows[0].gpu_ns / only.baseline_ns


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
