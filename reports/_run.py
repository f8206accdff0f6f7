"""``shadefit run``: a scene's cheapest shaders that meet its budgets, proven on the GPU.

For each material every candidate model is fitted; its static cost is measured from the
SPIR-V it compiles to (glrun.spirv_cost, after spirv-opt -O, with that material's
constants: component operations, divisions and transcendentals weighted 4, as GPUs issue
them at a quarter rate); the cheapest model that meets the material's budget (max abs
RGB error and CIEDE2000) is chosen (ties: fewer instructions, then the hand count). One GLSL file
with only the chosen models runs through the GPU checks. Outputs go to a new folder that
replaces the old one only when complete, so a failed run leaves the previous outputs.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import glrun
from fits import FittedMetal, ModelFit, Provenance, emit_glsl, fit_models
from fresnel import load_metal
from fresnel._model_table import MODELS, StaticCost

from ._figures import (
    curves_png,
    errors_png,
    f0_spread_png,
    optical_constants_png,
    pareto_png,
    shortcut_png,
    swatches_png,
)
from ._gpu_checks import PARITY_TOLERANCE, GPUCheck, run_gpu_checks
from ._html import Figure, report_html
from ._report_data import material_data
from ._scene import Material, Scene
from ._swatches import SWATCH_PIXELS, render_swatch

__all__ = ["Choice", "RunResult", "run_scene"]


def spirv_weighted(cost: glrun.SpirvCost) -> int:
    """One number to rank SPIR-V by: component operations, with divisions and
    transcendentals weighted by their quarter-rate throughput (as the hand counts)."""
    components = StaticCost(
        cost.arithmetic_components, cost.division_components, cost.transcendental_components
    )
    return components.weighted


@dataclass(frozen=True)
class Candidate:
    model: str
    max_abs: float
    delta_e: float
    spirv_instructions: int
    spirv_weighted: int
    meets: bool


@dataclass(frozen=True)
class Choice:
    material: Material
    label: str
    chosen: str | None
    emitted: str  # the chosen model, or the most accurate one when none meets the budget
    candidates: tuple[Candidate, ...]

    @property
    def emitted_candidate(self) -> Candidate:
        return next(c for c in self.candidates if c.model == self.emitted)

    @property
    def reason(self) -> str:
        if self.chosen is None:
            best = min(self.candidates, key=lambda c: c.max_abs)
            return (
                f"no model meets max abs {self.material.max_abs:g} and dE2000 "
                f"{self.material.delta_e:g}; the best, {best.model}, reaches max abs "
                f"{best.max_abs:.4g} and dE2000 {best.delta_e:.3g}"
            )
        pick = next(c for c in self.candidates if c.model == self.chosen)
        cheaper = [
            c.model
            for c in self.candidates
            if c.spirv_weighted < pick.spirv_weighted and not c.meets
        ]
        why = f"; cheaper but over budget: {', '.join(cheaper)}" if cheaper else ""
        return (
            f"cheapest within budget (SPIR-V cost {pick.spirv_weighted}, "
            f"{pick.spirv_instructions} instructions; max abs "
            f"{pick.max_abs:.4g} <= {self.material.max_abs:g}, dE2000 {pick.delta_e:.3g} <= "
            f"{self.material.delta_e:g}){why}"
        )


@dataclass(frozen=True)
class GateRow:
    """One emitted function on the GPU, judged against its material's budget."""

    material: str
    check: GPUCheck
    max_abs_budget: float
    delta_e_budget: float

    @property
    def results(self) -> dict[str, bool]:
        return {
            "finite": self.check.finite,
            "parity": self.check.parity_max_abs <= PARITY_TOLERANCE,
            "reproduces": self.check.reproduces,
            "max_abs": float(np.max(self.check.max_abs)) <= self.max_abs_budget,
            "delta_e": self.check.delta_e_max <= self.delta_e_budget,
        }

    @property
    def gpu_passed(self) -> bool:
        """Finite, equal to the float64 twin, and the fit's error reproduced."""
        results = self.results
        return results["finite"] and results["parity"] and results["reproduces"]

    @property
    def passed(self) -> bool:
        return all(self.results.values())

    def as_dict(self) -> dict[str, Any]:
        return {
            "material": self.material,
            "function": self.check.function,
            "budget": {"max_abs": self.max_abs_budget, "delta_e": self.delta_e_budget},
            "results": self.results,
            "passed": self.passed,
        }


