"""The report's figures (issue 5), drawn with matplotlib's Agg backend into PNG bytes.

Each function takes the numbers of :mod:`reports._report_data` (or the run's choices)
and returns one PNG. The files carry no time stamp (only ``Software: shadefit``), so the
same numbers and matplotlib give the same bytes.
"""

from __future__ import annotations

import io
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from shadefit.fits import MODELS, Choice, pareto_front
from shadefit.fresnel import ColourSettings, rgb_to_display

from ._report_data import MaterialData
from ._swatches import Swatch

__all__ = [
    "curves_png",
    "errors_png",
    "f0_spread_png",
    "optical_constants_png",
    "pareto_png",
    "shortcut_png",
    "swatches_png",
]

CHANNELS = ("red", "green", "blue")
CHANNEL_COLOURS = ("#c0392b", "#27ae60", "#2962c4")
#: One colour per model, the same in every figure (the model table's).
MODEL_COLOURS = {name: spec.colour for name, spec in MODELS.items()}
SHORTCUT_COLOUR = "#d62728"
DPI = 110
#: Smallest error drawn on the log-scale error plots (below it the curves are clipped).
ERROR_FLOOR = 1e-6


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _ticker() -> Any:
    import matplotlib.ticker

    return matplotlib.ticker


#: Colours of a plot's palette PNG (the report embeds every figure; issue 28: ≤ 3 MB).
PALETTE = 256


def _png(fig: Any, palette: bool = True) -> bytes:
    """The figure as PNG bytes (``Software: shadefit`` in its metadata). A plot is stored
    with a palette of :data:`PALETTE` colours (median cut, no dithering: a third of the
    bytes; lines, text and fills keep their colours); ``palette=False`` keeps every
    colour, for figures whose colours are what is compared (swatches, F0 patches)."""
    plt = _pyplot()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": "shadefit"})
    plt.close(fig)
    if not palette:
        return buffer.getvalue()
    from PIL import Image, PngImagePlugin

    buffer.seek(0)
    with Image.open(buffer) as image:
        reduced = image.convert("RGB").quantize(
            PALETTE, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
        )
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", "shadefit")
    out = io.BytesIO()
    reduced.save(out, format="PNG", optimize=True, pnginfo=info)
    return out.getvalue()


def _margins(
    fig: Any, left: float, right: float, bottom: float, top: float, space: float = 0.0
) -> None:
    """Fixed margins in inches (and ``space`` between axes, as a fraction of their size):
    the figures whose layout is known drawn without a layout engine, which took half of
    their drawing time (constrained layout measures every text twice)."""
    width, height = fig.get_size_inches()
    fig.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=space,
        hspace=space,
    )


def _model_colour(model: str) -> str:
    return MODEL_COLOURS.get(model, "#17becf")


