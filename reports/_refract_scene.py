"""The refract effect's tables (issue 29) in a scene file (schema: docs/scenes.md
"Refraction"): the methods to choose from, the budget, and each glass: its shape (a
sphere or a box, given here: the glass is not one of the room's shapes, so every cube
map, the other effects and the frame leave it out), the glass it is made of and the
reference point of the room's map. Reading them imports nothing heavy, so a bad scene is
refused before any work; the measurement is :mod:`._refract_effect`'s."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from shadefit import geometry
from shadefit.fits import Budget, glsl_identifier
from shadefit.reflect import BUDGET_METRICS, RefractMethod

from ._schema import Node

if TYPE_CHECKING:
    from ._effect import RunContext
    from ._refract_effect import RefractMeasured

__all__ = ["REFRACT", "REFRACT_CANDIDATES", "GlassSpec", "RefractEffect", "RefractSetup"]

#: Every knob a scene's glasses choose from (classical; each exit search with the
#: environment's fixed point; the best exits with other environment lookups).
REFRACT_CANDIDATES = (
    "classical",
    "box/fixed_point:2",
    "fixed_point:0/fixed_point:2",
    "fixed_point:2/fixed_point:2",
    "guarded:3/fixed_point:2",
    "secant:2/fixed_point:2",
    "robust:8x2/fixed_point:2",
    "box/secant:2",
    "box/robust:8x2",
    "fixed_point:0/secant:2",
    "fixed_point:0/robust:8x2",
    "robust:8x2/robust:8x2",
)
#: The glass's own map: its side, default and bounds.
MAP_SIZE = 64
MAP_SIZES = (8, 1024)
#: A glass is at least this large (metres: its radius, or each side of its box).
SMALLEST_GLASS = 1e-3
#: Glasses a scene may list at most (each is traced and measured per candidate).
MAX_GLASSES = 64


@dataclass(frozen=True)
class GlassSpec:
    """A glass shape, what it is made of, the reference point of the room's map, the
    side of its own map and its budget."""

    name: str
    glass: str  # a registry key or name (data/glasses.toml) or a YAML/CSV file
    shape: geometry.GlassSphere | geometry.GlassBox
    point: str
    map_size: int
    budget: Budget
    node: Node | None = field(default=None, compare=False, repr=False)  # for errors


@dataclass(frozen=True)
class RefractSetup:
    glasses: tuple[GlassSpec, ...]
    knobs: tuple[str, ...]
    scene: geometry.SceneGeometry
    effect: str = "refract"
    #: Shader targets beyond the GLSL whose functions are checked against it.
    targets: tuple[str, ...] = ()

    def measure(self, context: RunContext) -> RefractMeasured:
        from ._refract_effect import measure_refract

        return measure_refract(self, context)


def _glass_name(node: Node, source: str) -> str:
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


def _shape(node: Node, scene: geometry.SceneGeometry) -> geometry.GlassSphere | geometry.GlassBox:
    kinds = [k for k in ("sphere", "box") if node.has(k)]
    if len(kinds) != 1:
        raise node.error(
            "give the glass's shape: sphere = { centre = [x, y, z], radius = r } or "
            "box = { min = [x, y, z], max = [x, y, z] } (one of them)"
        )
    low, high = scene.room_min, scene.room_max
    if kinds[0] == "sphere":
        table = node.get("sphere").table(("centre", "radius"))
        centre = table.require("centre", "the sphere's centre").vector(3)
        radius_node = table.require("radius", "the sphere's radius (m)")
        radius = radius_node.number()
        if radius < SMALLEST_GLASS:
            raise radius_node.error(f"a glass is at least {SMALLEST_GLASS:g} m, got {radius:g}")
        corners = [tuple(c - radius for c in centre), tuple(c + radius for c in centre)]
        glass: geometry.GlassSphere | geometry.GlassBox = geometry.GlassSphere(
            centre,  # type: ignore[arg-type]
            radius,
        )
    else:
        table = node.get("box").table(("min", "max"))
        box_min = table.require("min", "the box's lowest corner").vector(3)
        box_max = table.require("max", "the box's highest corner").vector(3)
        if any(b - a < SMALLEST_GLASS for a, b in zip(box_min, box_max, strict=True)):
            raise table.error(
                f"max must exceed min by at least {SMALLEST_GLASS:g} m on every axis, got "
                f"{list(box_min)} to {list(box_max)}"
            )
        corners = [box_min, box_max]
        glass = geometry.GlassBox(box_min, box_max)  # type: ignore[arg-type]
    if any(a <= lo or b >= hi for a, b, lo, hi in zip(*corners, low, high, strict=True)):
        raise table.error(
            f"the glass must lie inside the room ({list(low)} to {list(high)}), got "
            f"{list(corners[0])} to {list(corners[1])}"
        )
    return glass


class RefractEffect:
    """Reads the ``[refract]`` table of a scene (schema: docs/scenes.md "Refraction")."""

    name = "refract"
    scene_tables: tuple[str, ...] = ("refract",)
    requires: tuple[str, ...] = ()

    def read_scene(self, root: Node, scene: geometry.SceneGeometry | None = None) -> RefractSetup:
        table = root.require("refract", "the refract effect's table").table(
            ("budget", "methods", "glasses")
        )
        if scene is None:
            raise table.error("refract needs the scene's geometry: a [room] with its shapes")
        if scene.camera is None:
            raise table.error("refract samples the glasses' pixels of the [camera]: add one")
        knobs: tuple[str, ...] = REFRACT_CANDIDATES
        if table.has("methods"):
            node = table.get("methods")
            knobs = node.names(what="method")
            for index, knob in enumerate(knobs):
                try:
                    RefractMethod.parse(knob)
                except ValueError as error:
                    raise node.child(str(index), knob).error(str(error)) from None
        default = table.get("budget").budget(BUDGET_METRICS) if table.has("budget") else None
        glasses_node = table.require("glasses", "a table of glasses")
        glasses_node.table()
        if not glasses_node.value:
            raise glasses_node.error("list at least one glass")
        if len(glasses_node.value) > MAX_GLASSES:
            raise glasses_node.error(
                f"at most {MAX_GLASSES} glasses, got {len(glasses_node.value)}"
            )
        taken = {s.name for s in scene.shapes}
        identifiers: dict[str, str] = {}
        out = []
        for name, node in glasses_node.items():
            node.table(("glass", "sphere", "box", "point", "map_size", "budget"))
            if name in taken:
                raise node.error(
                    f"{name!r} is already a shape of the room: a glass is given here, not in "
                    "[[shapes]]"
                )
            identifier = glsl_identifier(name)
            if identifier in identifiers:
                raise node.error(
                    f"{name!r} and {identifiers[identifier]!r} share the shader name "
                    f"refract_{identifier}: rename one"
                )
            identifiers[identifier] = name
            glass = _glass_name(node.require("glass", "what it is made of, e.g. BK7"), root.source)
            shape = _shape(node, scene)
            point_node = node.require("point", "the reference point of the room's map")
            try:
                scene.point(point_node.text())
            except KeyError as error:
                raise point_node.error(str(error.args[0])) from None
            size = node.get("map_size", MAP_SIZE).integer(*MAP_SIZES)
            if node.has("budget"):
                budget = node.get("budget").budget(BUDGET_METRICS)
            elif default is not None:
                budget = default
            else:
                raise node.error("no budget: give `budget` here or `refract.budget`")
            out.append(GlassSpec(name, glass, shape, point_node.text(), size, budget, node))
        return RefractSetup(tuple(out), tuple(knobs), scene)

    def read_gate(self, table: Node) -> RefractSetup:
        raise table.error(
            "refract is gated through its scene: `shadefit run SCENE` checks and gates it "
            "(exit status 1 on a breach), since it needs the scene's geometry"
        )


REFRACT = RefractEffect()
