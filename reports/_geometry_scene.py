"""The geometry tables of a scene file (docs/scenes.md "Geometry"): ``[room]``,
``[surfaces.NAME]``, ``[[shapes]]``, ``[[lights]]``, ``[camera]`` and ``[points.NAME]``,
read into a :class:`geometry.SceneGeometry` through the one schema layer, so every
problem names the file, the line and the field."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shadefit.geometry import (
    MAX_MESH_TRIANGLES,
    ROOM_FACES,
    Camera,
    Light,
    MeshError,
    Pattern,
    ReferencePoint,
    SceneGeometry,
    Shape,
    Surface,
    Transform,
    load_mesh,
    shape_bounds,
    shape_contains,
)

from ._schema import Node

__all__ = ["GEOMETRY_TABLES", "read_geometry"]

GEOMETRY_TABLES = ("room", "surfaces", "shapes", "lights", "camera", "points")
SURFACE_KINDS = ("emitter", "diffuse", "metal")
SHAPE_KINDS = ("box", "sphere", "quad", "mesh")
LIGHT_KINDS = ("point", "rect")
PATTERNS = ("constant", "checker", "grid", "gradient")
#: Bounds on what a scene may ask for (no input may exhaust memory).
MAX_SHAPES = 1000
MAX_LIGHTS = 1000
MAX_POINTS = 64
MAX_RESOLUTION = 8192
MAX_PIXELS = 1 << 24
CUBE_SIZES = (8, 2048)
#: The largest coordinate (metres) and radiance a scene may hold.
MAX_COORDINATE = 1e6
MAX_RADIANCE = 1e6
#: A shape may reach this fraction of the room's size past its walls (rounding).
ROOM_SLACK = 1e-9
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def _name(node: Node, what: str) -> str:
    name = node.text()
    if not _NAME.match(name):
        raise node.error(f"a {what} name is [a-z][a-z0-9_]* (it names outputs), got {name!r}")
    return name


def _point(node: Node) -> tuple[float, float, float]:
    x, y, z = node.vector(3, -MAX_COORDINATE, MAX_COORDINATE)
    return (x, y, z)


def _colour(node: Node) -> tuple[float, float, float]:
    r, g, b = node.vector(3, 0.0, MAX_RADIANCE)
    return (r, g, b)


def _pattern(node: Node) -> Pattern:
    node.table(("pattern", "colour", "colours", "size", "spacing", "width", "start", "end"))
    kind = node.require("pattern", f"one of {', '.join(PATTERNS)}").text(PATTERNS)
    if kind == "constant":
        node.table(("pattern", "colour"))
        return Pattern(kind, (_colour(node.require("colour", "an RGB radiance")),))
    colours_node = node.require("colours", "two RGB radiances")
    if not isinstance(colours_node.value, list) or len(colours_node.value) != 2:
        raise colours_node.error(
            f"expected a list of two RGB radiances, got {colours_node.value!r}"
        )
    colours = tuple(_colour(c) for c in colours_node.elements())
    if kind == "checker":
        node.table(("pattern", "colours", "size"))
        return Pattern(
            kind, colours, size=node.require("size", "the square's side, metres").number()
        )
    if kind == "grid":
        node.table(("pattern", "colours", "spacing", "width"))
        spacing = node.require("spacing", "the distance between lines, metres").number()
        width_node = node.require("width", "the line width, metres")
        width = width_node.number()
        if width >= spacing:
            raise width_node.error(
                f"the line width {width:g} must be below the spacing {spacing:g}"
            )
        return Pattern(kind, colours, size=spacing, width=width)
    node.table(("pattern", "colours", "start", "end"))
    start, end = (
        _point(node.require("start", "a world point")),
        _point(node.require("end", "a world point")),
    )
    if start == end:
        raise node.get("end").error("the gradient's end must differ from its start")
    return Pattern(kind, colours, start=start, end=end)


#: Why a metal surface may not be a glass material.
_GLASS_SURFACE = (
    "material {material!r} is a glass: a metal surface needs a metal; a glass's shape "
    "is given in [refract.glasses] (docs/refract.md)"
)


def _surfaces(root: Node, materials: tuple[str, ...] | None) -> dict[str, Surface]:
    table = root.require("surfaces", "the surfaces that shapes and the room name")
    out: dict[str, Surface] = {}
    for key, node in table.items():
        name = _name(table.child(key, key), "surface")
        kind = node.require("kind", f"one of {', '.join(SURFACE_KINDS)}").text(SURFACE_KINDS)
        if kind == "emitter":
            node.table(("kind", "radiance"))
            out[name] = Surface(
                name, kind, emission=_pattern(node.require("radiance", "a pattern"))
            )
        elif kind == "diffuse":
            node.table(("kind", "albedo", "radiance"))
            r, g, b = node.require("albedo", "an RGB albedo in [0, 1]").vector(3, 0.0, 1.0)
            emission = (
                _pattern(node.get("radiance"))
                if node.has("radiance")
                else Surface(name, kind).emission
            )
            out[name] = Surface(name, kind, emission=emission, albedo=(r, g, b))
        else:
            node.table(("kind", "material"))
            material_node = node.require("material", "a material of [materials]")
            material = material_node.text()
            if materials is not None and material not in materials:
                raise material_node.error(
                    f"unknown material {material!r} (the scene's [materials]: "
                    f"{', '.join(materials) or 'none'})"
                )
            if materials is not None and root.get("materials").get(material).has("glass"):
                raise material_node.error(_GLASS_SURFACE.format(material=material))
            out[name] = Surface(name, kind, material=material)
    if not out:
        raise table.error("expected at least one surface")
    return out


def _surface_ref(node: Node, surfaces: dict[str, Surface]) -> str:
    name = node.text()
    if name not in surfaces:
        raise node.error(f"unknown surface {name!r} (defined: {', '.join(surfaces)})")
    return name


def _transform(node: Node) -> Transform:
    node.table(("translate", "rotate", "scale"))
    translate = _point(node.get("translate", [0.0, 0.0, 0.0]))
    rotate = node.get("rotate", [0.0, 0.0, 0.0]).vector(3, -360.0, 360.0)
    scale_node = node.get("scale", 1.0)
    if isinstance(scale_node.value, list):
        scale = scale_node.vector(3, -MAX_COORDINATE, MAX_COORDINATE)
    else:
        scale = (scale_node.number(),) * 3
    if not all(s > 0 for s in scale):
        raise scale_node.error(
            f"every scale must be positive (a transform may not mirror), got {scale}"
        )
    return Transform(translate, (rotate[0], rotate[1], rotate[2]), (scale[0], scale[1], scale[2]))


def _size(node: Node, length: int) -> tuple[float, ...]:
    values = node.vector(length, 0.0, MAX_COORDINATE)
    if not all(v > 0 for v in values):
        raise node.error(f"a degenerate shape: every size must be positive, got {list(values)}")
    return values


def _shape(node: Node, index: int, surfaces: dict[str, Surface], folder: Path) -> Shape:
    kind = node.require("kind", f"one of {', '.join(SHAPE_KINDS)}").text(SHAPE_KINDS)
    extra = {"box": ("size",), "sphere": ("radius",), "quad": ("size",), "mesh": ("file",)}[kind]
    node.table(("name", "kind", "surface", "transform", *extra))
    name = _name(node.get("name", f"{kind}_{index}"), "shape")
    surface = _surface_ref(node.require("surface", "a surface name"), surfaces)
    transform = _transform(node.get("transform", {}))
    if kind == "box":
        return Shape(
            name, kind, surface, transform, size=_size(node.require("size", "[x, y, z], metres"), 3)
        )
    if kind == "quad":
        return Shape(
            name,
            kind,
            surface,
            transform,
            size=_size(node.require("size", "[width, height], metres"), 2),
        )
    if kind == "sphere":
        if len(set(transform.scale)) != 1:
            raise (
                node.get("transform")
                .child("scale", None)
                .error("a sphere takes one uniform scale, not three")
            )
        return Shape(
            name, kind, surface, transform, radius=node.require("radius", "metres").number()
        )
    file_node = node.require("file", "an OBJ or PLY file, relative to the scene file")
    path = (folder / file_node.text()).resolve()
    try:
        triangles, uvs = load_mesh(path)
    except MeshError as error:
        raise file_node.error(f"mesh {str(path)!r}: {error}") from None
    if np.max(np.abs(triangles)) > MAX_COORDINATE:
        raise file_node.error(f"mesh {str(path)!r}: coordinates beyond ±{MAX_COORDINATE:g}")
    return Shape(name, kind, surface, transform, triangles=triangles, uvs=uvs)


@dataclass(frozen=True)
class _Interior:
    """The room and its solids: where a camera, light or reference point may be."""

    low: np.ndarray
    high: np.ndarray
    shapes: tuple[Shape, ...]
    surfaces: dict[str, Surface]

    def free_point(self, node: Node, where: str) -> tuple[float, float, float]:
        """The point at ``node``, which must lie inside the room and outside every solid
        that is not a metal."""
        p = _point(node)
        point = np.asarray(p)
        if not (np.all(point > self.low) and np.all(point < self.high)):
            raise node.error(
                f"{where} {list(p)} is not inside the room {self.low.tolist()}–{self.high.tolist()}"
            )
        for shape in self.shapes:
            if not self.surfaces[shape.surface].reflector and shape_contains(shape, point):
                raise node.error(f"{where} {list(p)} is inside the solid shape {shape.name!r}")
        return p


def _camera(node: Node) -> Camera:
    node.table(("position", "look_at", "up", "fov", "resolution"))
    position = _point(node.require("position", "a world point"))
    look_at = _point(node.require("look_at", "a world point"))
    up = _point(node.get("up", [0.0, 1.0, 0.0]))
    view = np.subtract(look_at, position)
    if np.linalg.norm(view) == 0:
        raise node.get("look_at").error("the camera looks at its own position")
    if np.linalg.norm(np.cross(view, up)) <= 1e-9 * np.linalg.norm(view) * np.linalg.norm(up):
        raise node.get("up").error("`up` is parallel to the view direction (or zero)")
    fov_node = node.get("fov", 60.0)
    fov = fov_node.real(0.0, 170.0)
    if fov <= 0:
        raise fov_node.error("the field of view must be positive (degrees)")
    res = node.get("resolution", [640, 360])
    if not isinstance(res.value, list) or len(res.value) != 2:
        raise res.error(f"expected [width, height], got {res.value!r}")
    width, height = (r.integer(1, MAX_RESOLUTION) for r in res.elements())
    if width * height > MAX_PIXELS:
        raise res.error(f"{width}×{height} pixels; at most {MAX_PIXELS}")
    return Camera(position, look_at, up, fov, (width, height))


def _room(root: Node, surfaces: dict[str, Surface]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The room's corners and the surface of each of its faces (ROOM_FACES order)."""
    room = root.get("room").table(("min", "max", "surface", *(face for face, _, _ in ROOM_FACES)))
    low = np.asarray(_point(room.require("min", "the room's lowest corner")))
    high_node = room.require("max", "the room's highest corner")
    high = np.asarray(_point(high_node))
    if not np.all(high > low):
        raise high_node.error(
            f"a degenerate room: `max` {high.tolist()} must exceed `min` {low.tolist()} "
            "on every axis"
        )
    default = room.get("surface")
    faces = []
    for face, _, _ in ROOM_FACES:
        node = room.get(face) if room.has(face) else default
        if node.value is None:
            raise room.error(f"missing `surface` (the walls' surface) or `{face}`")
        surface = _surface_ref(node, surfaces)
        if surfaces[surface].reflector:
            raise node.error(f"the room's {face} cannot be a metal (cube maps leave metals out)")
        faces.append(surface)
    return low, high, faces


