"""The cost of accuracy (issue 4): for every model, its error against the spectral truth
and what it costs: GPU time per evaluation (median of repeats, as a ratio to Schlick in
the same run), the static SPIR-V cost (glrun.spirv_cost) and JAX throughput on the CPU.
"""

from __future__ import annotations

import csv
import io
import json
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from shadefit import glrun
from shadefit.data.options import FIT_SAMPLES
from shadefit.fits import MODELS, FittedMetal, Provenance, emit_glsl, fit_models
from shadefit.fresnel import ColourSettings, load_metal

__all__ = ["DEFAULT_METALS", "Tradeoff", "TradeoffRow", "measure_tradeoff"]

DEFAULT_METALS = ("Au", "Ag", "Cu", "Al", "Fe", "Cr")
#: Evaluations per timed GPU pass: elements times calls per element.
GPU_ELEMENTS = 1 << 16
GPU_CALLS = 16
JAX_ELEMENTS = 1 << 20


@dataclass(frozen=True)
class TradeoffRow:
    model: str
    worst_max_abs: float
    worst_delta_e: float
    max_abs_by_metal: dict[str, float]
    gpu_ns: float
    gpu_ratio: float
    spirv: glrun.SpirvCost
    jax_evaluations_per_s: float
    spirv_weighted: int

    def as_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "worst_max_abs": self.worst_max_abs,
            "worst_delta_e_2000": self.worst_delta_e,
            "max_abs_by_metal": self.max_abs_by_metal,
            "gpu_ns_per_evaluation": self.gpu_ns,
            "gpu_ratio_to_schlick": self.gpu_ratio,
            "spirv": self.spirv.as_dict(),
            "jax_cpu_evaluations_per_s": self.jax_evaluations_per_s,
            "spirv_weighted": self.spirv_weighted,
        }


