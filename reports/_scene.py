"""Scene files (DESIGN.md "Scenes and budgets"; schema: docs/scenes.md): the header every
effect shares (name, GLSL target, effects, colour), then each listed effect's own tables,
read by that effect through the one schema layer (:mod:`._schema`)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from shadefit.data.options import (
    COLOUR_SPACE_NAMES,
    DEFAULT_ILLUMINANT,
    GLSL_VERSIONS,
    ILLUMINANT_NAMES,
    OBSERVER_NAMES,
    SHADER_TARGETS,
)
from shadefit.fits import Budget
from shadefit.fresnel import ColourSettings, unknown_name
from shadefit.geometry import SceneGeometry

from ._clustering_scene import CLUSTERING
from ._effect import Effect, EffectSetup
from ._fresnel_scene import FRESNEL
from ._geometry_effect import GeometrySetup
from ._geometry_scene import GEOMETRY_TABLES, read_geometry
from ._reflect_scene import REFLECT
from ._refract_scene import REFRACT
from ._schema import Node, mapping_node, read_toml
from ._vpl_scene import VPL

__all__ = ["DEFAULT_SCENE", "EFFECTS", "PLANNED_EFFECTS", "Scene", "colour_settings", "load_scene"]

DEFAULT_SCENE = "scene.toml"
#: The effects shadefit models, by their table name.
EFFECTS: dict[str, Effect] = {
    FRESNEL.name: FRESNEL,
    REFLECT.name: REFLECT,
    REFRACT.name: REFRACT,
    CLUSTERING.name: CLUSTERING,
    VPL.name: VPL,
}
#: Effects a scene may name that are not modelled yet (none: theses I–IV are).
PLANNED_EFFECTS: tuple[str, ...] = ()
#: The effects whose functions are written in every shader target (the others: GLSL).
TARGET_EFFECTS = ("fresnel", "reflect", "refract", "clustering", "vpl")
_NAME = re.compile(r"^[a-z0-9][a-z0-9_-]*$")
_HEADER = ("name", "glsl", "effects", "colour", "image")
#: What an ``[image]`` budget may bound (the frame's metrics, :mod:`._frame`).
IMAGE_METRICS = ("flip_mean",)


@dataclass(frozen=True)
class Scene:
    source: str
    name: str
    glsl: str
    effects: tuple[str, ...]
    settings: ColourSettings
    setups: tuple[EffectSetup, ...]  # the geometry's checks (with a room), then each effect
    geometry: SceneGeometry | None = None
    #: Shader targets written beside the GLSL file (hlsl, msl, wgsl).
    targets: tuple[str, ...] = ()
    #: ``[image] budget``: the bounds on the frame's metrics (:mod:`._frame`), or None.
    image_budget: Budget | None = None


def colour_settings(node: Node) -> ColourSettings:
    """The ``[colour]`` table: working space, illuminant, observer."""
    colour = node.table(("space", "illuminant", "observer"))
    illuminant = colour.get("illuminant", DEFAULT_ILLUMINANT)
    if illuminant.text() not in ILLUMINANT_NAMES:  # checked without colour-science
        error = unknown_name("illuminant", illuminant.value, ILLUMINANT_NAMES)
        raise illuminant.error(str(error))
    return ColourSettings(
        space=colour.get("space", COLOUR_SPACE_NAMES[0]).text(COLOUR_SPACE_NAMES),
        illuminant=illuminant.value,
        observer=colour.get("observer", OBSERVER_NAMES[0]).text(OBSERVER_NAMES),
    )


def effect_names(node: Node) -> tuple[str, ...]:
    """The ``effects`` list: known, modelled, each once."""
    names = node.names(what="effect")
    for index, effect in enumerate(names):
        if effect in PLANNED_EFFECTS:
            raise node.child(str(index), effect).error(
                f"effect {effect!r} is not modelled by shadefit yet"
            )
        if effect not in EFFECTS:
            raise node.child(str(index), effect).error(
                f"unknown effect {effect!r} (known: {', '.join([*EFFECTS, *PLANNED_EFFECTS])})"
            )
    return names


def _targets(node: Node, effects: tuple[str, ...]) -> tuple[str, tuple[str, ...]]:
    """The ``glsl`` key: one GLSL version (``"330"``), or a list of shader targets with
    exactly one GLSL target (the file the GPU checks run) and any of ``hlsl``, ``msl``,
    ``wgsl`` (written beside it, each function checked against it)."""
    if not isinstance(node.value, list):
        return node.text(GLSL_VERSIONS), ()
    valid = [*SHADER_TARGETS, *GLSL_VERSIONS]
    names = node.names(valid, "shader target")
    glsl = [n.removeprefix("glsl") for n in names if n in GLSL_VERSIONS or n.startswith("glsl")]
    if len(glsl) != 1:
        raise node.error(
            f"list exactly one GLSL target (the file the GPU checks run), got {len(glsl)}: "
            f"{list(names)}"
        )
    others = tuple(n for n in names if not (n in GLSL_VERSIONS or n.startswith("glsl")))
    beyond = [e for e in effects if e not in TARGET_EFFECTS]
    if others and beyond:
        raise node.error(
            f"{', '.join(others)}: only the {' and '.join(TARGET_EFFECTS)} effects' functions "
            f"are written in HLSL, Metal and WGSL so far; this scene also uses "
            f"{', '.join(beyond)} (list only a GLSL target)"
        )
    return glsl[0], others


def load_scene(path: str | Path | Mapping[str, Any] | None = None) -> Scene:
    """Read and validate a scene (default: the shipped ``data/scene.toml``). ``path`` may
    also be the scene's tables as Python values (what :func:`tomllib.loads` returns): its
    errors name the field without a line, its name defaults to ``scene`` and a mesh's
    relative path is read from the current folder."""
    if isinstance(path, Mapping):
        root, default_name = mapping_node(path), "scene"
    else:
        root = read_toml(path, DEFAULT_SCENE)
        default_name = Path(root.source).stem
    header = root.table()
    # Without `effects`, a scene of materials is a Fresnel scene and one of geometry alone
    # runs the geometry's checks; `effects = []` says so (it needs a room to check).
    default = ["fresnel"] if header.has("materials") or not header.has("room") else []
    effects_node = header.get("effects", default)
    if effects_node.value == []:
        if not header.has("room"):
            raise effects_node.error(
                "a scene without effects runs its geometry's checks alone: it needs a "
                "[room] (or list effects: fresnel, reflect, clustering, vpl)"
            )
        effects: tuple[str, ...] = ()
    else:
        effects = effect_names(effects_node)
    for effect in effects:  # an effect that calls another's shader functions names it
        for needed in getattr(EFFECTS[effect], "requires", ()):
            if needed not in effects:
                raise effects_node.error(
                    f"{effect} calls the {needed} effect's shader functions: list {needed} "
                    "in effects"
                )
    # A scene of geometry alone may name materials for its metal surfaces (drawn black).
    tables = [t for e in effects for t in EFFECTS[e].scene_tables] or ["materials"]
    root.table((*_HEADER, *GEOMETRY_TABLES, *tables))
    name = root.get("name", default_name)
    if not _NAME.match(name.text()):
        raise name.error(f"expected [a-z0-9_-] (a folder name), got {name.value!r}")
    glsl, targets = _targets(root.get("glsl", GLSL_VERSIONS[0]), effects)
    settings = colour_settings(root.get("colour", {}))
    materials = (
        tuple(root.get("materials", {}).table().value)
        if "fresnel" in effects or not effects
        else ()
    )
    scene_geometry = read_geometry(root, materials)
    image_budget = _image_budget(root, scene_geometry)
    setups = tuple(EFFECTS[e].read_scene(root, scene_geometry) for e in effects)
    if targets:  # each effect checks its functions in them
        setups = tuple(
            replace(s, targets=targets) if s.effect in TARGET_EFFECTS else s  # type: ignore[type-var]
            for s in setups
        )
    if scene_geometry is not None:
        setups = (GeometrySetup(scene_geometry), *setups)
    return Scene(
        source=root.source,
        name=name.value,
        glsl=glsl,
        effects=effects,
        settings=settings,
        setups=setups,
        geometry=scene_geometry,
        targets=targets,
        image_budget=image_budget,
    )


def _image_budget(root: Node, scene: SceneGeometry | None) -> Budget | None:
    """The ``[image]`` table's budget: the frame is drawn for a scene with a ``[room]``
    and a ``[camera]`` whose effects draw shapes in it."""
    if not root.has("image"):
        return None
    node = root.get("image")
    node.table(("budget",))
    if scene is None or scene.camera is None:
        raise node.error(
            "[image] bounds the camera view's frame: the scene needs a [room] and a [camera]"
        )
    return node.require("budget", f"a table bounding {', '.join(IMAGE_METRICS)}").budget(
        IMAGE_METRICS
    )
