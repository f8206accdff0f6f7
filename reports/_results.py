"""The result types of ``shadefit run`` and ``shadefit gate``: what every effect gave, the
GPU check rows, and the verdict. Only data: the pages and files are built from these."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._effect import CheckRow, Measured, Section
from ._junit import junit_xml
from ._scene import Scene

__all__ = ["EffectOutcome", "RunResult", "verdict"]


@dataclass(frozen=True)
class EffectOutcome:
    """One effect of a run: its measured candidates, its GPU check rows, its section."""

    measured: Measured
    rows: tuple[CheckRow, ...]
    section: Section


def verdict(failures: list[str], rows: tuple[CheckRow, ...], passed_text: str) -> str:
    """One sentence: ``passed_text``, or every budget and GPU check that failed, each
    saying which check of which function it was."""
    failed = [
        f"{r.item}: GPU check {r.check} of {r.function} failed ({r.measured:.3g} > {r.limit:.3g})"
        for r in rows
        if not r.passed
    ]
    if not failures and not failed:
        return passed_text
    return "FAILED: " + "; ".join([*failures, *failed])


@dataclass(frozen=True)
class RunResult:
    """A run of a scene: every effect's outcome, the device the checks ran on, the folder
    written (None when nothing was asked to be written) and ``results``, the document
    results.json holds."""

    scene: Scene
    outcomes: tuple[EffectOutcome, ...]
    device: str
    folder: Path | None
    results: dict[str, Any] = field(default_factory=dict)

    @property
    def rows(self) -> tuple[CheckRow, ...]:
        return tuple(row for outcome in self.outcomes for row in outcome.rows)

    @property
    def failures(self) -> list[str]:
        """The budgets no candidate met, per effect."""
        return [f for outcome in self.outcomes for f in outcome.measured.failures]

    @property
    def gpu_passed(self) -> bool:
        return all(row.passed for row in self.rows)

    @property
    def passed(self) -> bool:
        """Every budget met by a chosen candidate, and every GPU check passed."""
        return not self.failures and self.gpu_passed

    @property
    def verdict(self) -> str:
        return verdict(self.failures, self.rows, "all budgets met, GPU checks passed")

    def as_junit(self, version: str) -> str:
        """JUnit XML of every GPU check row of every effect (``shadefit run --junit``),
        with the budgets no candidate met as failed cases of their own."""
        properties = (
            ("device", self.device),
            ("scene", self.scene.source),
            ("glsl", self.scene.glsl),
            ("shadefit", version),
        )
        unmet = [
            (o.measured.effect, reason) for o in self.outcomes for reason in o.measured.failures
        ]
        return junit_xml(f"shadefit run {self.scene.name}", self.rows, properties, unmet)
