"""The generic choice: the cheapest candidate within budget, ties, the fallback and the
Pareto front, on hand-made candidates whose answers are known."""

from __future__ import annotations

import math

import pytest

from shadefit.fits import Budget, Candidate, choose, pareto_front

BUDGET = Budget({"max_abs": 0.02, "delta_e": 1.0})


def candidate(knob: str, error: float, delta_e: float, cost: float, *tiebreak: float) -> Candidate:
    return Candidate(knob, {"max_abs": error, "delta_e": delta_e}, cost, tiebreak)


def test_the_cheapest_that_meets_every_bound() -> None:
    choice = choose(
        [
            candidate("cheap", 0.05, 0.5, 10),  # max_abs over
            candidate("colourful", 0.01, 2.0, 12),  # delta_e over
            candidate("right", 0.015, 0.9, 20),
            candidate("better", 0.001, 0.1, 90),
        ],
        BUDGET,
    )
    assert choice.chosen is not None and choice.chosen.knob == "right"
    assert [c.knob for c in choice.cheaper_over_budget] == ["cheap", "colourful"]
    assert choice.emitted is choice.chosen and choice.best.knob == "better"


def test_ties_go_to_the_tiebreak_then_the_given_order() -> None:
    first = candidate("first", 0.01, 0.1, 20, 30)
    second = candidate("second", 0.001, 0.1, 20, 25)
    third = candidate("third", 0.001, 0.1, 20, 25)
    assert choose([first, second, third], BUDGET).emitted.knob == "second"
    assert choose([third, second], BUDGET).emitted.knob == "third"


def test_none_meets_the_budget_and_the_most_accurate_is_emitted() -> None:
    choice = choose([candidate("a", 0.5, 0.5, 1), candidate("b", 0.1, 9.0, 2)], BUDGET)
    assert choice.chosen is None and choice.emitted.knob == "b"
    assert choice.cheaper_over_budget == []


def test_a_nan_metric_never_meets_a_bound() -> None:
    assert BUDGET.breaches({"max_abs": math.nan, "delta_e": 0.0}) == ["max_abs"]
    assert BUDGET.breaches({"max_abs": 0.0}) == ["delta_e"]


@pytest.mark.parametrize("bound", [math.inf, math.nan, 0.0, -1.0])
def test_budgets_are_finite_and_positive(bound: float) -> None:
    with pytest.raises(ValueError, match="finite positive"):
        Budget({"max_abs": bound})


def test_choose_refuses_nothing_and_repeats() -> None:
    with pytest.raises(ValueError, match="no candidates"):
        choose([], BUDGET)
    with pytest.raises(ValueError, match="repeat a knob"):
        choose([candidate("a", 0, 0, 1), candidate("a", 0, 0, 2)], BUDGET)


def test_pareto_front_is_the_staircase() -> None:
    points = [
        candidate("a", 0.10, 0, 1),
        candidate("b", 0.20, 0, 2),  # dominated by a
        candidate("c", 0.05, 0, 3),
        candidate("d", 0.05, 0, 4),  # same error, dearer: dominated by c
        candidate("e", 0.01, 0, 9),
    ]
    assert [c.knob for c in pareto_front(points, "max_abs")] == ["a", "c", "e"]
