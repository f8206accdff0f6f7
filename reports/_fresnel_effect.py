"""The Fresnel effect (thesis result I) behind the effect interface of :mod:`._effect`:
its measurement, GPU checks and report section (its tables: :mod:`._fresnel_scene`).

In a scene, each material is an item: every candidate model is fitted to its metal's
spectral reflectance, its static cost is measured from the SPIR-V it compiles to (after
``spirv-opt -O``, with that material's constants: component operations, divisions and
transcendentals weighted 4, as GPUs issue them at a quarter rate), and the cheapest
model that meets the material's budget (max abs RGB error and CIEDE2000) is chosen by
:func:`fits.choose` (ties: fewer instructions, then the scene's model order). In a gate
file every metal and model is emitted and checked against that pair's own budget.

GPU checks per emitted function: ``finite`` (no NaN or Inf), ``parity`` (GPU float32
against the float64 JAX twin), ``reproduces`` (the GPU's error against the spectral truth
equals the fit's reported one), and the budget's ``max_abs`` and ``delta_e``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shadefit import glrun
from shadefit.data.options import FIT_SAMPLES
from shadefit.fits import (
    TARGET_TOLERANCE,
    Candidate,
    Choice,
    FittedMetal,
    Provenance,
    ShaderPart,
    TargetAgreement,
    check_targets,
    choose,
    emit_glsl,
    fit_models,
    fresnel_part,
    target_language,
)
from shadefit.fresnel import glass_material, load_metal

from ._effect import CheckRow, ChoiceRow, Figure, RunContext, Section
from ._figures import (
    curves_png,
    errors_png,
    f0_spread_png,
    optical_constants_png,
    pareto_png,
    shortcut_png,
    swatches_png,
)
from ._fresnel_scene import FresnelSetup, Item
from ._gpu_checks import PARITY_TOLERANCE, REPRODUCE_TOLERANCE, GPUCheck, run_gpu_checks
from ._plotting import _serial
from ._report_data import MaterialData, material_data
from ._shader_targets import target_results
from ._swatches import SWATCH_PIXELS, render_swatch

__all__ = ["FresnelMeasured", "measure_fresnel"]


def measure_fresnel(setup: FresnelSetup, context: RunContext) -> FresnelMeasured:
    """Fit every model to every item and, in a scene, choose within its budget."""
    say = context.progress
    say(f"fitting {len(setup.models)} models for {len(setup.items)} materials")
    fitted = []
    for item in setup.items:
        metal = glass_material(item.metal) if item.glass else load_metal(item.metal)
        fits = fit_models(
            metal, setup.models, setup.method, "rgb", context.settings, setup.weighting
        )
        fitted.append(FittedMetal(metal, tuple(fits)))
    provenance = Provenance(
        context.command,
        context.settings,
        setup.method,
        setup.weighting,
        FIT_SAMPLES,
        context.version,
    )
    choices: tuple[Choice, ...] = ()
    if not setup.gate:
        say("measuring SPIR-V costs")
        choices = tuple(_choices(setup.items, fitted, provenance))
    return FresnelMeasured(setup, tuple(fitted), choices, provenance)


def _choices(
    items: Sequence[Item], fitted: Sequence[FittedMetal], provenance: Provenance
) -> list[Choice]:
    library = emit_glsl(fitted, provenance, "450")
    jobs = [(metal, fit) for metal in fitted for fit in metal.fits]
    # Each cost is three tool runs (compile, optimise, disassemble): threads keep every
    # core busy while they run.
    with ThreadPoolExecutor(max(1, len(os.sched_getaffinity(0)))) as pool:
        costs = list(
            pool.map(
                lambda job: glrun.spirv_cost(
                    library, f"fresnel_{job[0].identifier}_{job[1].model}(x)", name=job[1].model
                ),
                jobs,
            )
        )
    by_job = {(id(metal), fit.model): cost for (metal, fit), cost in zip(jobs, costs, strict=True)}
    choices = []
    for item, metal in zip(items, fitted, strict=True):
        candidates = []
        for fit in metal.fits:
            cost = by_job[(id(metal), fit.model)]
            candidates.append(
                Candidate(
                    knob=fit.model,
                    metrics={"max_abs": fit.errors.worst, "delta_e": fit.errors.delta_e_max},
                    cost=cost.weighted,
                    tiebreak=(cost.instructions,),
                    details={"spirv_instructions": cost.instructions},
                )
            )
        choices.append(choose(candidates, item.budget))
    return choices


def reason(choice: Choice) -> str:
    """Why the emitted model was emitted, in one sentence."""
    bounds = choice.budget
    if choice.chosen is None:
        best = choice.best
        return (
            f"no model meets max abs {bounds['max_abs']:g} and dE2000 {bounds['delta_e']:g}; "
            f"the best, {best.knob}, reaches max abs {best.metrics['max_abs']:.4g} and "
            f"dE2000 {best.metrics['delta_e']:.3g}"
        )
    pick = choice.chosen
    cheaper = [c.knob for c in choice.cheaper_over_budget]
    why = f"; cheaper but over budget: {', '.join(cheaper)}" if cheaper else ""
    return (
        f"cheapest within budget (SPIR-V cost {pick.cost:g}, "
        f"{pick.details['spirv_instructions']} instructions; max abs "
        f"{pick.metrics['max_abs']:.4g} <= {bounds['max_abs']:g}, dE2000 "
        f"{pick.metrics['delta_e']:.3g} <= {bounds['delta_e']:g}){why}"
    )


@dataclass(frozen=True)
class FresnelMeasured:
    """Every model fitted to every item, and (in a scene) the choices."""

    setup: FresnelSetup
    fitted: tuple[FittedMetal, ...]
    choices: tuple[Choice, ...]  # per item; empty for a gate file
    provenance: Provenance
    effect: str = "fresnel"
    checks: list[GPUCheck] = field(default_factory=list)  # filled by gpu_checks
    agreements: list[TargetAgreement] = field(default_factory=list)  # further targets

    @property
    def emitted(self) -> list[FittedMetal]:
        """What goes into the shader: the choice per material, or every model (gate)."""
        if self.setup.gate:
            return list(self.fitted)
        return [
            FittedMetal(item.metal, tuple(f for f in item.fits if f.model == c.emitted.knob))
            for item, c in zip(self.fitted, self.choices, strict=True)
        ]

    @property
    def failures(self) -> list[str]:
        return [
            f"{item.name}: {reason(c)}"
            for item, c in zip(self.setup.items, self.choices, strict=True)
            if c.chosen is None
        ]

    def shader(self, context: RunContext) -> ShaderPart:
        return fresnel_part(self.emitted, self.provenance, context.glsl)

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        context.progress("running the emitted shaders on the GPU")
        checks = run_gpu_checks(self.emitted, glsl, context.settings)
        by_label = {item.label: item for item in self.setup.items}
        rows = []
        for check in checks:
            item = by_label[check.metal]
            budget = item.budgets[check.model]
            reproduce = float(np.max(np.abs(check.max_abs - check.reported_max_abs)))
            for name, measured, limit in (
                ("finite", 0.0 if check.finite else np.inf, 0.0),
                ("parity", check.parity_max_abs, PARITY_TOLERANCE),
                ("reproduces", reproduce, REPRODUCE_TOLERANCE),
                ("max_abs", float(np.max(check.max_abs)), budget["max_abs"]),
                ("delta_e", check.delta_e_max, budget["delta_e"]),
            ):
                rows.append(
                    CheckRow(
                        self.effect,
                        item.name,
                        check.model,
                        check.function,
                        name,
                        float(measured),
                        limit,
                    )
                )
        self.checks[:] = checks  # the raw figures, for results.json and the page
        if self.setup.targets:
            context.progress(f"running every function in {', '.join(self.setup.targets)}")
            names = {item.label: item.name for item in self.setup.items}
            self.agreements[:] = check_targets(self.emitted, self.provenance, self.setup.targets)
            for a in self.agreements:
                rows.append(
                    CheckRow(
                        self.effect,
                        names.get(a.metal, a.metal),
                        a.model,
                        a.function,
                        f"target_{a.target}",
                        a.glsl_difference,
                        TARGET_TOLERANCE,
                        a.runner,
                    )
                )
        return rows

    # -- reporting -------------------------------------------------------------------
    def summary_rows(self) -> list[str]:
        lines = [
            "| material | metal or glass | budget max abs / dE2000 | chosen | max abs | dE2000 "
            "| why |",
            "|---|---|---|---|---|---|---|",
        ]
        for item, choice in zip(self.setup.items, self.choices, strict=True):
            pick = choice.emitted
            chosen = choice.chosen.knob if choice.chosen else f"**none** ({pick.knob} emitted)"
            lines.append(
                f"| {item.name} | {item.label} | {item.budget['max_abs']:g} / "
                f"{item.budget['delta_e']:g} | {chosen} "
                f"| {pick.metrics['max_abs']:.4g} | {pick.metrics['delta_e']:.3g} "
                f"| {reason(choice)} |"
            )
        return lines

    def choice_rows(self) -> list[ChoiceRow]:
        out = []
        for item, choice in zip(self.setup.items, self.choices, strict=True):
            pick = choice.emitted
            out.append(
                ChoiceRow(
                    self.effect,
                    f"{item.name} ({item.label})",
                    f"max abs {item.budget['max_abs']:g}, ΔE2000 {item.budget['delta_e']:g}",
                    pick.knob,
                    choice.chosen is not None,
                    f"SPIR-V cost {pick.cost:g}",
                    f"max abs {pick.metrics['max_abs']:.4g}, ΔE2000 {pick.metrics['delta_e']:.3g}",
                )
            )
        return out

    def results(self) -> dict[str, Any]:
        common: dict[str, Any] = {
            "method": self.setup.method,
            "weighting": self.setup.weighting,
            "models": list(self.setup.models),
        }
        items: dict[str, Any]
        if self.setup.gate:
            items = {
                "metals": [
                    {
                        "metal": item.name,
                        "label": item.label,
                        "budgets": {m: b.as_dict() for m, b in item.budgets.items()},
                        "fits": {f.model: f.as_dict() for f in fitted.fits},
                    }
                    for item, fitted in zip(self.setup.items, self.fitted, strict=True)
                ]
            }
        else:
            items = {
                "materials": [
                    {
                        "material": item.name,
                        "metal": item.label,
                        "budget": item.budget.as_dict(),
                        "chosen": c.chosen.knob if c.chosen else None,
                        "emitted": c.emitted.knob,
                        "reason": reason(c),
                        "candidates": [
                            {
                                "model": k.knob,
                                **k.metrics,
                                "spirv_instructions": k.details["spirv_instructions"],
                                "spirv_weighted": k.cost,
                                "meets": c.meets(k),
                            }
                            for k in c.candidates
                        ],
                        "fits": {f.model: f.as_dict() for f in fitted.fits},
                    }
                    for item, c, fitted in zip(
                        self.setup.items, self.choices, self.fitted, strict=True
                    )
                ]
            }
        targets = target_results(self.agreements, self.setup.targets)
        return (
            common | items | {"gpu_checks": [c.as_dict() for c in self.checks], "targets": targets}
        )

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        context.progress("rendering swatches and plotting")
        return _section(self, glsl, rows, context)


@dataclass(frozen=True)
class _Pending:
    """A figure being drawn (by :attr:`RunContext.plot`)."""

    name: str
    png: Callable[[], bytes]
    caption: str
    alt: str

    def figure(self) -> Figure:
        return Figure(self.name, self.png(), self.caption, self.alt)


def _section(
    measured: FresnelMeasured, glsl: str, rows: Sequence[CheckRow], context: RunContext
) -> Section:
    """The figures, the tables and the numbers of the Fresnel section of the report."""
    settings = context.settings
    plot = context.plot
    items = measured.setup.items
    materials: list[dict[str, Any]] = []
    numbers: list[dict[str, Any]] = []
    figures: list[_Pending] = []
    data: list[MaterialData] = []
    for item, choice, fitted in zip(items, measured.choices, measured.fitted, strict=True):
        values = material_data(fitted, settings)
        data.append(values)
        emitted = next(f for f in fitted.fits if f.model == choice.emitted.knob)
        title = f"{item.name} ({item.label})"
        name = item.name
        own = [
            _Pending(
                f"{name}_curves.png",
                plot(curves_png, title, values, emitted.model),
                "Reflectance over the angle of incidence per channel: the spectral truth "
                "(black) and every fitted model.",
                f"reflectance curves of {name}",
            ),
            _Pending(
                f"{name}_errors.png",
                plot(errors_png, title, values, emitted.model, item.budget["max_abs"]),
                "Absolute error against the spectral truth per channel (log scale), with "
                "the max abs budget and the three-wavelength shortcut.",
                f"error curves of {name}",
            ),
            _Pending(
                f"{name}_nk.png",
                plot(optical_constants_png, title, values),
                f"n and k of {item.label} over the visible wavelengths.",
                f"optical constants of {name}",
            ),
        ]
        if not fitted.metal.dielectric:  # a glass has one dataset
            own.append(
                _Pending(
                    f"{name}_f0.png",
                    plot(f0_spread_png, title, values, settings, emitted.errors.worst),
                    f"F0 of every dataset of {fitted.metal.key} that covers the colour "
                    "grid; the one in use is highlighted.",
                    f"F0 across datasets of {name}",
                )
            )
        figures += own
        materials.append(
            {
                "item": item,
                "choice": choice,
                "reason": reason(choice),
                "data": values,
                "params": emitted.params,
                "emitted": emitted,
                "figures": own,
                "candidates": sorted(
                    choice.candidates, key=lambda c: (c.cost, c.metrics["max_abs"])
                ),
            }
        )
    # The swatches render on the GPU here, and their figures and the scene's are drawn
    # here, while the workers draw the figures above.
    for material, fitted in zip(materials, measured.fitted, strict=True):
        item, emitted, name = material["item"], material["emitted"], material["item"].name
        title = f"{name} ({item.label})"
        swatch = render_swatch(
            glsl, f"fresnel_{fitted.identifier}_{emitted.model}", fitted.metal, settings
        )
        pending = _Pending(
            f"{name}_swatch.png",
            _serial(swatches_png, title, swatch, emitted.model, settings),
            f"A sphere of {name} in a grey studio: the emitted {emitted.model} shader "
            "run on the GPU, the exact spectral reflectance at the same cos θ, and "
            "the CIEDE2000 of the reflectance per pixel.",
            f"sphere swatches of {name}",
        )
        material["figures"].insert(0, pending)
        figures.append(pending)
        numbers.append(
            material["data"].as_dict()
            | {
                "swatch": {
                    "pixels": SWATCH_PIXELS,
                    "delta_e_2000_max": swatch.delta_e_max,
                    "delta_e_2000_mean": swatch.delta_e_mean,
                }
            }
        )
    choices = measured.choices
    scene_figures = [
        _Pending(
            "pareto.png",
            _serial(
                pareto_png,
                f"scene {context.name}",
                [(item.name, c) for item, c in zip(items, choices, strict=True)],
            ),
            "Static cost against the worst-channel max abs error of every model for every "
            "material; the line is each material's Pareto front, the star its choice.",
            "cost and error Pareto chart",
        ),
        _Pending(
            "three_wavelength.png",
            _serial(
                shortcut_png,
                "The three-wavelength RGB shortcut (n, k at 650, 550, 450 nm) against the "
                "spectral truth",
                [item.name for item in items],
                {
                    "three-wavelength shortcut (n, k sampled)": [
                        float(np.max(d.shortcut_max_abs)) for d in data
                    ],
                    "exact_rgb (same shader, n, k fitted)": [
                        _metric(c, "exact_rgb") for c in choices
                    ],
                    "emitted model": [c.emitted.metrics["max_abs"] for c in choices],
                },
                [item.budget["max_abs"] for item in items],
            ),
            "Worst-channel max abs error of the shortcut, next to the same exact Fresnel "
            "shader with n, k fitted to the spectral reflectance (when the scene fits "
            "exact_rgb) and the emitted model.",
            "three-wavelength shortcut error",
        ),
    ]
    resolved = {id(p): p.figure() for p in [*scene_figures, *figures]}
    for material in materials:
        material["figures"] = [resolved[id(p)] for p in material["figures"]]
    results = measured.results()
    for material, extra in zip(results["materials"], numbers, strict=True):
        material["report"] = extra
    return Section(
        template="fresnel.html.j2",
        values={
            "setup": measured.setup,
            "materials": materials,
            "scene_figures": [resolved[id(p)] for p in scene_figures],
            "checks": [r for r in rows if r.effect == measured.effect],
            "gpu_samples": measured.checks[0].samples if measured.checks else 0,
            "parity_tolerance": PARITY_TOLERANCE,
            "reproduce_tolerance": REPRODUCE_TOLERANCE,
            "targets": {
                t: {**v, "file": f"fresnel{target_language(t)[0].suffix}"}
                for t, v in results["targets"].items()
                if v["functions"]
            },
        },
        figures=tuple(resolved[id(p)] for p in [*scene_figures, *figures]),
        results=results,
    )


def _metric(choice: Choice, knob: str) -> float | None:
    """The worst-channel max abs of candidate ``knob``, if it was fitted."""
    return next((c.metrics["max_abs"] for c in choice.candidates if c.knob == knob), None)