@dataclass(frozen=True)
class RunResult:
    scene: Scene
    choices: tuple[Choice, ...]
    checks: tuple[GPUCheck, ...]  # one per material, of its emitted model
    device: str
    folder: Path

    @property
    def gate_rows(self) -> list[GateRow]:
        """The GPU checks against the budgets of their materials, in scene order."""
        return [
            GateRow(choice.material.name, check, choice.material.max_abs, choice.material.delta_e)
            for choice, check in zip(self.choices, self.checks, strict=True)
        ]

    @property
    def gpu_passed(self) -> bool:
        return all(row.gpu_passed for row in self.gate_rows)

    @property
    def passed(self) -> bool:
        """Every budget met by a chosen model, and every gate row passed on the GPU."""
        return all(c.chosen is not None for c in self.choices) and all(
            row.passed for row in self.gate_rows
        )

    @property
    def verdict(self) -> str:
        """One sentence: passed, or every material and GPU check that failed."""
        if self.passed:
            return "all budgets met, GPU checks passed"
        failures = [f"{c.material.name}: {c.reason}" for c in self.choices if c.chosen is None]
        failures += [f"{r.material}: GPU check failed" for r in self.gate_rows if not r.passed]
        return "FAILED: " + "; ".join(failures)


def _choose(
    material: Material, label: str, fits: list[ModelFit], costs: dict[str, glrun.SpirvCost]
) -> Choice:
    candidates = tuple(
        Candidate(
            model=f.model,
            max_abs=f.errors.worst,
            delta_e=f.errors.delta_e_max,
            spirv_instructions=costs[f.model].instructions,
            spirv_weighted=spirv_weighted(costs[f.model]),
            meets=f.errors.worst <= material.max_abs and f.errors.delta_e_max <= material.delta_e,
        )
        for f in fits
    )
    meeting = [c for c in candidates if c.meets]
    order = lambda c: (c.spirv_weighted, c.spirv_instructions, MODELS[c.model].cost.weighted)  # noqa: E731
    chosen = min(meeting, key=order).model if meeting else None
    emitted = chosen or min(candidates, key=lambda c: c.max_abs).model
    return Choice(material, label, chosen, emitted, candidates)


def _summary(result: RunResult, command: str) -> str:
    lines = [
        f"# shadefit run: {result.scene.name}",
        "",
        f"Scene `{result.scene.source}`, GLSL {result.scene.glsl}, checked on {result.device}.",
        f"Command: `{command}`",
        "",
        "| material | metal | budget max abs / dE2000 | chosen | max abs | dE2000 | why |",
        "|---|---|---|---|---|---|---|",
    ]
    for choice in result.choices:
        pick = choice.emitted_candidate
        chosen = choice.chosen or f"**none** ({choice.emitted} emitted)"
        lines.append(
            f"| {choice.material.name} | {choice.label} | {choice.material.max_abs:g} / "
            f"{choice.material.delta_e:g} | {chosen} "
            f"| {pick.max_abs:.4g} | {pick.delta_e:.3g} | {choice.reason} |"
        )
    lines += [
        "",
        f"Result: {result.verdict} (see results.json).",
        "",
        "Figures and every candidate: report.html.",
        "",
    ]
    return "\n".join(lines)