def _shapes(
    root: Node, surfaces: dict[str, Surface], low: np.ndarray, high: np.ndarray
) -> list[Shape]:
    """The ``[[shapes]]``, each inside the room, named once, meshes within the bound."""
    folder = Path(root.source).parent
    shapes_node = root.get("shapes", [])
    shapes: list[Shape] = []
    names = {f"room.{face}" for face, _, _ in ROOM_FACES}
    triangles = 0
    slack = ROOM_SLACK * float(np.max(high - low))
    for index, node in enumerate(shapes_node.elements()):
        if index >= MAX_SHAPES:
            raise shapes_node.error(f"more than {MAX_SHAPES} shapes")
        shape = _shape(node.table(), index, surfaces, folder)
        if shape.name in names:
            raise node.get("name", shape.name).error(f"shape name {shape.name!r} is used twice")
        names.add(shape.name)
        lo, hi = shape_bounds(shape)
        if np.any(lo < low - slack) or np.any(hi > high + slack):
            raise node.error(
                f"shape {shape.name!r} reaches outside the room (its bounds "
                f"{np.round(lo, 6).tolist()}–{np.round(hi, 6).tolist()})"
            )
        if shape.triangles is not None:
            triangles += len(shape.triangles)
            if triangles > MAX_MESH_TRIANGLES:
                raise node.error(f"the scene's meshes hold over {MAX_MESH_TRIANGLES} triangles")
        shapes.append(shape)
    return shapes


