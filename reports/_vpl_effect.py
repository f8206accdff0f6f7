"""Thesis IV in ``shadefit run`` (the ``vpl`` effect; its tables: :mod:`._vpl_scene`):
light paths shot once, every VPL count × τ × mode rendered through the GPU's marks and
Embree's shadow rays at the camera's G-buffer (each count's candidates in one
:func:`vpl.sweep`, which reads the shadow rays full visibility traced), measured against
the image with every shadow ray (the threshold's bias) and against a path-traced
reference (the total error), the cheapest setting within the budget emitted
(:func:`fits.vpl_part`), run again with the emitted functions on the GPU through
:func:`vpl.render` (its own marks and shadow rays: the image must be the sweep's), gated
and reported.

Cost is deterministic, so a choice repeats: the shadow rays traced plus the GPU's pair
evaluations (two a pair: the total pass and the mark pass) divided by
:data:`PAIRS_PER_RAY`, the ratio of their measured costs (``benchmarks/bench_vpl.py``).
Wall times (the chosen mode's renders, parallel and serial; each sweep's) are measured and
reported, never used to choose.
"""

from __future__ import annotations

import io
import math
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun, vpl
from shadefit.data.memo import memoised
from shadefit.fits import (
    Budget,
    Candidate,
    Choice,
    EmittedVpl,
    ShaderPart,
    TargetAgreement,
    check_vpl_targets,
    choose,
    vpl_part,
)

from ._effect import (
    STUDIES_LEFT_OUT,
    CheckRow,
    ChoiceRow,
    Figure,
    RunContext,
    Section,
    table_section,
)
from ._frame import FrameImages
from ._images import _encode_srgb, _heat, _png, side_by_side
from ._knob_figures import knob_pareto_png, knob_study_png
from ._shader_targets import target_paragraph, target_results
from ._vpl_scene import VplSetup, knob, parse_knob, parse_mode

__all__ = ["VplMeasured", "measure_vpl"]

#: GPU pair evaluations that cost one Embree shadow ray (with its NumPy set-up): 21.2
#: measured on the shipped box at 64² pixels, llvmpipe and 2 cores by
#: benchmarks/bench_vpl.py (21 ns a pair, 446 ns a ray in render's CPU batches at τ = 0;
#: medians of 3 with the GPU passes not cached, benchmarks/results_vpl.json; 29.3 in an
#: earlier run, 22 ns and 650 ns).
PAIRS_PER_RAY = 21.0
#: The emitted functions run again on the GPU must give the measured image to this
#: (relative to the image's largest value; the same float32 code, bound by constants).
MIRROR_LIMIT = 1e-6
#: The GPU's float32 unoccluded total against the float64 sum (relative per pixel).
TOTAL_LIMIT = 1e-4
#: Pixels whose totals the float64 sum checks.
TOTAL_PIXELS = 256
PANEL_HEIGHT = 192
MODE_COLOURS = {
    "unoccluded": "tab:blue",
    "ward": "tab:green",
    "drop": "tab:gray",
    "skip": "tab:orange",
    "ratio": "tab:purple",
    "full": "black",
}


def _settings(tau: float, epsilon: float, mode: str) -> vpl.Settings:
    parsed = parse_mode(mode)
    return vpl.Settings(tau, epsilon, parsed.mode, parsed.p, parsed.stride)


