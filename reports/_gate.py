"""``shadefit gate``: the GPU checks of a budget file, as a table, JSON and JUnit XML.

Per metal and model five checks: ``finite`` (no NaN or Inf), ``parity`` (GPU float32
against the float64 JAX model, ≤ 1e-5), ``reproduces`` (the GPU's error against the
spectral truth equals the fit's reported one to 1e-5), and the budgets ``max_abs`` and
``delta_e``.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np

import glrun
from fits import FittedMetal, Provenance, fit_models
from fresnel import ColourSettings, load_metal

from ._budgets import GateSpec
from ._gpu_checks import PARITY_TOLERANCE, REPRODUCE_TOLERANCE, GPUCheck, run_gpu_checks

__all__ = ["CheckRow", "GateResult", "run_gate"]


@dataclass(frozen=True)
class CheckRow:
    metal: str
    model: str
    check: str
    measured: float
    limit: float
    passed: bool

    def as_dict(self) -> dict[str, Any]:
        return {
            "metal": self.metal,
            "model": self.model,
            "check": self.check,
            "measured": self.measured if np.isfinite(self.measured) else str(self.measured),
            "limit": self.limit,
            "passed": self.passed,
        }


@dataclass(frozen=True)
class GateResult:
    spec: GateSpec
    device: str
    rows: tuple[CheckRow, ...]
    checks: tuple[GPUCheck, ...]
    command: str
    version: str

    @property
    def passed(self) -> bool:
        return all(row.passed for row in self.rows)

    @property
    def failures(self) -> list[CheckRow]:
        return [row for row in self.rows if not row.passed]

    def table(self) -> str:
        lines = [
            f"shadefit gate: {self.spec.source} on {self.device}",
            f"{'metal':12} {'model':12} {'check':11} {'measured':>11} {'limit':>10}  result",
        ]
        for row in self.rows:
            lines.append(
                f"{row.metal:12} {row.model:12} {row.check:11} {row.measured:11.3e} "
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
                    f"{r.metal} {r.model} {r.check} {r.measured:.3e} > {r.limit:.3e}"
                    for r in self.failures
                )
            )
        )
        return "\n".join(lines) + "\n"

    def as_json(self) -> str:
        document = {
            "schema": "shadefit.gate/1",
            "shadefit_version": self.version,
            "command": self.command,
            "budgets": self.spec.source,
            "device": self.device,
            "glsl": self.spec.glsl,
            "method": self.spec.method,
            "weighting": self.spec.weighting,
            "passed": self.passed,
            "rows": [row.as_dict() for row in self.rows],
            "gpu_checks": [check.as_dict() for check in self.checks],
        }
        return json.dumps(document, indent=1, allow_nan=False) + "\n"

    def as_junit(self) -> str:
        """JUnit XML: one test suite, one test case per metal, model and check."""
        suite = ET.Element(
            "testsuite",
            name="shadefit gate",
            tests=str(len(self.rows)),
            failures=str(len(self.failures)),
            errors="0",
            skipped="0",
        )
        properties = ET.SubElement(suite, "properties")
        for name, value in (
            ("device", self.device),
            ("budgets", self.spec.source),
            ("glsl", self.spec.glsl),
            ("shadefit", self.version),
        ):
            ET.SubElement(properties, "property", name=name, value=value)
        for row in self.rows:
            case = ET.SubElement(
                suite, "testcase", classname=f"{row.metal}.{row.model}", name=row.check, time="0"
            )
            if not row.passed:
                failure = ET.SubElement(
                    case,
                    "failure",
                    message=f"{row.check} {row.measured:.6g} exceeds {row.limit:.6g}",
                    type="BudgetExceeded",
                )
                failure.text = (
                    f"{row.metal} {row.model}: {row.check} = {row.measured!r}, limit {row.limit!r}"
                )
        root = ET.Element(
            "testsuites", tests=suite.get("tests", "0"), failures=suite.get("failures", "0")
        )
        root.append(suite)
        ET.indent(root)
        return (
            '<?xml version="1.0" encoding="UTF-8"?>\n'
            + ET.tostring(root, encoding="unicode")
            + "\n"
        )


def _rows(spec: GateSpec, checks: list[GPUCheck], labels: dict[str, str]) -> list[CheckRow]:
    rows = []
    for check in checks:
        metal = labels[check.metal]
        budget = spec.budgets[(metal, check.model)]
        reproduce = float(np.max(np.abs(check.max_abs - check.reported_max_abs)))
        for name, measured, limit in (
            ("finite", 0.0 if check.finite else np.inf, 0.0),
            ("parity", check.parity_max_abs, PARITY_TOLERANCE),
            ("reproduces", reproduce, REPRODUCE_TOLERANCE),
            ("max_abs", float(np.max(check.max_abs)), budget.max_abs),
            ("delta_e", check.delta_e_max, budget.delta_e),
        ):
            passed = bool(np.isfinite(measured) and measured <= limit)
            rows.append(CheckRow(metal, check.model, name, float(measured), limit, passed))
    return rows


def run_gate(
    spec: GateSpec, command: str, version: str, settings: ColourSettings | None = None
) -> GateResult:
    """Fit, emit and run on the GPU everything ``spec`` names; compare with its budgets.

    Raises :class:`glrun.GLUnavailableError` when there is no GL (the caller exits 2).
    """
    context = glrun.gl_context()  # fail early, before any fitting
    settings = settings or ColourSettings()
    fitted, labels = [], {}
    for name in spec.metals:
        metal = load_metal(name)
        labels[metal.label] = name
        fits = fit_models(metal, spec.models, spec.method, "rgb", settings, spec.weighting)
        fitted.append(FittedMetal(metal, tuple(fits)))
    provenance = Provenance(command, settings, spec.method, spec.weighting, 512, version)
    checks, _ = run_gpu_checks(fitted, provenance, spec.glsl)
    return GateResult(
        spec=spec,
        device=context.info.describe(),
        rows=tuple(_rows(spec, checks, labels)),
        checks=tuple(checks),
        command=command,
        version=version,
    )
