"""The refract effect's tables (issue 29) in a scene file (schema: docs/scenes.md
"Refraction"): the methods to choose from, the budget, and each glass: its shape (a
sphere or a box, given here: the glass is not one of the room's shapes, so every cube
map and the other effects leave it out; the frame draws it over the scene), what it is
made of (a glass, or a glass of ``[materials]`` whose emitted Fresnel weighs it) and the
reference point of the room's map. Reading them imports nothing heavy, so a bad scene is
refused before any work; the measurement is :mod:`._refract_effect`'s."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from shadefit import geometry
from shadefit.fits import Budget, glsl_identifier, metal_identifier
from shadefit.fresnel import USER_FILE, glass_label
from shadefit.reflect import BUDGET_METRICS, RefractMethod

from ._fresnel_scene import glass_name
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
    #: The ``[materials]`` glass it is made of, whose emitted Fresnel (``fresnel``, e.g.
    #: ``fresnel_bk7``) weighs it; "": ``glass`` given here, Schlick with F0 from n.
    material: str = ""
    fresnel: str = ""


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

    def preflight(self) -> None:
        """Refuse a glass the camera does not see, before any effect measures."""
        from ._refract_effect import preflight_refract

        preflight_refract(self)


def _material_glass(root: Node, node: Node) -> tuple[str, str]:
    """The glass of the ``[materials]`` entry ``node`` names, and the fresnel effect's
    function for it (``fresnel_bk7``), which the glass's shader calls."""
    material = node.text()
    effects = root.get("effects", []).value or []
    materials = root.get("materials", {}).table()
    if "fresnel" not in effects or not materials.has(material):
        known = ", ".join(materials.value) if "fresnel" in effects else ""
        raise node.error(
            f"no glass material {material!r}: a material of [materials] (the scene's: "
            f"{known or 'none'}) with `glass = ...`, and fresnel in effects, whose "
            "fresnel_<glass> the glass's shader calls"
        )
    entry = materials.get(material)
    if not entry.has("glass"):
        raise node.error(f"material {material!r} is a metal: a glass's material is a glass")
    glass = glass_name(entry.get("glass"), root.source)
    key, dataset = glass_label(glass)
    return glass, f"fresnel_{metal_identifier(key, dataset, dataset != USER_FILE)}"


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
            node.table(("glass", "material", "sphere", "box", "point", "map_size", "budget"))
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
            material, fresnel = "", ""
            if node.has("glass") == node.has("material"):
                raise node.error(
                    "give what it is made of: glass = a key of data/glasses.toml such as "
                    "'BK7' (weighed by Schlick with F0 from n), or material = a glass of "
                    "[materials] (weighed by its emitted fresnel_<glass>) (one of them)"
                )
            if node.has("glass"):
                glass = glass_name(node.get("glass"), root.source)
            else:
                material_node = node.get("material")
                material = material_node.text()
                glass, fresnel = _material_glass(root, material_node)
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
            out.append(
                GlassSpec(
                    name, glass, shape, point_node.text(), size, budget, node, material, fresnel
                )
            )
        return RefractSetup(tuple(out), tuple(knobs), scene)

    def read_gate(self, table: Node) -> RefractSetup:
        raise table.error(
            "refract is gated through its scene: `shadefit run SCENE` checks and gates it "
            "(exit status 1 on a breach), since it needs the scene's geometry"
        )


REFRACT = RefractEffect()