def _metrics(
    image: vpl.VplImage,
    full: vpl.VplImage,
    reference: vpl.Reference,
    valid: NDArray[np.bool_],
    count: int,
) -> dict[str, float]:
    """A candidate's errors (over the pixels that show a diffuse surface), rays and
    cost. Against the reference the squared error is corrected for the reference's own
    noise (its per-pixel variance of the mean subtracted: an unbiased estimate of the
    squared error against the converged image)."""
    ours, theirs = image.radiance[valid], reference.radiance[valid]
    mean = max(float(theirs.mean()), 1e-30)
    noise = float((reference.standard_error[valid] ** 2).mean())
    squared = max(float(((ours - theirs) ** 2).mean()) - noise, 0.0)
    added = float(np.sqrt(((ours - full.radiance[valid]) ** 2).mean()))
    pixels = int(valid.sum())
    rays = image.rays
    return {
        "relative_rmse": math.sqrt(squared) / mean,
        "relative_mse": squared / max(float((theirs**2).mean()), 1e-30),
        "added_rmse": added / max(float(full.radiance[valid].mean()), 1e-30),
        "rays_traced": rays / image.pairs if image.pairs else 0.0,
        "rays_saved": image.saved,
        "rays": float(rays),
        "pairs": float(image.pairs),
        "vpls": float(count),
        "cost": rays + 2.0 * pixels * count / PAIRS_PER_RAY,
    }