def curves_png(title: str, data: MaterialData, emitted: str) -> bytes:
    """Reflectance over angle per channel: the spectral truth against every model."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.4), sharey=True)
    _margins(fig, left=0.65, right=0.12, bottom=0.5, top=0.55, space=0.05)
    for channel, ax in enumerate(axes):
        ax.plot(data.angles_deg, data.exact[:, channel], color="black", lw=2.2, label="exact")
        for model, values in data.models.items():
            ax.plot(
                data.angles_deg,
                values[:, channel],
                color=_model_colour(model),
                lw=1.8 if model == emitted else 0.9,
                ls="-" if model == emitted else "--",
                label=f"{model} (emitted)" if model == emitted else model,
            )
        ax.set_title(CHANNELS[channel], fontsize=9)
        ax.set_xlabel("angle of incidence θ (degrees)")
        ax.set_xlim(0, 90)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("reflectance (linear RGB)")
    axes[-1].legend(fontsize=7, loc="upper left")
    fig.suptitle(title, fontsize=10)
    return _png(fig)


def errors_png(title: str, data: MaterialData, emitted: str, budget: float) -> bytes:
    """|model − exact| over angle per channel (log scale), with the budget and the
    three-wavelength shortcut."""
    plt, ticker = _pyplot(), _ticker()
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.4), sharey=True)
    _margins(fig, left=0.75, right=0.12, bottom=0.5, top=0.55, space=0.05)
    for channel, ax in enumerate(axes):
        for model, values in data.models.items():
            error = np.maximum(np.abs(values[:, channel] - data.exact[:, channel]), ERROR_FLOOR)
            ax.plot(
                data.angles_deg,
                error,
                color=_model_colour(model),
                lw=1.8 if model == emitted else 0.9,
                label=f"{model} (emitted)" if model == emitted else model,
            )
        shortcut = np.abs(data.shortcut[:, channel] - data.exact[:, channel])
        ax.plot(
            data.angles_deg,
            np.maximum(shortcut, ERROR_FLOOR),
            color=SHORTCUT_COLOUR,
            lw=1.0,
            ls=":",
            label="3-wavelength shortcut",
        )
        ax.axhline(budget, color="black", lw=0.8, ls="--", label=f"budget {budget:g}")
        ax.set_yscale("log")
        ax.set_ylim(ERROR_FLOOR, None)
        ax.set_xlim(0, 90)
        ax.set_title(CHANNELS[channel], fontsize=9)
        ax.set_xlabel("angle of incidence θ (degrees)")
        ax.yaxis.set_minor_locator(ticker.NullLocator())
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("|model − exact|")
    axes[-1].legend(fontsize=7, loc="lower left")
    fig.suptitle(title, fontsize=10)
    return _png(fig)


def optical_constants_png(title: str, data: MaterialData) -> bytes:
    """n and k over the visible wavelengths, with the shortcut's three wavelengths."""
    from shadefit.fresnel import THREE_WAVELENGTHS_NM

    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.6), sharex=True)
    _margins(fig, left=0.6, right=0.15, bottom=0.5, top=0.75, space=0.08)
    for ax, values, name in ((axes[0], data.n, "n"), (axes[1], data.k, "k")):
        ax.plot(data.wavelengths_nm, values, color="black", lw=1.4)
        for wavelength, colour in zip(THREE_WAVELENGTHS_NM, CHANNEL_COLOURS, strict=True):
            ax.axvline(wavelength, color=colour, lw=0.8, ls=":")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("wavelength (nm); dotted: the shortcut's 650, 550, 450 nm")
    citation = "\n".join(textwrap.wrap(data.citation, 110)[:3])
    axes[0].set_title(f"{title}\n{citation}", fontsize=7)
    return _png(fig)


def f0_spread_png(
    title: str, data: MaterialData, settings: ColourSettings, model_error: float
) -> bytes:
    """F0 of every usable dataset of the metal, per channel, with its colour."""
    plt = _pyplot()
    usable = [d for d in data.datasets if d.f0 is not None]
    height = 1.2 + 0.28 * max(len(usable), 1)
    fig, ax = plt.subplots(figsize=(6.4, height), layout="constrained")
    for row, item in enumerate(usable):
        assert item.f0 is not None
        colour = rgb_to_display(np.asarray(item.f0), settings) / 255.0
        ax.add_patch(plt.Rectangle((-0.09, row - 0.38), 0.06, 0.76, color=tuple(colour), zorder=2))
        if item.in_use:
            ax.axhspan(row - 0.45, row + 0.45, color="#f1e6a6", zorder=0)
        for channel, value in enumerate(item.f0):
            ax.plot(value, row, "o", ms=5, color=CHANNEL_COLOURS[channel])
    ax.set_yticks(
        range(len(usable)),
        [d.dataset + (" (in use)" if d.in_use else "") for d in usable],
        fontsize=7,
    )
    ax.set_ylim(-0.6, len(usable) - 0.4)
    ax.set_xlim(-0.1, 1.1)
    ax.invert_yaxis()
    ax.set_xlabel(
        f"F0 per channel (linear RGB); the emitted model's worst error is {model_error:.3g}"
    )
    ax.grid(alpha=0.3, axis="x")
    ax.set_title(title, fontsize=9)
    return _png(fig, palette=False)


