"""``shadefit gate``: every effect of a gate file emitted into one shader file, run on the
GPU, and each function's checks held to their limits; as a table, JSON and JUnit XML.

Fresnel (per metal and model): ``finite`` (no NaN or Inf), ``parity`` (GPU float32
against the float64 JAX model, ≤ 1e-5), ``reproduces`` (the GPU's error against the
spectral truth equals the fit's reported one to 1e-5), and the budgets ``max_abs`` and
``delta_e``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from shadefit import glrun
from shadefit.fresnel import ColourSettings

from ._budgets import GateSpec
from ._effect import CheckRow, RunContext, shader_file
from ._junit import junit_xml
from ._results import verdict

__all__ = ["GateResult", "run_gate"]


@dataclass(frozen=True)
class GateResult:
    spec: GateSpec
    device: str
    rows: tuple[CheckRow, ...]
    details: dict[str, Any]  # effect → its results.json part
    command: str
    version: str

    @property
    def passed(self) -> bool:
        return all(row.passed for row in self.rows)

    @property
    def failures(self) -> list[CheckRow]:
        return [row for row in self.rows if not row.passed]

    def table(self) -> str:
        ran = {(r.check, r.ran_on) for r in self.rows if r.ran_on}
        lines = [
            f"shadefit gate: {self.spec.source} on {self.device}",
            *(f"{check} rows ran on {where}" for check, where in sorted(ran)),
            f"{'item':12} {'candidate':12} {'check':11} {'measured':>11} {'limit':>10}  result",
        ]
        for row in self.rows:
            lines.append(
                f"{row.item:12} {row.candidate:12} {row.check:11} {row.measured:11.3e} "
                f"{row.limit:10.3e}  {'pass' if row.passed else 'FAIL'}"
            )
        failed = len(self.failures)
        lines.append(
            f"{len(self.rows) - failed} passed, {failed} failed"
            + (
                ""
                if not failed
                else ": "
                + "; ".join(
                    f"{r.item} {r.candidate} {r.check} {r.measured:.3e} > {r.limit:.3e}"
                    for r in self.failures
                )
            )
        )
        return "\n".join(lines) + "\n"

    def as_json(self) -> str:
        document = {
            "schema": "shadefit.gate/2",
            "shadefit_version": self.version,
            "command": self.command,
            "budgets": self.spec.source,
            "device": self.device,
            "glsl": self.spec.glsl,
            "passed": self.passed,
            "verdict": verdict([], self.rows, "all GPU checks passed"),
            "rows": [row.as_dict() for row in self.rows],
            "effects": self.details,
        }
        return json.dumps(document, indent=1, allow_nan=False) + "\n"

    def as_junit(self) -> str:
        """JUnit XML: one test suite, one test case per metal, model and check."""
        properties = (
            ("device", self.device),
            ("budgets", self.spec.source),
            ("glsl", self.spec.glsl),
            ("shadefit", self.version),
        )
        return junit_xml("shadefit gate", self.rows, properties)


def run_gate(
    spec: GateSpec,
    command: str,
    version: str,
    settings: ColourSettings | None = None,
    progress: Callable[[str], None] | None = None,
) -> GateResult:
    """Emit and run on the GPU everything ``spec`` names; compare with its budgets.

    Raises :class:`glrun.GLUnavailableError` when there is no GL (the caller exits 2).
    """
    gl = glrun.gl_context()  # fail early, before any fitting
    settings = settings or ColourSettings()
    context = RunContext(
        spec.source, command, version, settings, spec.glsl, progress or (lambda _: None)
    )
    measured = [setup.measure(context) for setup in spec.setups]
    glsl = shader_file(measured, context)
    rows = [row for m in measured for row in m.gpu_checks(glsl, context)]
    return GateResult(
        spec=spec,
        device=gl.info.describe(),
        rows=tuple(rows),
        details={m.effect: m.results() for m in measured},
        command=command,
        version=version,
    )
