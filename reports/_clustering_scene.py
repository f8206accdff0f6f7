"""The clustering effect's tables (thesis III) in a scene file (schema: docs/scenes.md
"Glossy and diffuse reflections"): the variants and cluster counts to choose from, the
budget, and each receiver with its reference point and lobe. Reading them imports
nothing heavy, so a bad scene is refused before any work; the measurement is
:mod:`._clustering_effect`'s."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from shadefit import geometry
from shadefit.clustering import MAX_REFERENCE_SIZE, MAX_SIDE, VARIANTS, Lobe, knob
from shadefit.fits import Budget

from ._effect import metal_fresnel
from ._schema import Node

if TYPE_CHECKING:
    from ._clustering_effect import ClusteringMeasured
    from ._effect import RunContext

__all__ = ["CLUSTERING", "METRICS", "SIDES", "ClusteringEffect", "ClusteringSetup", "Receiver"]

#: Clusters a face side that every receiver chooses from (each must divide the cube
#: map's resolution).
SIDES = (1, 2, 4, 8, 16)
#: The budget's metrics: the mean relative irradiance error (diffuse receivers) and the
#: RMSE of the reflected radiance (glossy receivers).
METRICS = ("irradiance_error", "glossy_rmse")


@dataclass(frozen=True)
class Receiver:
    """A shape shaded from the clusters of a reference point's cube map."""

    shape: str
    point: str
    lobe: Lobe
    material: str  # glossy: the scene's material; diffuse: ""
    metal: str  # glossy: "Cu" or "Cu@Johnson"
    fresnel: str | None  # glossy: fresnel_cu
    albedo: tuple[float, float, float] | None  # diffuse
    budget: Budget
    node: Node | None = field(default=None, compare=False, repr=False)  # for errors

    @property
    def metric(self) -> str:
        return "glossy_rmse" if self.lobe.glossy else "irradiance_error"


@dataclass(frozen=True)
class ClusteringSetup:
    receivers: tuple[Receiver, ...]
    knobs: tuple[str, ...]
    scene: geometry.SceneGeometry
    effect: str = "clustering"
    #: Shader targets beyond the GLSL whose functions are checked against it.
    targets: tuple[str, ...] = ()

    def measure(self, context: RunContext) -> ClusteringMeasured:
        from ._clustering_effect import measure_clustering

        return measure_clustering(self, context)

    def preflight(self) -> None:
        """Refuse a receiver the camera does not see, before any effect measures."""
        from ._coverage import require_shapes_seen

        require_shapes_seen(self.scene, self.receivers, "receiver")


def _budget(node: Node) -> dict[str, float]:
    """A budget table bounding some of :data:`METRICS`."""
    node.table(METRICS)
    if not node.value:
        raise node.error(f"bound at least one of {', '.join(METRICS)}")
    bounds = {k: node.get(k).number() for k in METRICS if node.has(k)}
    try:
        Budget(bounds)
    except (TypeError, ValueError) as error:
        raise node.error(str(error)) from None
    return bounds