def swatches_png(title: str, swatch: Swatch, model: str, settings: ColourSettings) -> bytes:
    """The sphere with the emitted shader, with the exact reflectance, and their ΔE2000."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.3))
    _margins(fig, left=0.1, right=0.1, bottom=0.1, top=0.6, space=0.1)
    axes[0].imshow(rgb_to_display(swatch.model, settings), interpolation="nearest")
    axes[0].set_title(f"emitted shader: {model}", fontsize=9)
    axes[1].imshow(rgb_to_display(swatch.exact, settings), interpolation="nearest")
    axes[1].set_title("exact (spectral)", fontsize=9)
    image = axes[2].imshow(swatch.delta_e, cmap="magma", interpolation="nearest", vmin=0)
    axes[2].set_title(
        f"CIEDE2000 of F: max {swatch.delta_e_max:.3g}, mean {swatch.delta_e_mean:.3g}",
        fontsize=9,
    )
    fig.colorbar(image, ax=axes[2], shrink=0.85)
    for ax in axes:
        ax.set_axis_off()
    fig.suptitle(title, fontsize=10)
    return _png(fig, palette=False)


def pareto_png(title: str, choices: Sequence[tuple[str, Choice]]) -> bytes:
    """Cost against error for every item and candidate, with each item's Pareto front
    (:func:`fits.pareto_front`) and the candidate chosen for it."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.4, 4.8), layout="constrained")
    palette = plt.get_cmap("tab10")
    for index, (name, choice) in enumerate(choices):
        colour = palette(index % 10)
        points = sorted(choice.candidates, key=lambda c: (c.cost, c.metrics["max_abs"]))
        ax.scatter(
            [c.cost for c in points],
            [c.metrics["max_abs"] for c in points],
            s=22,
            color=colour,
            label=f"{name}: {choice.emitted.knob}" + ("" if choice.chosen else " (over budget)"),
            zorder=3,
        )
        front = pareto_front(choice.candidates, "max_abs")
        ax.step(
            [c.cost for c in front],
            [c.metrics["max_abs"] for c in front],
            where="post",
            color=colour,
            alpha=0.5,
            lw=1,
        )
        pick = choice.emitted
        ax.scatter(
            pick.cost,
            pick.metrics["max_abs"],
            s=170,
            facecolors="none",
            edgecolors=colour,
            linewidths=1.8,
            marker="*" if choice.chosen else "X",
            zorder=4,
        )
    for budget in sorted({c.budget["max_abs"] for _, c in choices}):
        ax.axhline(budget, color="black", lw=0.7, ls="--")
        ax.annotate(
            f"budget {budget:g}",
            (1.0, budget),
            xycoords=("axes fraction", "data"),
            xytext=(-4, 3),
            textcoords="offset points",
            ha="right",
            fontsize=7,
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("static cost: SPIR-V component operations (divisions, transcendentals × 4)")
    ax.set_ylabel("max abs RGB error (worst channel)")
    ax.set_title(f"{title}\n★ chosen (cheapest within budget); ✕ none met the budget", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    return _png(fig)


def shortcut_png(
    title: str,
    names: Sequence[str],
    bars: Mapping[str, Sequence[float | None]],
    budgets: Sequence[float],
) -> bytes:
    """Per material: the worst-channel error against the spectral truth of each series
    of ``bars`` (label → one value per material, None where it does not apply), and the
    budget."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.4, 3.8), layout="constrained")
    x = np.arange(len(names))
    width = 0.8 / max(len(bars), 1)
    colours = (SHORTCUT_COLOUR, MODEL_COLOURS["exact_rgb"], "#1f77b4", "#ff7f0e")
    for index, (label, values) in enumerate(bars.items()):
        present = [(i, v) for i, v in enumerate(values) if v is not None]
        if not present:
            continue
        ax.bar(
            [x[i] - 0.4 + width * (index + 0.5) for i, _ in present],
            [v for _, v in present],
            width,
            color=colours[index % len(colours)],
            label=label,
        )
    ax.scatter(x, budgets, marker="_", s=600, color="black", label="budget", zorder=3)
    ax.set_xticks(x, list(names), fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("max abs RGB error against the spectral truth")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=7)
    return _png(fig)
