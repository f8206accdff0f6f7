"""The reflect effect's tables (thesis II) in a scene file (schema: docs/scenes.md
"Reflections"): the methods to choose from, the budget, and each reflector with the
reference point its cube map is rendered from. Reading them imports nothing heavy, so a
bad scene is refused before any work; the measurement is :mod:`._reflect_effect`'s."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from shadefit import geometry
from shadefit.fits import Budget
from shadefit.reflect import BUDGET_METRICS, Method

from ._effect import metal_fresnel
from ._schema import Node

if TYPE_CHECKING:
    from ._effect import RunContext
    from ._reflect_effect import ReflectMeasured

__all__ = ["CANDIDATES", "REFLECT", "ReflectEffect", "ReflectSetup", "Reflector"]

#: Every knob a scene's reflectors choose from, cheapest first within each method.
CANDIDATES = (
    "classical",
    "box",
    "fixed_point:0",
    "fixed_point:1",
    "fixed_point:2",
    "fixed_point:3",
    "fixed_point:4",
    "guarded:2",
    "guarded:3",
    "guarded:4",
    "secant:1",
    "secant:2",
    "secant:3",
    "robust:4x1",
    "robust:8x1",
    "robust:8x2",
    "robust:16x2",
)


@dataclass(frozen=True)
class Reflector:
    """A metal shape, the reference point its cube map is rendered from, the material
    whose Fresnel it multiplies by, and its budget."""

    shape: str
    point: str
    material: str
    metal: str  # "Au" or "Au@Johnson"
    fresnel: str  # the GLSL function of the fresnel effect: fresnel_au
    budget: Budget
    node: Node | None = field(default=None, compare=False, repr=False)  # for errors
    #: 2: its map shows the other reflectors, each shaded by its own lookup (a second
    #: probe pass), against the exact two-bounce trace (:mod:`._two_bounce`).
    bounces: int = 1


@dataclass(frozen=True)
class ReflectSetup:
    reflectors: tuple[Reflector, ...]
    knobs: tuple[str, ...]
    scene: geometry.SceneGeometry
    effect: str = "reflect"
    #: Shader targets beyond the GLSL whose functions are checked against it.
    targets: tuple[str, ...] = ()

    @property
    def eye(self) -> NDArray[np.float64]:
        assert self.scene.camera is not None
        return np.asarray(self.scene.camera.position, np.float64)

    @property
    def room(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.asarray(self.scene.room_min, np.float64), np.asarray(
            self.scene.room_max, np.float64
        )

    def measure(self, context: RunContext) -> ReflectMeasured:
        from ._reflect_effect import measure_reflect

        return measure_reflect(self, context)

    def preflight(self) -> None:
        """Refuse a reflector the camera does not see, before any effect measures."""
        from ._coverage import require_shapes_seen

        require_shapes_seen(self.scene, self.reflectors, "reflector")


class ReflectEffect:
    """Reads the ``[reflect]`` table of a scene (schema: docs/scenes.md "Reflections")."""

    name = "reflect"
    scene_tables: tuple[str, ...] = ("reflect",)
    #: Its reflected colour multiplies by the fresnel effect's function of the material.
    requires: tuple[str, ...] = ("fresnel",)

    def read_scene(self, root: Node, scene: geometry.SceneGeometry | None = None) -> ReflectSetup:
        table = root.require("reflect", "the reflect effect's table").table(
            ("budget", "methods", "reflectors")
        )
        if scene is None:
            raise table.error("reflect needs the scene's geometry: a [room] with its shapes")
        if scene.camera is None:
            raise table.error("reflect samples the reflectors' pixels of the [camera]: add one")
        knobs: tuple[str, ...] = CANDIDATES
        if table.has("methods"):
            node = table.get("methods")
            knobs = node.names(what="method")
            for index, knob in enumerate(knobs):
                try:
                    Method.parse(knob)
                except ValueError as error:
                    raise node.child(str(index), knob).error(str(error)) from None
        default = table.get("budget").budget(BUDGET_METRICS) if table.has("budget") else None
        reflectors_node = table.require("reflectors", "a table of reflector shapes")
        reflectors_node.table()
        if not reflectors_node.value:
            raise reflectors_node.error("list at least one reflector shape")
        shapes = {s.name: s for s in scene.shapes}
        materials = root.get("materials", {}).table()
        out = []
        for name, node in reflectors_node.items():
            node.table(("point", "budget", "bounces"))
            if name not in shapes:
                raise node.error(
                    f"no shape {name!r} (the scene has: {', '.join(shapes) or 'none'})"
                )
            surface = scene.surfaces[shapes[name].surface]
            if surface.kind != "metal" or not surface.material:
                raise node.error(
                    f"{name!r} has surface {shapes[name].surface!r} ({surface.kind}), not a "
                    "metal: a reflector needs a metal surface"
                )
            point_node = node.require("point", "the reference point its cube map is rendered from")
            try:
                scene.point(point_node.text())
            except KeyError as error:
                raise point_node.error(str(error.args[0])) from None
            if node.has("budget"):
                budget = node.get("budget").budget(BUDGET_METRICS)
            elif default is not None:
                budget = default
            else:
                raise node.error("no budget: give `budget` here or `reflect.budget`")
            spec, function = metal_fresnel(materials, surface.material, "the reflector's material")
            bounces_node = node.get("bounces", 1)
            bounces = bounces_node.integer(1, 2)
            if bounces == 2 and len(reflectors_node.value) < 2:
                raise bounces_node.error(
                    "bounces = 2 shows the other reflectors in this one's map: list another "
                    "reflector in [reflect.reflectors]"
                )
            out.append(
                Reflector(
                    name,
                    point_node.text(),
                    surface.material,
                    spec,
                    function,
                    budget,
                    node,
                    bounces,
                )
            )
        return ReflectSetup(tuple(out), tuple(knobs), scene)

    def read_gate(self, table: Node) -> ReflectSetup:
        raise table.error(
            "reflect is gated through its scene: `shadefit run SCENE` checks and gates it "
            "(exit status 1 on a breach), since it needs the scene's geometry"
        )


REFLECT = ReflectEffect()