@dataclass
class VplMeasured:
    setup: VplSetup
    scene: vpl.VplScene
    gbuffer: vpl.GBuffer
    reference: vpl.Reference
    sets: dict[int, vpl.Vpls]
    full: dict[int, vpl.VplImage]
    images: dict[str, vpl.VplImage]
    measured: dict[str, dict[str, float]]
    choice: Choice
    timings: dict[str, dict[str, float]]
    computed: dict[str, Any]
    effect: str = "vpl"
    gpu: dict[str, Any] = field(default_factory=dict)
    figures: list[Figure] = field(default_factory=list)
    agreements: list[TargetAgreement] = field(default_factory=list)

    @property
    def emitted(self) -> str:
        return self.choice.emitted.knob

    def _parts(self) -> tuple[int, float, str]:
        n, tau, mode = parse_knob(self.emitted)
        return n, tau, mode or "every pair traced"

    @property
    def failures(self) -> list[str]:
        if self.choice.chosen is not None:
            return []
        best = self.choice.best
        return [
            f"vpl: no VPL count, τ and mode meets {_describe(self.choice.budget)} (best "
            f"{best.knob}: relative RMSE {best.metrics['relative_rmse']:.3g}, rays saved "
            f"{best.metrics['rays_saved']:.1%})"
        ]

    def shader(self, context: RunContext) -> ShaderPart:
        return vpl_part(self._item(), context.glsl)

    def _item(self) -> EmittedVpl:
        n, tau, mode = self._parts()
        m = self.measured[self.emitted]
        return EmittedVpl(
            len(self.sets[n]),
            self.sets[n].paths,
            tau,
            self.setup.epsilon,
            mode,
            f"relative RMSE {m['relative_rmse']:.3g} against a path-traced reference, "
            f"{m['rays_saved']:.1%} of the shadow rays saved",
        )

    def frame_images(self, glsl: str, context: RunContext) -> FrameImages:
        """The frame (:mod:`._frame`) of the camera's diffuse pixels: the path-traced
        reference, the chosen setting's image as the GPU made it (its checks' render),
        and the thesis's rule alone as the default: every VPL's contribution added
        unoccluded (no shadow ray), the GPU's sum of the emitted functions."""
        width, height = self.gbuffer.size
        n, _, _ = self._parts()
        vpls = self.sets[n]
        functions = vpl.GpuFunctions(
            glsl, "vpl_contribution(x, nx, a, y, ny, power)", "vpl_marked(c, total)", False
        )
        context.progress("frame: every VPL unoccluded on the GPU")
        default = vpl.total_pass(functions, self.gbuffer, vpl.vpl_texture(vpls), self.setup.epsilon)
        valid = self.gbuffer.valid
        chosen = self.gpu["radiance"] if self.gpu else self.images[self.emitted].radiance
        images = {
            name: np.where(valid[:, None], np.asarray(value, np.float64), 0.0).reshape(
                height, width, 3
            )
            for name, value in (
                ("reference", self.reference.radiance),
                ("emitted", chosen),
                ("default", default),
            )
        }
        mean = max(float(self.reference.radiance[valid].mean()), 1e-30)
        return FrameImages(
            images,
            {"effect:vpl": valid.reshape(height, width)},
            0.5 / mean,  # the reference's mean at a middle grey, as the effect's panels
            {
                "reference": "the radiance the scene's diffuse surfaces reflect at every "
                "camera pixel, path-traced (thesis IV's reference)",
                "emitted": f"the chosen setting {self.emitted} as the GPU rendered it with the "
                "emitted vpl_contribution and vpl_marked (shadow rays by Embree)",
                "default": f"the thesis's rule alone: all {len(vpls)} VPLs added unoccluded "
                "(no shadow ray), the emitted vpl_contribution summed on the GPU",
            },
        )

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        context.progress("vpl: the emitted functions on the GPU")
        n, tau, mode = self._parts()
        vpls = self.sets[n]
        functions = vpl.GpuFunctions(
            glsl, "vpl_contribution(x, nx, a, y, ny, power)", "vpl_marked(c, total)", False
        )
        settings = _settings(tau, self.setup.epsilon, mode if tau > 0 else self.setup.modes[0])
        image = vpl.render(
            self.scene,
            self.gbuffer,
            vpls,
            settings,
            seed=self.setup.seed,
            functions=functions,
            pairs=self.full[n].pairs,
        )
        measured = self.images[self.emitted]
        scale = max(float(np.abs(measured.radiance).max()), 1e-30)
        mirror = float(np.abs(image.radiance - measured.radiance).max()) / scale
        if image.rays != measured.rays:
            mirror = math.inf
        finite = float(np.count_nonzero(~np.isfinite(image.radiance)))
        rng = np.random.default_rng(self.setup.seed)
        valid = np.flatnonzero(self.gbuffer.valid)
        pixels = rng.choice(valid, size=min(TOTAL_PIXELS, len(valid)), replace=False)
        exact = vpl.unoccluded(self.gbuffer, vpls, self.setup.epsilon, pixels)
        gpu_total = vpl.total_pass(
            functions, self.gbuffer, vpl.vpl_texture(vpls), self.setup.epsilon
        )[pixels]
        total = float(
            (np.abs(gpu_total - exact).max(axis=1) / np.maximum(exact.max(axis=1), 1e-30)).max()
        )
        metrics = _metrics(image, self.full[n], self.reference, self.gbuffer.valid, len(vpls))
        self.gpu = {
            "function": "vpl_contribution, vpl_marked",
            "mirror_difference": mirror,
            "total_difference": total,
            "metrics": metrics,
            "radiance": image.radiance,
            "traced": image.traced,
        }
        row = {
            "effect": "vpl",
            "item": "camera",
            "candidate": self.emitted,
            "function": "vpl_contribution",
        }
        rows = [
            CheckRow(**row, check="finite", measured=finite, limit=0.0),
            CheckRow(**row, check="mirror", measured=mirror, limit=MIRROR_LIMIT),
            CheckRow(**row, check="total", measured=total, limit=TOTAL_LIMIT),
        ]
        for metric, limit in self.choice.budget.bounds.items():
            rows.append(CheckRow(**row, check=metric, measured=metrics[metric], limit=limit))
        if self.setup.targets:
            context.progress(f"vpl: the functions in {', '.join(self.setup.targets)}")
            self.agreements = check_vpl_targets(self._item(), self.setup.targets)
            rows += [
                CheckRow(
                    "vpl",
                    "camera",
                    self.emitted,
                    a.function,
                    f"target_{a.target}",
                    a.measured,
                    a.limit,
                    a.runner,
                )
                for a in self.agreements
            ]
        return rows

    def _npz(self) -> bytes:
        width, height = self.gbuffer.size
        arrays: dict[str, NDArray[Any]] = {
            "size": np.array([width, height]),
            "valid": self.gbuffer.valid,
            "reference": self.reference.radiance,
            "reference_standard_error": self.reference.standard_error,
        }
        for n, image in self.full.items():
            arrays[f"full_{n}"] = image.radiance
        for k, image in self.images.items():
            key = k.replace(":", "_").replace(".", "p")
            arrays[f"image_{key}"] = image.radiance
            arrays[f"traced_{key}"] = image.traced
        if self.gpu:
            arrays["image_gpu"] = self.gpu["radiance"]
            arrays["traced_gpu"] = self.gpu["traced"]  # the GPU's marks, traced per pixel
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
        return buffer.getvalue()

    def _images_png(self) -> bytes:
        width, height = self.gbuffer.size
        n, _, _ = self._parts()
        chosen = self.gpu["radiance"] if self.gpu else self.images[self.emitted].radiance
        traced = self.images[self.emitted].traced
        valid = self.gbuffer.valid
        mean = max(float(self.reference.radiance[valid].mean()), 1e-30)

        def picture(value: NDArray[np.float64]) -> NDArray[np.float64]:
            return value.reshape(height, width, 3)

        exposure = 0.5 / mean  # the mean at a middle grey
        error = np.linalg.norm(chosen - self.reference.radiance, axis=1) / mean
        count = max(len(self.sets[n]), 1)
        scale = max(1, -(-PANEL_HEIGHT // height))

        def up(a: NDArray[Any]) -> NDArray[Any]:
            return np.repeat(np.repeat(a, scale, axis=0), scale, axis=1)

        panels = [
            _encode_srgb(up(picture(v)) * exposure)
            for v in (self.reference.radiance, self.full[n].radiance, chosen)
        ]
        panels.append(_heat(up(error.reshape(height, width)), 0.5))
        panels.append(_heat(up((traced / count).reshape(height, width)), 1.0))
        return _png(side_by_side(panels))

    def _figures(self, context: RunContext) -> list[Figure]:
        n, _, mode = self._parts()
        taus = list(self.setup.taus)
        budget = self.choice.budget
        rmse_budget = budget.bounds.get("relative_rmse")
        modes = self.setup.modes
        added = {m: [self.measured[knob(n, t, m)]["added_rmse"] for t in taus] for m in modes}
        saved = {
            m: [max(self.measured[knob(n, t, m)]["rays_traced"], 1e-6) for t in taus] for m in modes
        }
        totals = {
            m: [self.measured[knob(c, t, m)]["relative_rmse"] for c in self.setup.counts]
            for m in modes
            for t in taus[-1:]
        }
        totals["full"] = [
            self.measured[knob(c, 0.0, modes[0])]["relative_rmse"] for c in self.setup.counts
        ]
        points = [(k, m["cost"], m["relative_rmse"]) for k, m in self.measured.items()]
        timed = [t for t in taus if f"{t:g}" in self.timings]
        times = {
            "serial": [self.timings[f"{t:g}"]["serial_s"] for t in timed],
            "parallel": [self.timings[f"{t:g}"]["parallel_s"] for t in timed],
        }
        xs = [max(t, 1e-5) for t in taus]
        pending = [
            (
                "vpl_images.png",
                None,
                f"The Cornell view at {self.gbuffer.size[0]}×{self.gbuffer.size[1]}: the "
                f"path-traced reference ({self.reference.samples} samples a pixel), full "
                f"visibility with {len(self.sets[n])} VPLs, the chosen {self.emitted} as the "
                "GPU ran it, its error against the reference (white: half the mean radiance "
                "or more), and where shadow rays were traced (white: a ray for every VPL).",
                "VPL images: reference, full visibility, chosen, error, traced rays",
            ),
            (
                "vpl_tau.png",
                context.plot(
                    knob_study_png,
                    f"{len(self.sets[n])} VPLs: the threshold's bias against τ",
                    "τ (share of the pixel's unoccluded total; 0 drawn at 1e-5)",
                    "RMSE against full visibility / its mean",
                    xs,
                    added,
                    MODE_COLOURS,
                    1e-5,
                    None,
                ),
                "Added error (RMSE against the image with every shadow ray, relative to its "
                "mean) of each way of treating the unmarked pairs, against τ.",
                "Added error against tau",
            ),
            (
                "vpl_rays.png",
                context.plot(
                    knob_study_png,
                    f"{len(self.sets[n])} VPLs: shadow rays traced against τ",
                    "τ (0 drawn at 1e-5)",
                    "rays traced / full visibility's",
                    xs,
                    saved,
                    MODE_COLOURS,
                    1e-6,
                    1.0 - budget.bounds["rays_traced"] if "rays_traced" in budget.bounds else None,
                ),
                "Share of full visibility's shadow rays traced, against τ (skip traces part "
                "of the unmarked pairs too); dashed: the budget's floor on rays saved.",
                "Shadow rays traced against tau",
            ),
            (
                "vpl_counts.png",
                context.plot(
                    knob_study_png,
                    "total error against the VPL count",
                    "VPLs",
                    "relative RMSE against the path-traced reference",
                    [len(self.sets[c]) for c in self.setup.counts],
                    totals,
                    MODE_COLOURS,
                    1e-4,
                    rmse_budget,
                    True,
                ),
                f"Relative RMSE against the reference (its noise subtracted) with every shadow "
                f"ray (full) and at τ = {taus[-1]:g} per mode, against the VPL count; dashed: "
                "the budget.",
                "Total error against VPL count",
            ),
            (
                "vpl_pareto.png",
                context.plot(
                    knob_pareto_png,
                    "VPL candidates",
                    points,
                    self.emitted,
                    rmse_budget or 1.0,
                    f"cost (shadow rays + GPU pair evaluations / {PAIRS_PER_RAY:g})",
                    "relative RMSE against the reference",
                    {},
                    1e-4,
                    True,
                ),
                "Every candidate's cost (the shadow rays it traces plus its GPU pair "
                f"evaluations over {PAIRS_PER_RAY:g}, the measured ratio of their costs) and "
                "total error; the choice, the cheapest within the budget, ringed. Wall times "
                "of the chosen mode's renders: the serial-against-parallel figure.",
                "Cost against error for every VPL candidate",
            ),
        ]
        if timed:
            pending.append(
                (
                    "vpl_parallel.png",
                    context.plot(
                        knob_study_png,
                        f"{len(self.sets[n])} VPLs ({mode}): serial against parallel",
                        "τ",
                        "wall time (s)",
                        timed,
                        times,
                        {"serial": "tab:red", "parallel": "tab:blue"},
                        1e-3,
                        None,
                    ),
                    "Wall time of the serial path (every GPU batch, then every CPU batch) and "
                    "the parallel one (each batch's shadow rays traced while the GPU marks the "
                    "next), at each τ > 0.",
                    "Serial against parallel wall time",
                )
            )
        out = []
        for name, wait, caption, alt in pending:
            png = self._images_png() if wait is None else wait()
            out.append(Figure(name, png, caption, alt))
        return out

    def summary_rows(self) -> list[str]:
        m = self.measured[self.emitted]
        gpu = self.gpu.get("metrics", {}).get("relative_rmse", float("nan"))
        return [
            "",
            "| VPLs | budget | chosen | relative RMSE | added RMSE | rays saved | GPU RMSE |",
            "|---|---|---|---|---|---|---|",
            f"| {len(self.sets[self._parts()[0]])} | {_describe(self.choice.budget)} "
            f"| {self.emitted}{'' if self.choice.chosen else ' (none meets)'} "
            f"| {m['relative_rmse']:.3g} | {m['added_rmse']:.3g} | {m['rays_saved']:.1%} "
            f"| {gpu:.3g} |",
        ]

    def choice_rows(self) -> list[ChoiceRow]:
        m = self.measured[self.emitted]
        gpu = self.gpu.get("metrics", {}).get("relative_rmse", float("nan"))
        return [
            ChoiceRow(
                self.effect,
                "camera",
                _describe(self.choice.budget),
                self.emitted,
                self.choice.chosen is not None,
                f"{m['rays_saved']:.1%} of the shadow rays saved",
                f"relative RMSE {gpu:.3g} (GPU), added RMSE {m['added_rmse']:.3g}",
            )
        ]

    def results(self) -> dict[str, Any]:
        valid = self.gbuffer.valid
        return {
            "budget": _budget_dict(self.choice.budget),
            "chosen": self.choice.chosen.knob if self.choice.chosen else None,
            "emitted": self.emitted,
            "epsilon": self.setup.epsilon,
            "resolution": list(self.setup.resolution),
            "pixels": int(valid.sum()),
            "seed": self.setup.seed,
            "drop": self.setup.drop,
            "pairs_per_ray": PAIRS_PER_RAY,
            "vpls": {str(c): len(self.sets[c]) for c in self.setup.counts},
            "paths": {str(c): self.sets[c].paths for c in self.setup.counts},
            "reference": {
                "samples": self.reference.samples,
                "mean": float(self.reference.radiance[valid].mean()),
                "noise_rmse": float(np.sqrt((self.reference.standard_error[valid] ** 2).mean())),
            },
            "candidates": self.measured,
            "timings": self.timings,
            "computed": self.computed,
            "gpu": {k: v for k, v in self.gpu.items() if k not in ("radiance", "traced")},
            "targets": target_results(self.agreements, self.setup.targets),
            "samples_file": "vpl.npz",
        }

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        self.figures = self._figures(context)
        head = ["candidate", "VPLs", "relative RMSE", "added RMSE", "rays saved", "cost", ""]
        table = []
        for k, m in self.measured.items():
            candidate = next(c for c in self.choice.candidates if c.knob == k)
            mark = (
                "chosen" if k == self.emitted else ("meets" if self.choice.meets(candidate) else "")
            )
            table.append(
                [
                    k,
                    int(m["vpls"]),
                    f"{m['relative_rmse']:.3g}",
                    f"{m['added_rmse']:.3g}",
                    f"{m['rays_saved']:.1%}",
                    f"{m['cost']:.3g}",
                    mark,
                ]
            )
        if self.gpu:
            g = self.gpu["metrics"]
            table.append(
                [
                    f"{self.emitted} on the GPU (emitted)",
                    int(g["vpls"]),
                    f"{g['relative_rmse']:.3g}",
                    f"{g['added_rmse']:.3g}",
                    f"{g['rays_saved']:.1%}",
                    f"mirror {self.gpu['mirror_difference']:.1e}",
                    f"total {self.gpu['total_difference']:.1e}",
                ]
            )
        m = self.measured[self.emitted]
        results = self.results()
        reference = results["reference"]
        timing = self.timings.get(f"{parse_knob(self.emitted)[1]:g}", {})
        paragraphs = [
            "Light paths from the scene's lights leave VPLs; the GPU sums every VPL's "
            "unoccluded contribution per pixel of the camera's G-buffer, then marks the "
            "(pixel, VPL) pairs above τ of that total; Embree traces shadow rays for the "
            "marked pairs on a worker thread while the GPU marks the next batch of "
            f"{vpl.BATCH}. Unmarked pairs are added unoccluded (the thesis), scaled by the "
            "visible share of the pixel's traced pairs (ward: Ward 1991), traced with "
            "probability 1 − p and divided by it (skip:p: unbiased, as pbrt-v2's instant "
            "global illumination), or one in K traced and the rest scaled by their visible "
            "share, for the VPLs on lights and those of bounces apart (ratio:K). τ = 0 "
            "traces every pair: full visibility.",
            "Errors over the pixels that show a diffuse surface: relative RMSE against the "
            f"path-traced reference ({self.reference.samples} samples a pixel; its own noise, "
            f"{reference['noise_rmse'] / max(reference['mean'], 1e-30):.1%}"
            " of the mean, subtracted in quadrature), and the added RMSE against full "
            f"visibility with the same VPLs (the threshold's bias). Clamp ε = "
            f"{self.setup.epsilon:g} m². Cost: shadow rays + GPU pair evaluations / "
            f"{PAIRS_PER_RAY:g}.",
            f"Chosen {self.emitted}: relative RMSE {m['relative_rmse']:.3g}, added "
            f"{m['added_rmse']:.3g}, {m['rays_saved']:.1%} of the shadow rays saved"
            + (
                f"; wall time serial {timing['serial_s']:.2f} s, parallel "
                f"{timing['parallel_s']:.2f} s"
                if timing
                else ""
            )
            + ".",
        ]
        if not context.studies:
            paragraphs.append(f"Left out (--no-studies): {STUDIES_LEFT_OUT['vpl']}.")
        if self.setup.targets:
            paragraphs.append(
                target_paragraph(results["targets"], "contribution and marking functions")
            )
        return table_section(
            "Virtual point lights with contribution-driven visibility (thesis IV)",
            paragraphs,
            head,
            table,
            self.figures,
            results,
            [("vpl.npz", self._npz())],
        )


def _describe(budget: Budget) -> str:
    parts = []
    for metric, bound in budget.bounds.items():
        if metric == "rays_traced":
            parts.append(f"rays saved ≥ {1 - bound:.0%}")
        else:
            parts.append(f"{metric} ≤ {bound:g}")
    return ", ".join(parts)


def _budget_dict(budget: Budget) -> dict[str, float]:
    return {
        ("rays_saved" if k == "rays_traced" else k): (1 - v if k == "rays_traced" else v)
        for k, v in budget.bounds.items()
    }


#: The subpackages whose code computes this effect's references and renders (memo keys).
_CODE = ("reports", "vpl", "geometry", "glrun")


def measure_vpl(setup: VplSetup, context: RunContext) -> VplMeasured:
    """Shoot the light paths, render every candidate and the references, choose."""
    progress = context.progress
    camera = setup.scene.camera
    assert camera is not None
    scene = vpl.VplScene.from_compiled(setup.scene.compile(), setup.scene.lights)
    gbuffer = vpl.camera_gbuffer(scene, camera, setup.resolution)
    progress(f"vpl: {max(setup.counts)} light paths, the path-traced reference")
    shot = vpl.shoot(scene, min(vpl.MAX_PATHS, max(setup.counts)), setup.seed)
    shot = shot.dropped(setup.drop)
    sets = {n: shot.first(n) for n in setup.counts}
    # The reference, full visibility and every candidate's image are deterministic (the
    # seeds, the batch order, the device's passes): kept by shadefit.data.memo under the
    # scene's geometry and lights, the sweep and the device. A candidate's wall, GPU and
    # CPU seconds are those of the run that rendered it; the serial/parallel timings
    # below are measured in every run (a study: --no-studies leaves them out).
    key = (
        glrun.gl_context().info,
        setup.scene,
        setup.counts,
        setup.taus,
        setup.modes,
        setup.epsilon,
        setup.resolution,
        setup.samples,
        setup.seed,
        setup.drop,
    )
    reference, full, images, measured, computed = memoised(
        "reports.vpl_candidates",
        key,
        lambda: _candidates(setup, scene, gbuffer, sets, progress),
        code=_CODE,
    )
    candidates = [
        Candidate(k, m, m["cost"], (float(parse_knob(k)[0]),)) for k, m in measured.items()
    ]
    choice = choose(candidates, setup.budget)
    emitted = choice.emitted.knob
    n, _, chosen_mode = parse_knob(emitted)
    timings: dict[str, dict[str, float]] = {}
    if context.studies:
        progress("vpl: the chosen setting's serial and parallel paths at every τ > 0")
    for tau in (t for t in setup.taus if t > 0 and context.studies):
        settings = _settings(tau, setup.epsilon, chosen_mode or setup.modes[0])
        runs = {
            name: vpl.render(
                scene,
                gbuffer,
                sets[n],
                settings,
                seed=setup.seed,
                parallel=flag,
                pairs=full[n].pairs,
            )
            for name, flag in (("serial", False), ("parallel", True))
        }
        timings[f"{tau:g}"] = {
            "serial_s": runs["serial"].wall_seconds,
            "parallel_s": runs["parallel"].wall_seconds,
            "gpu_s": runs["parallel"].gpu_seconds,
            "cpu_s": runs["parallel"].cpu_seconds,
        }
    return VplMeasured(
        setup, scene, gbuffer, reference, sets, full, images, measured, choice, timings, computed
    )


def _candidates(
    setup: VplSetup,
    scene: vpl.VplScene,
    gbuffer: vpl.GBuffer,
    sets: dict[int, vpl.Vpls],
    progress: Any,
) -> tuple[
    vpl.Reference,
    dict[int, vpl.VplImage],
    dict[str, vpl.VplImage],
    dict[str, dict[str, float]],
    dict[str, Any],
]:
    """The path-traced reference (on a worker thread: Embree and NumPy release the
    GIL), full visibility at each count, every candidate's image and metrics (each
    count's candidates in one :func:`vpl.sweep`, reading the shadow rays full visibility
    kept), and the seconds each step took."""
    valid = gbuffer.valid
    computed: dict[str, Any] = {}
    with ThreadPoolExecutor(1) as pool:  # the reference traces while the candidates do
        traced = pool.submit(_timed, vpl.path_traced, scene, gbuffer, setup.samples, setup.seed + 1)
        full, images = _sweeps(setup, scene, gbuffer, sets, progress, computed)
        reference, computed["reference_s"] = traced.result()
    measured = {}
    for k, image in images.items():
        n = int(parse_knob(k)[0])
        measured[k] = _metrics(image, full[n], reference, valid, len(sets[n]))
    return reference, full, images, measured, computed


def _timed(function: Any, *args: Any) -> tuple[Any, float]:
    """``function(*args)`` and the seconds it took."""
    started = time.perf_counter()
    return function(*args), time.perf_counter() - started


def _sweeps(
    setup: VplSetup,
    scene: vpl.VplScene,
    gbuffer: vpl.GBuffer,
    sets: dict[int, vpl.Vpls],
    progress: Any,
    computed: dict[str, Any],
) -> tuple[dict[int, vpl.VplImage], dict[str, vpl.VplImage]]:
    """Full visibility at each count and every candidate's image, each count's
    candidates in one :func:`vpl.sweep`; their seconds into ``computed``."""
    progress(f"vpl: full visibility at {len(setup.counts)} VPL counts")
    largest = sets[max(setup.counts)]
    visibility = vpl.Visibility.of(gbuffer, largest)
    started = time.perf_counter()
    prefixes = vpl.full_visibility(
        scene,
        gbuffer,
        largest,
        setup.epsilon,
        tuple(len(sets[n]) for n in setup.counts),
        visibility,
    )
    computed["full_visibility_s"] = time.perf_counter() - started
    kept = visibility.traced
    full = {}
    for n in setup.counts:
        image = prefixes[len(sets[n])]
        scale = largest.paths / sets[n].paths
        full[n] = vpl.VplImage(
            image.radiance * scale, image.traced, image.unmarked, image.pairs, 0, 0, 0
        )
    images: dict[str, vpl.VplImage] = {}
    sweeps: dict[str, dict[str, float]] = {}
    for n in setup.counts:
        progress(f"vpl: {len(sets[n])} VPLs, {len(setup.taus)} τ × {len(setup.modes)} modes")
        knobs = [
            (knob(n, tau, mode), _settings(tau, setup.epsilon, mode))
            for tau in setup.taus
            for mode in (setup.modes if tau > 0 else setup.modes[:1])
        ]
        swept = vpl.sweep(
            scene,
            gbuffer,
            sets[n],
            [settings for _, settings in knobs],
            seed=setup.seed,
            pairs=full[n].pairs,
            visibility=visibility,
        )
        for (k, _), image in zip(knobs, swept.images, strict=True):
            images[k] = image
        sweeps[str(n)] = {
            "candidates": len(knobs),
            "wall_s": swept.wall_seconds,
            "gpu_s": swept.gpu_seconds,
            "cpu_s": swept.cpu_seconds,
        }
    computed["sweeps"] = sweeps
    computed["sweep_rays_traced"] = visibility.traced - kept  # 0: every ray was kept
    return full, images