def _lights(root: Node, interior: _Interior) -> list[Light]:
    lights: list[Light] = []
    lights_node = root.get("lights", [])
    for index, node in enumerate(lights_node.elements()):
        if index >= MAX_LIGHTS:
            raise lights_node.error(f"more than {MAX_LIGHTS} lights")
        kind = node.require("kind", f"one of {', '.join(LIGHT_KINDS)}").text(LIGHT_KINDS)
        power_node = node.require("power", "RGB watts")
        power = power_node.vector(3, 0.0, MAX_RADIANCE)
        if not any(p > 0 for p in power):
            raise power_node.error("a light needs some power")
        name = _name(node.get("name", f"light_{index}"), "light")
        rgb = (power[0], power[1], power[2])
        if kind == "point":
            node.table(("name", "kind", "power", "position"))
            position = interior.free_point(node.require("position", "a world point"), "the light")
            lights.append(Light(name, kind, rgb, position=position))
        else:
            node.table(("name", "kind", "power", "size", "transform"))
            w, h = _size(node.require("size", "[width, height], metres"), 2)
            transform = _transform(node.get("transform", {}))
            interior.free_point(
                node.get("transform").child("translate", list(transform.translate)),
                "the light's centre",
            )
            lights.append(Light(name, kind, rgb, size=(w, h), transform=transform))
    return lights