class ClusteringEffect:
    """Reads the ``[clustering]`` table of a scene (schema: docs/scenes.md "Glossy and
    diffuse reflections")."""

    name = "clustering"
    scene_tables: tuple[str, ...] = ("clustering",)
    #: A glossy receiver's radiance multiplies by the fresnel effect's function.
    requires: tuple[str, ...] = ("fresnel",)

    def read_scene(
        self, root: Node, scene: geometry.SceneGeometry | None = None
    ) -> ClusteringSetup:
        table = root.require("clustering", "the clustering effect's table").table(
            ("budget", "sides", "variants", "receivers")
        )
        if scene is None:
            raise table.error("clustering needs the scene's geometry: a [room] with its shapes")
        if scene.camera is None:
            raise table.error("clustering shades the receivers' pixels of the [camera]: add one")
        sides: tuple[int, ...] = SIDES
        if table.has("sides"):
            node = table.get("sides")
            if not isinstance(node.value, list) or not node.value:
                raise node.error("expected a non-empty list of clusters a face side")
            sides = tuple(
                node.child(str(i), v).integer(1, MAX_SIDE) for i, v in enumerate(node.value)
            )
            for index, side in enumerate(sides):
                if side in sides[:index]:
                    raise node.child(str(index), side).error(
                        f"{side} clusters a side is listed twice"
                    )
        variants = (
            table.get("variants").names(VARIANTS, "variant") if table.has("variants") else VARIANTS
        )
        default = _budget(table.get("budget")) if table.has("budget") else {}
        receivers_node = table.require("receivers", "a table of receiver shapes")
        receivers_node.table()
        if not receivers_node.value:
            raise receivers_node.error("list at least one receiver shape")
        shapes = {s.name: s for s in scene.shapes}
        materials = root.get("materials", {}).table()
        out = []
        for name, node in receivers_node.items():
            node.table(("point", "lobe", "budget"))
            if name not in shapes:
                raise node.error(
                    f"no shape {name!r} (the scene has: {', '.join(shapes) or 'none'})"
                )
            surface = scene.surfaces[shapes[name].surface]
            point_node = node.require("point", "the reference point its cube map is rendered from")
            try:
                point = scene.point(point_node.text())
            except KeyError as error:
                raise point_node.error(str(error.args[0])) from None
            if point.cube_size > MAX_REFERENCE_SIZE:
                raise point_node.error(
                    f"point {point.name!r} has cube_size {point.cube_size}: the reference sums "
                    f"every texel, at most {MAX_REFERENCE_SIZE} a side for a receiver"
                )
            for index, side in enumerate(sides):
                if point.cube_size % side:
                    message = (
                        f"{side} clusters a side do not divide point {point.name!r}'s "
                        f"cube_size {point.cube_size}"
                    )
                    if not table.has("sides"):
                        raise table.error(
                            f"{message} (the default sides are {list(SIDES)}: list `sides` "
                            "that divide it)"
                        )
                    raise table.get("sides").child(str(index), side).error(message)
            if surface.kind == "metal":
                lobe_node = node.require("lobe", "a glossy lobe: ggx:ALPHA or phong:EXPONENT")
                try:
                    lobe = Lobe.parse(lobe_node.text())
                except ValueError as error:
                    raise lobe_node.error(str(error)) from None
                if not lobe.glossy:
                    raise lobe_node.error(
                        f"{name!r} is a metal ({surface.material}): its lobe is glossy "
                        "(ggx:ALPHA or phong:EXPONENT), not diffuse"
                    )
            elif surface.kind == "diffuse":
                lobe = Lobe("diffuse")
                if node.has("lobe") and node.get("lobe").text() != "diffuse":
                    raise node.get("lobe").error(
                        f"{name!r} has the diffuse surface {shapes[name].surface!r}: its lobe is "
                        "diffuse (a glossy lobe needs a metal surface and its Fresnel)"
                    )
            else:
                raise node.error(
                    f"{name!r} has surface {shapes[name].surface!r} ({surface.kind}): a receiver "
                    "is a diffuse or metal surface"
                )
            metric = "glossy_rmse" if lobe.glossy else "irradiance_error"
            bounds = _budget(node.get("budget")) if node.has("budget") else default
            if metric not in bounds:
                raise node.error(
                    f"no {metric} budget for this {lobe.name} receiver: give "
                    f"`budget = {{ {metric} = ... }}` here or in `clustering.budget`"
                )
            budget = Budget({metric: bounds[metric]})
            if lobe.glossy:
                spec, function = metal_fresnel(
                    materials, surface.material, "the receiver's material"
                )
                out.append(
                    Receiver(
                        name,
                        point.name,
                        lobe,
                        surface.material,
                        spec,
                        function,
                        None,
                        budget,
                        node,
                    )
                )
            else:
                out.append(
                    Receiver(name, point.name, lobe, "", "", None, surface.albedo, budget, node)
                )
        knobs = tuple(knob(v, s) for v in variants for s in sides)
        return ClusteringSetup(tuple(out), knobs, scene)

    def read_gate(self, table: Node) -> ClusteringSetup:
        raise table.error(
            "clustering is gated through its scene: `shadefit run SCENE` checks and gates it "
            "(exit status 1 on a breach), since it needs the scene's geometry"
        )


CLUSTERING = ClusteringEffect()