def _write_folder(folder: Path, files: dict[str, str | bytes]) -> None:
    """Write ``files`` into a fresh sibling folder, then swap it in for ``folder``."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for name, content in files.items():
            data = content if isinstance(content, bytes) else content.encode("utf-8")
            path = staging / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        for path in [staging, *(p for p in staging.rglob("*") if p.is_dir())]:
            os.chmod(path, 0o755)
        old = None
        if folder.exists():
            old = folder.with_name(f".{folder.name}.old")
            if old.exists():
                shutil.rmtree(old)
            folder.rename(old)
        staging.rename(folder)
        if old is not None:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def run_scene(
    scene: Scene,
    folder: Path,
    command: str,
    version: str,
    progress: Callable[[str], None] | None = None,
) -> RunResult:
    """Fit, choose, emit, check on the GPU and write the outputs of ``scene``."""
    say = progress or (lambda _: None)
    context = glrun.gl_context()
    say(f"fitting {len(scene.models)} models for {len(scene.materials)} materials")
    fitted = []
    for material in scene.materials:
        metal = load_metal(material.metal)
        fits = fit_models(metal, scene.models, scene.method, "rgb", scene.settings, scene.weighting)
        fitted.append(FittedMetal(metal, tuple(fits)))
    provenance = Provenance(command, scene.settings, scene.method, scene.weighting, 512, version)
    say("measuring SPIR-V costs")
    library = emit_glsl(fitted, provenance, "450")
    choices = []
    for material, item in zip(scene.materials, fitted, strict=True):
        costs = {
            f.model: glrun.spirv_cost(
                library, f"fresnel_{item.identifier}_{f.model}(x)", name=f.model
            )
            for f in item.fits
        }
        choices.append(_choose(material, item.metal.label, list(item.fits), costs))
    chosen = [
        FittedMetal(item.metal, tuple(f for f in item.fits if f.model == choice.emitted))
        for item, choice in zip(fitted, choices, strict=True)
    ]
    say("running the emitted shaders on the GPU")
    checks, glsl = run_gpu_checks(chosen, provenance, scene.glsl)
    result = RunResult(scene, tuple(choices), tuple(checks), context.info.describe(), folder)
    say("rendering swatches and plotting")
    report = _report(result, fitted, glsl, command, version)
    document: dict[str, Any] = {
        "schema": "shadefit.run/1",
        "shadefit_version": version,
        "command": command,
        "scene": scene.source,
        "name": scene.name,
        "device": result.device,
        "glsl": scene.glsl,
        "colour": scene.settings.describe(),
        "passed": result.passed,
        "materials": [
            {
                "material": c.material.name,
                "metal": c.label,
                "budget": {"max_abs": c.material.max_abs, "delta_e": c.material.delta_e},
                "chosen": c.chosen,
                "emitted": c.emitted,
                "reason": c.reason,
                "candidates": [vars(k) for k in c.candidates],
                "fits": {f.model: f.as_dict() for f in item.fits},
                "report": numbers,
            }
            for c, item, numbers in zip(choices, fitted, report.numbers, strict=True)
        ],
        "gpu_checks": [c.as_dict() for c in checks],
        "gate": [row.as_dict() for row in result.gate_rows],
        "figures": sorted(report.pngs),
    }
    say(f"writing {folder}")
    _write_folder(
        folder,
        {
            "fresnel.glsl": glsl,
            "results.json": json.dumps(document, indent=1, allow_nan=False) + "\n",
            "summary.md": _summary(result, command),
            "report.html": report.html,
            **report.pngs,
        },
    )
    return result


def _candidate(choice: Choice, model: str) -> float | None:
    """The worst-channel max abs of ``model`` for ``choice``'s material, if fitted."""
    return next((c.max_abs for c in choice.candidates if c.model == model), None)


@dataclass(frozen=True)
class _Report:
    html: str
    pngs: dict[str, bytes]  # path under the output folder → PNG
    numbers: list[dict[str, Any]]  # per material, for results.json