@dataclass(frozen=True)
class Tradeoff:
    device: str
    clock: str
    metals: tuple[str, ...]
    rows: tuple[TradeoffRow, ...]
    repeats: int
    baseline_ns: float  # Schlick's GPU time per evaluation, timed in the same rounds

    @property
    def pareto(self) -> list[str]:
        """Models no other model beats in both GPU time and worst error."""
        front = []
        for row in self.rows:
            dominated = any(
                other.gpu_ns <= row.gpu_ns
                and other.worst_max_abs <= row.worst_max_abs
                and (other.gpu_ns < row.gpu_ns or other.worst_max_abs < row.worst_max_abs)
                for other in self.rows
            )
            if not dominated:
                front.append(row.model)
        return front

    def as_json(self) -> str:
        return (
            json.dumps(
                {
                    "schema": "shadefit.tradeoff/1",
                    "device": self.device,
                    "gpu_clock": self.clock,
                    "metals": list(self.metals),
                    "repeats": self.repeats,
                    "schlick_gpu_ns_per_evaluation": self.baseline_ns,
                    "gpu_evaluations_per_pass": GPU_ELEMENTS * GPU_CALLS,
                    "pareto": self.pareto,
                    "rows": [row.as_dict() for row in self.rows],
                },
                indent=1,
            )
            + "\n"
        )

    def as_csv(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(
            [
                "model",
                "worst_max_abs",
                "worst_delta_e_2000",
                "gpu_ns_per_evaluation",
                "gpu_ratio_to_schlick",
                "spirv_instructions",
                "spirv_arithmetic",
                "spirv_division",
                "spirv_transcendental",
                "jax_cpu_Meval_per_s",
                "spirv_weighted",
                "pareto",
            ]
        )
        front = self.pareto
        for r in self.rows:
            writer.writerow(
                [
                    r.model,
                    f"{r.worst_max_abs:.6g}",
                    f"{r.worst_delta_e:.4g}",
                    f"{r.gpu_ns:.4g}",
                    f"{r.gpu_ratio:.3f}",
                    r.spirv.instructions,
                    r.spirv.arithmetic,
                    r.spirv.division,
                    r.spirv.transcendental,
                    f"{r.jax_evaluations_per_s / 1e6:.1f}",
                    r.spirv_weighted,
                    r.model in front,
                ]
            )
        return out.getvalue()

    def plot_png(self) -> bytes:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
        front = set(self.pareto)
        for index, row in enumerate(self.rows):
            on_front = row.model in front
            ax.scatter(
                row.gpu_ratio,
                row.worst_max_abs,
                s=46,
                zorder=3,
                color="tab:red" if on_front else "tab:gray",
            )
            ax.annotate(
                row.model,
                (row.gpu_ratio, row.worst_max_abs),
                textcoords="offset points",
                xytext=(6, 4 if index % 2 == 0 else -11),
                fontsize=8,
            )
        ordered = sorted((r for r in self.rows if r.model in front), key=lambda r: r.gpu_ratio)
        ax.step(
            [r.gpu_ratio for r in ordered],
            [r.worst_max_abs for r in ordered],
            where="post",
            color="tab:red",
            alpha=0.5,
            label="Pareto front",
        )
        ax.set_yscale("log")
        ax.set_xlabel(f"GPU time per evaluation / Schlick's ({self.clock})")
        ax.set_ylabel("worst max abs RGB error")
        ax.set_title(f"Fresnel models for {', '.join(self.metals)}\non {self.device}", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        buffer = io.BytesIO()
        fig.tight_layout()
        fig.savefig(buffer, format="png", metadata={"Software": "shadefit"})
        plt.close(fig)
        return buffer.getvalue()


def _jax_throughput(fit_params: dict[str, np.ndarray], model: str, repeats: int) -> float:
    spec = MODELS[model]
    c = jnp.asarray(np.random.default_rng(0).random(JAX_ELEMENTS, dtype=np.float32))[:, None]
    params = [
        jnp.asarray(fit_params[p])
        if p in spec.integer_parameters
        else jnp.asarray(fit_params[p], dtype=jnp.float32)
        for p in spec.parameters
    ]
    function = jax.jit(spec.function)
    function(c, *params).block_until_ready()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function(c, *params).block_until_ready()
        times.append(time.perf_counter() - start)
    return JAX_ELEMENTS / statistics.median(times)


def measure_tradeoff(
    metals: Sequence[str] = DEFAULT_METALS,
    models: Sequence[str] | None = None,
    settings: ColourSettings | None = None,
    repeats: int = 7,
    progress: Callable[[str], None] | None = None,
) -> Tradeoff:
    """Fit ``models`` to ``metals``, emit GLSL 450 and measure every model (see module);
    ``progress`` hears of each step."""
    say = progress or (lambda _: None)
    context = glrun.gl_context()
    settings = settings or ColourSettings()
    names = list(models or MODELS)
    # The ratio's baseline is always timed, in the same interleaved rounds.
    timed = names if "schlick" in names else [*names, "schlick"]
    fitted = []
    for spec in metals:
        say(f"fitting {len(timed)} models to {spec}")
        metal = load_metal(spec)
        fitted.append(FittedMetal(metal, tuple(fit_models(metal, timed, "lsq", "rgb", settings))))
    provenance = Provenance("shadefit tradeoff", settings, "lsq", "cos", FIT_SAMPLES, "")
    library = emit_glsl(fitted, provenance, "450")
    first = fitted[0]
    x = np.random.default_rng(0).random(GPU_ELEMENTS).astype(np.float32)
    timings: dict[str, list[float]] = {name: [] for name in timed}
    clock = ""
    for round_ in range(repeats):  # interleaved rounds, so drift hits every model alike
        say(f"timing on the GPU, round {round_ + 1} of {repeats}")
        for name in timed:
            t = glrun.time_evaluation(
                library,
                f"fresnel_{first.identifier}_{name}(x)",
                {"x": x},
                repeats=1,
                calls_per_element=GPU_CALLS,
                name=name,
            )
            timings[name].append(t.per_evaluation_s)
            clock = t.clock
    gpu_ns = {name: statistics.median(v) * 1e9 for name, v in timings.items()}
    base = gpu_ns["schlick"]
    rows = []
    for name in names:
        say(f"SPIR-V costs and JAX throughput of {name}")
        fits_of = [next(f for f in item.fits if f.model == name) for item in fitted]
        costs = [
            glrun.spirv_cost(library, f"fresnel_{item.identifier}_{name}(x)", name=name)
            for item in fitted
        ]
        spirv = max(costs, key=lambda c: (c.instructions, c.transcendental))
        rows.append(
            TradeoffRow(
                model=name,
                worst_max_abs=max(f.errors.worst for f in fits_of),
                worst_delta_e=max(f.errors.delta_e_max for f in fits_of),
                max_abs_by_metal={f.metal: f.errors.worst for f in fits_of},
                gpu_ns=gpu_ns[name],
                gpu_ratio=gpu_ns[name] / base,
                spirv=spirv,
                jax_evaluations_per_s=_jax_throughput(fits_of[0].params, name, repeats),
                spirv_weighted=spirv.weighted,
            )
        )
    return Tradeoff(context.info.describe(), clock, tuple(metals), tuple(rows), repeats, base)
