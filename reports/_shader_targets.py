"""What every effect says of its functions in the scene's further shader targets (issue
"Shader targets beyond GLSL"): the gate rows ``target_<language>``, the results.json
entry per target and the report's sentence, from the agreements of
:mod:`fits._target_checks`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from shadefit.fits import TargetAgreement, checked

from ._effect import CheckRow

__all__ = ["target_paragraph", "target_results", "target_rows"]


def target_rows(effect: str, agreements: Sequence[TargetAgreement]) -> list[CheckRow]:
    """One gate row per function and target: its measure against its limit (the
    agreement's ``metal`` is the effect's item: a metal, a shape, the camera)."""
    return [
        CheckRow(
            effect,
            a.metal,
            a.model,
            a.function,
            f"target_{a.target}",
            a.measured,
            a.limit,
            a.runner,
        )
        for a in agreements
    ]


def _worst(values: Sequence[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return max(present) if present else None


def target_results(
    agreements: Sequence[TargetAgreement], targets: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """Per target: what was checked, how many functions, the worst differences from the
    GLSL (relative where the effect says so) and from the float64 reference, the worst
    lookup share, and whether every function met its limit."""
    out = {}
    for t in targets:
        mine = [a for a in agreements if a.target == t]
        out[t] = {
            "checked": checked(t),
            "ran_on": sorted({a.runner for a in mine if a.runner}),
            "functions": len(mine),
            "worst_glsl_difference": _worst([a.glsl_difference for a in mine]),
            "worst_reference_difference": _worst([a.reference_difference for a in mine]),
            "worst_share": _worst([a.share for a in mine]),
            "passed": all(a.measured <= a.limit for a in mine),
        }
    return out


def target_paragraph(results: dict[str, dict[str, Any]], what: str) -> str:
    """The report's sentence: per target, what was checked and the agreement reached."""
    parts = []
    for t, r in results.items():
        text = (
            f"{t}: {r['functions']} functions {r['checked']}; worst difference from the GLSL "
            f"{r['worst_glsl_difference']:.2g}"
            if r["worst_glsl_difference"] is not None
            else f"{t}: nothing checked"
        )
        if r.get("worst_share") is not None:
            text += f", lookups off the GLSL's direction or code in {r['worst_share']:.2%}"
        parts.append(text + (" (passed)" if r["passed"] else " (FAILED)"))
    return f"The same {what} in the scene's other shader targets: " + "; ".join(parts) + "."
