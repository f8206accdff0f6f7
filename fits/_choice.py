"""The generic choice (DESIGN.md "Architecture", 4): a candidate is a knob setting with
its measured metrics and cost; a budget bounds some metrics; the choice is the cheapest
candidate whose every bounded metric meets its bound, and the Pareto front shows what
each unit of cost buys. Every effect (Fresnel models, reflection methods, cluster
counts, VPL thresholds) chooses through this one module.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Budget", "Candidate", "Choice", "choose", "pareto_front"]


@dataclass(frozen=True)
class Budget:
    """Upper bounds on metrics: ``{"max_abs": 0.02, "delta_e": 1.0}``. Every bound is a
    finite positive number, and a metric is met when it is at most its bound."""

    bounds: Mapping[str, float]

    def __post_init__(self) -> None:
        if not self.bounds:
            raise ValueError("a budget bounds at least one metric")
        for metric, bound in self.bounds.items():
            if isinstance(bound, bool) or not isinstance(bound, int | float):
                raise TypeError(f"budget `{metric}`: expected a number, got {bound!r}")
            if not (math.isfinite(bound) and bound > 0):
                raise ValueError(
                    f"budget `{metric}`: expected a finite positive number, got {bound!r}"
                )
        object.__setattr__(self, "bounds", {k: float(v) for k, v in self.bounds.items()})

    def __getitem__(self, metric: str) -> float:
        return self.bounds[metric]

    def breaches(self, metrics: Mapping[str, float]) -> list[str]:
        """The bounded metrics that ``metrics`` exceed (or lack, or give as NaN)."""
        return [
            metric
            for metric, bound in self.bounds.items()
            if not (metric in metrics and metrics[metric] <= bound)
        ]

    def met_by(self, metrics: Mapping[str, float]) -> bool:
        return not self.breaches(metrics)

    def describe(self) -> str:
        """``max_abs 0.02, delta_e 1``."""
        return ", ".join(f"{metric} {bound:g}" for metric, bound in self.bounds.items())

    def as_dict(self) -> dict[str, float]:
        return dict(self.bounds)


@dataclass(frozen=True)
class Candidate:
    """One knob setting of an effect, measured: ``metrics`` (errors: lower is better),
    ``cost`` (the measured static cost it is ranked by) and ``tiebreak`` (further costs,
    compared in order when costs tie; then the candidates' order decides)."""

    knob: str
    metrics: Mapping[str, float]
    cost: float
    tiebreak: tuple[float, ...] = ()
    details: Mapping[str, Any] = field(default_factory=dict)  # for the report only


@dataclass(frozen=True)
class Choice:
    """The outcome of :func:`choose` for one budget."""

    budget: Budget
    candidates: tuple[Candidate, ...]
    chosen: Candidate | None  # the cheapest that meets the budget, if any
    best: Candidate  # the most accurate on the budget's first metric (the fallback)

    @property
    def emitted(self) -> Candidate:
        """What goes into the shader: the choice, or the most accurate when none meets."""
        return self.chosen or self.best

    def meets(self, candidate: Candidate) -> bool:
        return self.budget.met_by(candidate.metrics)

    @property
    def cheaper_over_budget(self) -> list[Candidate]:
        """Candidates cheaper than the choice that breach the budget (why it was not them)."""
        if self.chosen is None:
            return []
        return [c for c in self.candidates if c.cost < self.chosen.cost and not self.meets(c)]


def _order(candidate: Candidate) -> tuple[float, ...]:
    return (candidate.cost, *candidate.tiebreak)


def choose(candidates: Sequence[Candidate], budget: Budget) -> Choice:
    """The cheapest of ``candidates`` that meets ``budget`` (by cost, then tiebreak, then
    the order given), and the most accurate one on the budget's first metric."""
    if not candidates:
        raise ValueError("nothing to choose from: no candidates")
    knobs = [c.knob for c in candidates]
    if len(set(knobs)) != len(knobs):
        raise ValueError(f"candidates repeat a knob: {knobs}")
    primary = next(iter(budget.bounds))
    meeting = [c for c in candidates if budget.met_by(c.metrics)]
    chosen = min(meeting, key=_order) if meeting else None
    best = min(candidates, key=lambda c: c.metrics.get(primary, math.inf))
    return Choice(budget, tuple(candidates), chosen, best)


def pareto_front(candidates: Sequence[Candidate], metric: str) -> list[Candidate]:
    """The candidates no other beats in both cost and ``metric`` (each strictly better
    in one), cheapest first: the staircase of what more cost buys."""
    ordered = sorted(candidates, key=lambda c: (*_order(c), c.metrics[metric]))
    front: list[Candidate] = []
    best = math.inf
    for candidate in ordered:
        if candidate.metrics[metric] < best:
            front.append(candidate)
            best = candidate.metrics[metric]
    return front
