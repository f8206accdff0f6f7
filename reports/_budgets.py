"""Gate files (``data/budgets.toml`` is the project's own): the GLSL target and the
effects to gate, then each effect's table (what to emit, and the budget of each emitted
function), read by that effect through the one schema layer (:mod:`._schema`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from shadefit.data.options import GLSL_VERSIONS

from ._effect import EffectSetup
from ._scene import EFFECTS, effect_names
from ._schema import read_toml

__all__ = ["DEFAULT_BUDGETS", "GateSpec", "load_budgets"]

DEFAULT_BUDGETS = "budgets.toml"


@dataclass(frozen=True)
class GateSpec:
    """What a gate runs and the budgets it holds them to."""

    source: str
    glsl: str
    effects: tuple[str, ...]
    setups: tuple[EffectSetup, ...]


def load_budgets(path: str | Path | None = None) -> GateSpec:
    """Read a gate file (default: the shipped ``data/budgets.toml``)."""
    root = read_toml(path, DEFAULT_BUDGETS)
    if root.table().has("defaults") or root.get("gate", {}).has("metals"):
        raise root.error(
            "this is the layout of shadefit's first gate files ([gate] metals and models, "
            "[defaults], [metals]); each effect now has its own table: [fresnel] with "
            "metals, models, method, weighting, [fresnel.budget] and [fresnel.overrides.X] "
            "(see data/budgets.toml)"
        )
    gate = root.get("gate", {}).table(("glsl", "effects"))
    effects = effect_names(gate.get("effects", ["fresnel"]))
    root.table(("gate", *effects))
    return GateSpec(
        source=root.source,
        glsl=gate.get("glsl", GLSL_VERSIONS[0]).text(GLSL_VERSIONS),
        effects=effects,
        setups=tuple(
            EFFECTS[e].read_gate(root.require(e, f"the {e} effect's table")) for e in effects
        ),
    )