def _points(root: Node, interior: _Interior) -> list[ReferencePoint]:
    points: list[ReferencePoint] = []
    points_node = root.get("points", {})
    for key, node in points_node.items():
        if len(points) >= MAX_POINTS:
            raise points_node.error(f"more than {MAX_POINTS} reference points")
        name = _name(points_node.child(key, key), "reference point")
        node.table(("position", "cube_size"))
        position = interior.free_point(
            node.require("position", "a world point"), "the reference point"
        )
        cube = node.get("cube_size", 128).integer(*CUBE_SIZES)
        points.append(ReferencePoint(name, position, cube))
    return points


def read_geometry(root: Node, materials: tuple[str, ...] | None) -> SceneGeometry | None:
    """The scene's geometry, or None when it has no ``[room]`` (then no other geometry
    table is allowed). ``materials`` are the names a metal surface may refer to (None:
    any, checked later)."""
    if not root.has("room"):
        for table in GEOMETRY_TABLES[1:]:
            if root.has(table):
                raise root.child(table, None).error("geometry needs a `[room]` to be in")
        return None
    surfaces = _surfaces(root, materials)
    low, high, faces = _room(root, surfaces)
    shapes = tuple(_shapes(root, surfaces, low, high))
    interior = _Interior(low, high, shapes, surfaces)
    camera = None
    if root.has("camera"):
        camera = _camera(root.get("camera"))
        interior.free_point(root.get("camera").get("position"), "the camera")
    return SceneGeometry(
        (float(low[0]), float(low[1]), float(low[2])),
        (float(high[0]), float(high[1]), float(high[2])),
        tuple(faces),
        surfaces,
        shapes,
        tuple(_lights(root, interior)),
        camera,
        tuple(_points(root, interior)),
    )
