"""The Fresnel effect's tables (thesis result I) in scene and gate files (schema:
docs/scenes.md): each material of a scene, or metal of a gate file, with its budget per
model. Reading them imports nothing heavy, so a bad file is refused before any work; the
measurement is :mod:`._fresnel_effect`'s."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from shadefit.data.options import FIT_METHODS, MODEL_NAMES, SHADER_TARGETS, WEIGHTINGS
from shadefit.fits import Budget
from shadefit.fresnel import UnknownNameError, glass_label, metal_label

from ._schema import Node

if TYPE_CHECKING:
    from shadefit.geometry import SceneGeometry

    from ._effect import RunContext
    from ._fresnel_effect import FresnelMeasured

__all__ = ["FRESNEL", "METRICS", "FresnelEffect", "FresnelSetup", "Item", "glass_name"]

#: The metrics a Fresnel budget bounds, the first the one "most accurate" means.
METRICS = ("max_abs", "delta_e")
_MATERIAL = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class Item:
    """A material of a scene (or a metal of a gate file) and its budget per model."""

    name: str
    metal: str  # "Au" or "Au@Johnson"; a glass: "BK7" or a YAML/CSV file's path
    label: str  # "Au@McPeak", "BK7@N-BK7"
    budgets: dict[str, Budget]  # model → budget
    glass: bool = False  # a dielectric ([materials.NAME] glass = ...): its reflection from air

    @property
    def budget(self) -> Budget:
        """The budget of a scene material (the same for every model)."""
        return next(iter(self.budgets.values()))


@dataclass(frozen=True)
class FresnelSetup:
    """The Fresnel effect as a scene or gate file configured it."""

    items: tuple[Item, ...]
    models: tuple[str, ...]
    method: str
    weighting: str
    gate: bool  # emit every model (a gate file), not the cheapest within budget
    effect: str = "fresnel"
    #: Shader targets beyond the GLSL whose every function is checked against it.
    targets: tuple[str, ...] = ()

    def measure(self, context: RunContext) -> FresnelMeasured:
        from ._fresnel_effect import measure_fresnel

        return measure_fresnel(self, context)


def _read_models(node: Node) -> tuple[str, ...]:
    if node.value is None:
        return MODEL_NAMES
    return node.names(MODEL_NAMES, "model")


def glass_name(node: Node, source: str) -> str:
    """The ``glass`` field: a registry key or name (checked against the registry), or a
    file (relative to the scene file's folder), read and checked as a glass now, so that
    a file that is not one is refused before any work."""
    from shadefit.fresnel import DataError
    from shadefit.fresnel._glasses import glass_registry, load_glass
    from shadefit.fresnel._registry import FILE_SUFFIXES

    text = node.text()
    if text.lower().endswith(FILE_SUFFIXES):
        path = Path(text)
        if not path.is_absolute() and source and Path(source).exists():
            path = Path(source).parent / path
        if not path.is_file():
            raise node.error(f"no glass file {str(path)!r}")
        try:
            load_glass(str(path))
        except (DataError, ValueError) as error:
            raise node.error(str(error)) from None
        return str(path)
    registry = glass_registry()
    keys = {k.lower(): k for k in registry} | {e.name.lower(): k for k, e in registry.items()}
    if text.lower() not in keys:
        raise node.error(
            f"unknown glass {text!r}: a key of data/glasses.toml "
            f"({', '.join(registry)}) or a refractiveindex.info YAML or CSV file"
        )
    return keys[text.lower()]


class FresnelEffect:
    """Reads the Fresnel tables of scene and gate files (schema: docs/scenes.md)."""

    name = "fresnel"
    scene_tables: tuple[str, ...] = ("fresnel", "materials")

    def read_scene(self, root: Node, scene: SceneGeometry | None = None) -> FresnelSetup:
        table = root.get("fresnel", {}).table(("method", "weighting", "models", "budget"))
        method = table.get("method", FIT_METHODS[0]).text(FIT_METHODS)
        weighting = table.get("weighting", WEIGHTINGS[0]).text(WEIGHTINGS)
        models = _read_models(table.get("models"))
        default = table.get("budget").budget(METRICS) if table.has("budget") else None
        materials = root.get("materials", {}).table()
        if not materials.value:
            raise materials.error("a scene needs at least one material")
        items = []
        used: dict[str, str] = {}  # metal@dataset → the material that uses it
        for key, node in materials.items():
            if not _MATERIAL.match(key):
                raise node.error("material names must match [a-z][a-z0-9_]*")
            node.table(("metal", "dataset", "glass", "budget"))
            glass = node.has("glass")
            if glass == node.has("metal"):
                raise node.error(
                    "give what it is made of: metal = a registry key such as 'Au', or "
                    "glass = a key of data/glasses.toml such as 'BK7' (one of them)"
                )
            if glass:
                if node.has("dataset"):
                    raise node.get("dataset").error(
                        "a glass has one dataset (its refractiveindex.info page); "
                        "`dataset` is for metals"
                    )
                spec = glass_name(node.get("glass"), root.source)
                label = "@".join(glass_label(spec))
                where = node.get("glass")
            else:
                metal = node.require("metal", "a registry key such as 'Au'").text()
                dataset = node.get("dataset", "").text()
                spec = f"{metal}@{dataset}" if dataset else metal
                where = node.get("dataset" if dataset else "metal")
                try:
                    key_, dataset_, _ = metal_label(spec)
                    label = f"{key_}@{dataset_}"
                except UnknownNameError as error:
                    raise where.error(str(error)) from None
            if label in used:
                raise where.error(
                    f"{label} is already material {used[label]!r}: the shader has one "
                    "function per metal (or glass) and dataset, so give one material the "
                    "budget both need"
                )
            used[label] = key
            if node.has("budget"):
                budget = node.get("budget").budget(METRICS)
            elif default is not None:
                budget = default
            else:
                raise node.error("no budget: give `budget` here or `fresnel.budget`")
            items.append(Item(key, spec, label, dict.fromkeys(models, budget), glass))
        return FresnelSetup(tuple(items), models, method, weighting, gate=False)

    def read_gate(self, table: Node) -> FresnelSetup:
        table.table(("metals", "models", "method", "weighting", "budget", "overrides", "targets"))
        targets: tuple[str, ...] = ()
        if table.has("targets"):
            targets = table.get("targets").names(
                [t for t in SHADER_TARGETS if not t.startswith("glsl")], "shader target"
            )
        metals = table.require("metals", "registry keys or Key@Dataset").names(what="metal")
        models = _read_models(table.get("models"))
        method = table.get("method", FIT_METHODS[0]).text(FIT_METHODS)
        weighting = table.get("weighting", WEIGHTINGS[0]).text(WEIGHTINGS)
        labels = {}
        for index, spec in enumerate(metals):
            try:
                key_, dataset_, _ = metal_label(spec)
                labels[spec] = f"{key_}@{dataset_}"
            except UnknownNameError as error:
                raise table.get("metals").child(str(index), spec).error(str(error)) from None
        defaults = table.get("budget", {}).table(MODEL_NAMES)
        per_model = {name: node.budget(METRICS) for name, node in defaults.items()}
        overrides = table.get("overrides", {}).table(metals)
        special: dict[tuple[str, str], Budget] = {}
        for spec, node in overrides.items():
            for name, budget in node.table(MODEL_NAMES).items():
                special[(spec, name)] = budget.budget(METRICS)
        items = []
        for spec in metals:
            budgets = {}
            for name in models:
                if (spec, name) in special:
                    budgets[name] = special[(spec, name)]
                elif name in per_model:
                    budgets[name] = per_model[name]
                else:
                    raise table.error(
                        f"no budget for {spec} and {name}: add budget.{name} "
                        f"or overrides.{spec}.{name}"
                    )
            items.append(Item(spec, spec, labels[spec], budgets))
        return FresnelSetup(tuple(items), models, method, weighting, gate=True, targets=targets)


FRESNEL = FresnelEffect()
