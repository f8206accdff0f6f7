"""Charts every knob-choosing effect draws (theses II–IV): candidates as cost against
error with the choice ringed, and an error against a study's parameter, one line per
knob. Plain numbers in, PNG bytes out (picklable for the run's figure workers)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ._figures import DPI, _png, _pyplot

__all__ = ["knob_pareto_png", "knob_study_png"]


def _colour(knob: str, colours: Mapping[str, str]) -> str:
    return colours.get(knob.partition(":")[0].split(" ")[0], "black")


def knob_pareto_png(
    title: str,
    points: Sequence[tuple[str, float, float]],
    chosen: str,
    budget: float,
    xlabel: str,
    ylabel: str,
    colours: Mapping[str, str],
    floor: float,
    log_x: bool = False,
) -> bytes:
    """Every candidate as (knob, cost, error) on a log error axis (errors below ``floor``
    drawn at it), the choice ringed, the budget dashed."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=DPI)
    for knob, cost, error in points:
        y = max(error, floor)
        ax.scatter([cost], [y], color=_colour(knob, colours), s=18)
        ax.annotate(knob, (cost, y), fontsize=6)
        if knob == chosen:
            ax.scatter([cost], [y], s=140, facecolors="none", edgecolors="black")
    ax.axhline(budget, color="black", linestyle="--", linewidth=0.8)
    ax.set_yscale("log")
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title}: chosen {chosen} (ringed); dashed: budget", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return _png(fig)


def knob_study_png(
    title: str,
    xlabel: str,
    ylabel: str,
    xs: Sequence[float],
    series: Mapping[str, Sequence[float]],
    colours: Mapping[str, str],
    floor: float,
    budget: float | None = None,
    log_x: bool = False,
) -> bytes:
    """An error against a study's parameter, one line per knob (dashed where the label
    says ``exact`` or ``reference``), the budget dashed in black when given."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=DPI)
    for knob, values in series.items():
        style = "--" if ("exact" in knob or "reference" in knob) else "-"
        ax.plot(
            xs,
            [max(v, floor) for v in values],
            "o" + style,
            color=_colour(knob, colours),
            label=knob,
            markersize=4,
        )
    if budget is not None:
        ax.axhline(budget, color="black", linestyle="--", linewidth=0.8, label="budget")
    ax.set_yscale("log")
    if log_x:
        ax.set_xscale("log", base=2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return _png(fig)
