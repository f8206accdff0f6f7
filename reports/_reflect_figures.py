"""The reflection effect's charts (thesis II), drawn with matplotlib's Agg backend into
PNG bytes from plain numbers (picklable, so the run's figure workers can draw them)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ._figures import DPI, _png, _pyplot
from ._knob_figures import knob_pareto_png, knob_study_png

__all__ = ["iterations_png", "pareto_angle_png", "resolution_png", "study_png"]

#: Smallest angle drawn on the log scales (degrees); exact lookups are clipped to it.
ANGLE_FLOOR = 1e-5
METHOD_COLOURS = {
    "classical": "#7f7f7f",
    "box": "#8c564b",
    "fixed_point": "#1f77b4",
    "secant": "#2ca02c",
    "robust": "#d62728",
}


def _floor(values: Sequence[float]) -> list[float]:
    return [max(v, ANGLE_FLOOR) for v in values]


def iterations_png(title: str, rows: Sequence[Mapping[str, object]], budget: float) -> bytes:
    """p99 angle against fetches per pixel, one line per method (``rows``: knob, method,
    fetches, p99_angle)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=DPI)
    for method, colour in METHOD_COLOURS.items():
        mine = [r for r in rows if r["method"] == method]
        if not mine:
            continue
        x = [float(r["fetches"]) for r in mine]  # type: ignore[arg-type]
        y = _floor([float(r["p99_angle"]) for r in mine])  # type: ignore[arg-type]
        ax.plot(x, y, "o-", color=colour, label=method, markersize=4)
        for r, xi, yi in zip(mine, x, y, strict=True):
            ax.annotate(str(r["knob"]).partition(":")[2], (xi, yi), fontsize=6)
    ax.axhline(budget, color="black", linestyle="--", linewidth=0.8, label="budget")
    ax.set_yscale("log")
    ax.set_xlabel("cube-map reads per pixel")
    ax.set_ylabel("p99 lookup angle (°)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    return _png(fig)


def resolution_png(
    title: str, series: Mapping[str, Sequence[tuple[int, float]]], exact: Mapping[str, float]
) -> bytes:
    """p99 angle against cube-map resolution per knob (points), with the exact-distance
    value of the same knob (dashed): where the two meet, the search dominates."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=DPI)
    for knob, points in series.items():
        colour = METHOD_COLOURS.get(knob.partition(":")[0], "black")
        ax.plot(
            [p[0] for p in points], _floor([p[1] for p in points]), "o-", color=colour, label=knob
        )
        ax.axhline(max(exact[knob], ANGLE_FLOOR), color=colour, linestyle="--", linewidth=0.8)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("cube-map face resolution (texels)")
    ax.set_ylabel("p99 lookup angle (°)")
    ax.set_title(f"{title} (dashed: exact distances)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    return _png(fig)


def pareto_angle_png(
    title: str, points: Sequence[tuple[str, float, float]], chosen: str, budget: float
) -> bytes:
    """Every candidate as (fetches, p99 angle), the choice ringed."""
    return knob_pareto_png(
        title,
        points,
        chosen,
        budget,
        "cube-map reads per pixel (cost)",
        "p99 lookup angle (°)",
        METHOD_COLOURS,
        ANGLE_FLOOR,
    )


def study_png(
    title: str, xlabel: str, xs: Sequence[float], series: Mapping[str, Sequence[float]]
) -> bytes:
    """p99 angle against a study's parameter, one line per knob."""
    return knob_study_png(
        title, xlabel, "p99 lookup angle (°)", xs, series, METHOD_COLOURS, ANGLE_FLOOR
    )
