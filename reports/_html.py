"""report.html of ``shadefit run`` (issue 5): one self-contained page, every figure
embedded as a base64 PNG, every text from a user's file escaped.

Layout: the verdict and provenance; the choices; the scene figures (cost/error Pareto
chart with the chosen points, the three-wavelength shortcut against the spectral truth);
the gate table; then one section per material (swatches, curves, error curves, chosen
constants and why, every candidate, n and k with the citation, the F0 spread across the
datasets of the metal).
"""

from __future__ import annotations

import base64
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from html import escape
from typing import TYPE_CHECKING

import numpy as np

from fresnel import THREE_WAVELENGTHS_NM

from ._gpu_checks import PARITY_TOLERANCE, REPRODUCE_TOLERANCE
from ._report_data import MaterialData

if TYPE_CHECKING:
    from ._run import Choice, GateRow, RunResult

__all__ = ["Figure", "report_html"]

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1180px;
       color: #1d1d1f; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
h3 { margin-top: 1.4em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #d0d0d0; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f3f3f3; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #1b7a1b; font-weight: 600; } .fail { color: #b00020; font-weight: 600; }
.verdict { padding: 0.6em 1em; border-radius: 6px; font-weight: 600; }
.verdict.pass { background: #e3f4e3; } .verdict.fail { background: #fde4e7; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.88em; color: #555; }
code { font-size: 0.92em; } .small { font-size: 0.85em; color: #555; }
nav a { margin-right: 0.8em; }
"""


@dataclass(frozen=True)
class Figure:
    """A PNG figure: its file name under figures/, its bytes and its caption."""

    name: str
    png: bytes
    caption: str
    alt: str


def _mark(ok: bool, text: str = "") -> str:
    word = text or ("pass" if ok else "FAIL")
    return f'<span class="{"pass" if ok else "fail"}">{escape(word)}</span>'


def _figure(figure: Figure) -> str:
    data = base64.b64encode(figure.png).decode("ascii")
    return (
        f'<figure id="{escape(figure.name)}"><img src="data:image/png;base64,{data}" '
        f'alt="{escape(figure.alt)}" data-file="figures/{escape(figure.name)}">'
        f'<figcaption>{escape(figure.caption)} <span class="small">(figures/'
        f"{escape(figure.name)})</span></figcaption></figure>"
    )


def _table(head: Sequence[str], rows: Sequence[Sequence[str]], numeric: set[int]) -> str:
    """A table; cells are HTML already (escape text before)."""
    header = "".join(f"<th>{escape(h)}</th>" for h in head)
    body = "".join(
        "<tr>"
        + "".join(
            f'<td class="num">{cell}</td>' if i in numeric else f"<td>{cell}</td>"
            for i, cell in enumerate(row)
        )
        + "</tr>"
        for row in rows
    )
    return f"<table><thead><tr>{header}</tr></thead><tbody>{body}</tbody></table>"


def _triple(values: Sequence[float] | np.ndarray, digits: int = 4) -> str:
    return ", ".join(f"{float(v):.{digits}g}" for v in values)


def _gate_table(rows: Sequence[GateRow]) -> str:
    return _table(
        [
            "material",
            "function",
            "finite",
            "GPU vs float64 twin",
            "reported error reproduced",
            "max abs (GPU) / budget",
            "CIEDE2000 (GPU) / budget",
            "verdict",
        ],
        [
            [
                escape(r.material),
                f"<code>{escape(r.check.function)}</code>",
                _mark(r.check.finite, "yes" if r.check.finite else "NO"),
                _mark(
                    r.results["parity"],
                    f"{r.check.parity_max_abs:.2g} ≤ {PARITY_TOLERANCE:g}"
                    if r.results["parity"]
                    else f"{r.check.parity_max_abs:.2g}",
                ),
                _mark(
                    r.results["reproduces"],
                    f"to {REPRODUCE_TOLERANCE:g}" if r.results["reproduces"] else "no",
                ),
                _mark(
                    r.results["max_abs"],
                    f"{float(np.max(r.check.max_abs)):.4g} / {r.max_abs_budget:g}",
                ),
                _mark(r.results["delta_e"], f"{r.check.delta_e_max:.3g} / {r.delta_e_budget:g}"),
                _mark(r.passed),
            ]
            for r in rows
        ],
        set(),
    )


def _choices_table(choices: Sequence[Choice]) -> str:
    rows = []
    for c in choices:
        pick = c.emitted_candidate
        rows.append(
            [
                f'<a href="#material-{escape(c.material.name)}">{escape(c.material.name)}</a>',
                escape(c.label),
                f"{c.material.max_abs:g} / {c.material.delta_e:g}",
                escape(c.chosen) if c.chosen else _mark(False, f"none ({c.emitted} emitted)"),
                f"{pick.max_abs:.4g}",
                f"{pick.delta_e:.3g}",
                str(pick.spirv_weighted),
                escape(c.reason),
            ]
        )
    return _table(
        [
            "material",
            "metal",
            "budget max abs / ΔE2000",
            "chosen",
            "max abs",
            "ΔE2000",
            "SPIR-V cost",
            "why",
        ],
        rows,
        {4, 5, 6},
    )


def _candidates_table(choice: Choice) -> str:
    rows = [
        [
            escape(c.model) + (" <b>(emitted)</b>" if c.model == choice.emitted else ""),
            f"{c.max_abs:.4g}",
            f"{c.delta_e:.3g}",
            str(c.spirv_instructions),
            str(c.spirv_weighted),
            _mark(c.meets, "yes" if c.meets else "no"),
        ]
        for c in sorted(choice.candidates, key=lambda c: (c.spirv_weighted, c.max_abs))
    ]
    return _table(
        ["model", "max abs", "ΔE2000", "SPIR-V instructions", "SPIR-V cost", "within budget"],
        rows,
        {1, 2, 3, 4},
    )


def _constants_table(params: Mapping[str, np.ndarray]) -> str:
    rows = []
    for name, values in params.items():
        array = np.atleast_1d(np.asarray(values))
        text = ", ".join(
            str(int(v)) if np.issubdtype(array.dtype, np.integer) else f"{float(v):.9g}"
            for v in array
        )
        rows.append([f"<code>{escape(name)}</code>", text])
    return _table(["parameter", "red, green, blue"], rows, set())


def _datasets_table(data: MaterialData) -> str:
    rows = []
    for d in data.datasets:
        rows.append(
            [
                escape(d.dataset) + (" <b>(in use)</b>" if d.in_use else ""),
                _triple(d.f0) if d.f0 is not None else "—",
                f"{d.delta_e:.3g}" if d.delta_e is not None else "—",
                escape(d.unusable or f"{d.range_nm[0]:g}-{d.range_nm[1]:g} nm"),
            ]
        )
    return _table(
        ["dataset", "F0 (linear RGB)", "ΔE2000 to the one in use", "range / note"], rows, {2}
    )


def report_html(
    result: RunResult,
    data: Sequence[MaterialData],
    params: Sequence[Mapping[str, np.ndarray]],
    scene_figures: Sequence[Figure],
    material_figures: Sequence[Sequence[Figure]],
    command: str,
    version: str,
) -> str:
    """The whole page (see module)."""
    scene = result.scene
    rows = result.gate_rows
    colour = ", ".join(f"{k} {v}" for k, v in scene.settings.describe().items())
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>shadefit report: {escape(scene.name)}</title>",
        f"<style>{_STYLE}</style></head><body>",
        f"<h1>shadefit report: {escape(scene.name)}</h1>",
        f'<p class="verdict {"pass" if result.passed else "fail"}">{escape(result.verdict)}.</p>',
        '<p class="small">'
        f"Scene <code>{escape(scene.source)}</code>; GLSL {escape(scene.glsl)}; fit "
        f"{escape(scene.method)}, weighting {escape(scene.weighting)}; checked on "
        f"{escape(result.device)}; shadefit {escape(version)}.<br>Colour: {escape(colour)}."
        f"<br>Command: <code>{escape(command)}</code></p>",
        "<nav>"
        + "".join(
            f'<a href="#material-{escape(c.material.name)}">{escape(c.material.name)}</a>'
            for c in result.choices
        )
        + "</nav>",
        "<h2>Choices</h2>",
        "<p>For each material every model is fitted to the spectral reflectance; the cheapest "
        "by static SPIR-V cost (component operations after spirv-opt -O, divisions and "
        "transcendentals weighted 4) within the budget is emitted.</p>",
        _choices_table(result.choices),
        "<h2>Cost and error</h2>",
        *[_figure(f) for f in scene_figures],
        _table(
            ["material", "three-wavelength max abs (R, G, B)", "ΔE2000", "emitted model max abs"],
            [
                [
                    escape(c.material.name),
                    _triple(d.shortcut_max_abs),
                    f"{d.shortcut_delta_e_max:.3g}",
                    f"{c.emitted_candidate.max_abs:.4g}",
                ]
                for c, d in zip(result.choices, data, strict=True)
            ],
            {2, 3},
        ),
        "<h2>Gate: the emitted GLSL on the GPU</h2>",
        f"<p>Each emitted function ran over {rows[0].check.samples if rows else 0} float32 "
        "values of cos θ (the fit's evaluation grids, a uniform grid and the ends 0, 1 and "
        "the smallest and largest float32 between) against its float64 JAX twin and the "
        "spectral truth.</p>",
        _gate_table(rows),
    ]
    for choice, numbers, fit_params, figures in zip(
        result.choices, data, params, material_figures, strict=True
    ):
        name = escape(choice.material.name)
        spread = numbers.f0_spread
        spread_text = (
            f"F0 differs between the usable datasets by up to {_triple(spread, 3)} (R, G, B)."
            if spread is not None
            else "There is no other dataset of this metal to compare with."
        )
        parts += [
            f'<h2 id="material-{name}">{name}: {escape(choice.label)}</h2>',
            f"<p><b>Emitted:</b> <code>{escape(choice.emitted)}</code>. "
            f"<b>Why:</b> {escape(choice.reason)}.</p>",
            _constants_table(fit_params),
            "<h3>Every candidate</h3>",
            _candidates_table(choice),
            *[_figure(f) for f in figures if not f.name.endswith(("_nk.png", "_f0.png"))],
            "<h3>Optical constants</h3>",
            f"<p>{escape(numbers.citation or 'no citation recorded')}"
            f'<br><span class="small">{escape(numbers.source)}</span></p>',
            f"<p>The three-wavelength shortcut takes n, k at "
            f"{', '.join(f'{w:g}' for w in THREE_WAVELENGTHS_NM)} nm: n = "
            f"{_triple(numbers.shortcut_n)}, k = {_triple(numbers.shortcut_k)}.</p>",
            *[_figure(f) for f in figures if f.name.endswith("_nk.png")],
            "<h3>F0 across the datasets of the metal</h3>",
            f"<p>{escape(spread_text)}</p>",
            *[_figure(f) for f in figures if f.name.endswith("_f0.png")],
            _datasets_table(numbers),
        ]
    parts.append("</body></html>\n")
    return "\n".join(parts)