def _report(
    result: RunResult, fitted: list[FittedMetal], glsl: str, command: str, version: str
) -> _Report:
    """The figures, the page and the numbers behind them (issue 5, "The report")."""
    settings = result.scene.settings
    data, numbers, per_material = [], [], []
    for choice, item in zip(result.choices, fitted, strict=True):
        name = choice.material.name
        values = material_data(item, settings)
        emitted = next(f for f in item.fits if f.model == choice.emitted)
        swatch = render_swatch(
            glsl, f"fresnel_{item.identifier}_{choice.emitted}", item.metal, settings
        )
        title = f"{name} ({item.metal.label})"
        per_material.append(
            [
                Figure(
                    f"{name}_swatch.png",
                    swatches_png(title, swatch, choice.emitted, settings),
                    f"A sphere of {name} in a grey studio: the emitted {choice.emitted} shader "
                    "run on the GPU, the exact spectral reflectance at the same cos θ, and "
                    "the CIEDE2000 of the reflectance per pixel.",
                    f"sphere swatches of {name}",
                ),
                Figure(
                    f"{name}_curves.png",
                    curves_png(title, values, choice.emitted),
                    "Reflectance over the angle of incidence per channel: the spectral truth "
                    "(black) and every fitted model.",
                    f"reflectance curves of {name}",
                ),
                Figure(
                    f"{name}_errors.png",
                    errors_png(title, values, choice.emitted, choice.material.max_abs),
                    "Absolute error against the spectral truth per channel (log scale), with "
                    "the max abs budget and the three-wavelength shortcut.",
                    f"error curves of {name}",
                ),
                Figure(
                    f"{name}_nk.png",
                    optical_constants_png(title, values),
                    f"n and k of {item.metal.label} over the visible wavelengths.",
                    f"optical constants of {name}",
                ),
                Figure(
                    f"{name}_f0.png",
                    f0_spread_png(title, values, settings, emitted.errors.worst),
                    f"F0 of every dataset of {item.metal.key} that covers the colour grid; "
                    "the one in use is highlighted.",
                    f"F0 across datasets of {name}",
                ),
            ]
        )
        data.append(values)
        numbers.append(
            values.as_dict()
            | {
                "swatch": {
                    "pixels": SWATCH_PIXELS,
                    "delta_e_2000_max": swatch.delta_e_max,
                    "delta_e_2000_mean": swatch.delta_e_mean,
                }
            }
        )
    choices = result.choices
    scene_figures = [
        Figure(
            "pareto.png",
            pareto_png(f"scene {result.scene.name}", choices),
            "Static cost against the worst-channel max abs error of every model for every "
            "material; the line is each material's Pareto front, the star its choice.",
            "cost and error Pareto chart",
        ),
        Figure(
            "three_wavelength.png",
            shortcut_png(
                "The three-wavelength RGB shortcut (n, k at 650, 550, 450 nm) against the "
                "spectral truth",
                [c.material.name for c in choices],
                {
                    "three-wavelength shortcut (n, k sampled)": [
                        float(np.max(d.shortcut_max_abs)) for d in data
                    ],
                    "exact_rgb (same shader, n, k fitted)": [
                        _candidate(c, "exact_rgb") for c in choices
                    ],
                    "emitted model": [c.emitted_candidate.max_abs for c in choices],
                },
                [c.material.max_abs for c in choices],
            ),
            "Worst-channel max abs error of the shortcut, next to the same exact Fresnel "
            "shader with n, k fitted to the spectral reflectance (when the scene fits "
            "exact_rgb) and the emitted model.",
            "three-wavelength shortcut error",
        ),
    ]
    params = [
        next(f for f in item.fits if f.model == c.emitted).params
        for c, item in zip(choices, fitted, strict=True)
    ]
    page = report_html(result, data, params, scene_figures, per_material, command, version)
    pngs = {
        f"figures/{f.name}": f.png
        for f in [*scene_figures, *(f for group in per_material for f in group)]
    }
    return _Report(page, pngs, numbers)


def terminal_progress(quiet: bool) -> Callable[[str], None] | None:
    """Progress lines on stderr when it is a terminal and not ``quiet``."""
    if quiet or not sys.stderr.isatty():
        return None
    return lambda message: print(f"shadefit run: {message}", file=sys.stderr, flush=True)
