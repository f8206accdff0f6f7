"""Scenes whose radiance is known in closed form at every point (DESIGN.md "Architecture",
2; schema: docs/scenes.md "Geometry"): an axis-aligned room, boxes, spheres, rectangles
and triangle meshes, each with a transform and a surface; point and rectangular lights;
a camera and named reference points.

The scene is built from plain values here (the scene file is read, with file and line in
every error, by ``reports``); :meth:`SceneGeometry.compile` turns it into the flat arrays
that the JAX tracer, Embree and the GPU rasteriser share: a triangle soup (rooms, boxes,
rectangles and meshes, wound so the normal ``(b − a) × (c − a)`` faces out of a solid and
into the room) and a list of exact spheres.

World space is right-handed with +y up, in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ROOM_FACES",
    "Camera",
    "CompiledScene",
    "Light",
    "Pattern",
    "SceneGeometry",
    "Shape",
    "Surface",
    "Transform",
]

#: The room's faces: (name, axis, side); side 0 is the face at ``min``.
ROOM_FACES = (
    ("left", 0, 0),
    ("right", 0, 1),
    ("floor", 1, 0),
    ("ceiling", 1, 1),
    ("back", 2, 0),
    ("front", 2, 1),
)
#: Pattern kinds, by their code in the compiled arrays and the GLSL surface table.
PATTERN_CODES = {"constant": 0, "checker": 1, "grid": 2, "gradient": 3}
F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Pattern:
    """An emitted radiance (RGB, W sr⁻¹ m⁻² in the working space) over a surface.

    - ``constant``: ``colours[0]`` everywhere;
    - ``checker``: squares of side ``size`` in surface coordinates, ``colours[0]`` on the
      square that holds (0, 0), alternating;
    - ``grid``: lines of width ``width`` every ``spacing`` along both surface coordinates
      (one through 0) in ``colours[1]`` on ``colours[0]``;
    - ``gradient``: from ``colours[0]`` at ``start`` to ``colours[1]`` at ``end`` (world
      points), smoothstep along the segment, constant beyond its ends: C¹ everywhere.
    """

    kind: str
    colours: tuple[tuple[float, float, float], ...]
    size: float = 0.0  # checker side, or grid spacing
    width: float = 0.0  # grid line width
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    end: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def parameters(self) -> NDArray[np.float64]:
        """The pattern packed as 16 numbers: colour a, code, colour b, size, width, start,
        end, 0 (the GLSL surface table's four texels)."""
        a = self.colours[0]
        b = self.colours[1] if len(self.colours) > 1 else a
        return np.array(
            [*a, PATTERN_CODES[self.kind], *b, self.size, self.width, *self.start, *self.end, 0.0]
        )


BLACK = Pattern("constant", ((0.0, 0.0, 0.0),))


@dataclass(frozen=True)
class Surface:
    """What a shape is made of: an ``emitter`` (its radiance is ``emission``), a
    ``diffuse`` reflector of ``albedo`` (for thesis IV; it may also emit), or a ``metal``
    (a reflector of theses II and III, its Fresnel from the scene's ``material``; it emits
    nothing, and cube maps leave it out)."""

    name: str
    kind: str  # emitter, diffuse or metal
    emission: Pattern = BLACK
    albedo: tuple[float, float, float] = (0.0, 0.0, 0.0)
    material: str = ""  # metal: the scene's [materials.NAME]

    @property
    def reflector(self) -> bool:
        return self.kind == "metal"


@dataclass(frozen=True)
class Transform:
    """Scale (positive, so a transform never mirrors), then rotate (degrees about x, then
    y, then z), then translate."""

    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def rotation(self) -> F64:
        rx, ry, rz = (math.radians(a) for a in self.rotate)
        cx, sx, cy, sy, cz, sz = (
            math.cos(rx),
            math.sin(rx),
            math.cos(ry),
            math.sin(ry),
            math.cos(rz),
            math.sin(rz),
        )
        x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        return z @ y @ x

    def linear(self) -> F64:
        return self.rotation() @ np.diag(self.scale)

    def apply(self, points: F64) -> F64:
        """Local points ``(..., 3)`` to world."""
        return np.asarray(points) @ self.linear().T + np.asarray(self.translate)


@dataclass(frozen=True)
class Shape:
    """One shape in local coordinates, placed by ``transform``:

    - ``box``: ``size`` (3) centred on the origin;
    - ``sphere``: ``radius`` about the origin (a uniform scale only);
    - ``quad``: a rectangle of ``size`` (2) in the local xy plane, centred, facing +z;
    - ``mesh``: ``triangles`` (M, 3, 3) and optional ``uvs`` (M, 3, 2) from a file.

    The room is not a shape here: :class:`SceneGeometry` turns it into six rectangles.
    """

    name: str
    kind: str
    surface: str
    transform: Transform = Transform()
    size: tuple[float, ...] = ()
    radius: float = 0.0
    triangles: F64 | None = None
    uvs: F64 | None = None


@dataclass(frozen=True)
class Light:
    """A light of thesis IV: a ``point`` at ``position`` or a ``rect`` (a rectangle of
    ``size`` facing local −y, placed by ``transform``, emitting downwards), with its
    total ``power`` in RGB watts."""

    name: str
    kind: str
    power: tuple[float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float] = (0.0, 0.0)
    transform: Transform = Transform()


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: vertical field of view in degrees, resolution (width, height)."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 60.0
    resolution: tuple[int, int] = (640, 360)

    def basis(self) -> tuple[F64, F64, F64]:
        """Right, up and backward unit vectors (the camera looks along −backward)."""
        eye, target, up = (
            np.asarray(v, dtype=np.float64) for v in (self.position, self.look_at, self.up)
        )
        back = eye - target
        back /= np.linalg.norm(back)
        right = np.cross(up, back)
        right /= np.linalg.norm(right)
        return right, np.cross(back, right), back


@dataclass(frozen=True)
class ReferencePoint:
    """A named point that cube maps are rendered from, with their face resolution."""

    name: str
    position: tuple[float, float, float]
    cube_size: int = 128


@dataclass(frozen=True)
class CompiledScene:
    """The scene as flat float64 arrays (what every engine traces or rasterises).

    Shape ``i`` is ``shape_names[i]``; its surface's radiance pattern is
    ``patterns[i]`` (16 numbers, :meth:`Pattern.parameters`), ``reflector[i]`` is True
    for metals. Triangles carry surface coordinates per vertex (metres along a
    rectangle's edges; a mesh's own texture coordinates, or zero); spheres carry their
    rotation (world to local) for theirs.
    """

    shape_names: tuple[str, ...]
    surfaces: tuple[Surface, ...]  # per shape
    patterns: F64  # (S, 16)
    reflector: NDArray[np.bool_]  # (S,)
    triangles: F64  # (M, 3, 3)
    triangle_uvs: F64  # (M, 3, 2)
    triangle_shape: NDArray[np.int32]  # (M,)
    triangle_facet: NDArray[
        np.int32
    ]  # (M,): the flat piece it belongs to (a rectangle's two share one)
    sphere_centre: F64  # (K, 3)
    sphere_radius: F64  # (K,)
    sphere_rotation: F64  # (K, 3, 3): world to local
    sphere_shape: NDArray[np.int32]  # (K,)

    def brightest(self) -> float:
        """The largest radiance any pattern emits (a positive scale for errors)."""
        return max(float(np.max(self.patterns[:, [0, 1, 2, 4, 5, 6]])), 1e-30)

    def without_reflectors(self) -> CompiledScene:
        """The environment alone: the same shape ids, the metals' primitives dropped
        (what a localized cube map of theses II and III stores)."""
        return self.without(self.reflector)

    def without(self, dropped: NDArray[np.bool_]) -> CompiledScene:
        """The same shape ids with the primitives of the shapes where ``dropped``
        ``(S,)`` is True left out (a receiver of thesis III is not in its own map)."""
        drop = np.asarray(dropped, bool)
        if drop.shape != self.reflector.shape:
            raise ValueError(f"one flag per shape ({len(self.shape_names)}), got {drop.shape}")
        keep_t = ~drop[self.triangle_shape]
        keep_s = ~drop[self.sphere_shape]
        return CompiledScene(
            self.shape_names,
            self.surfaces,
            self.patterns,
            self.reflector,
            self.triangles[keep_t],
            self.triangle_uvs[keep_t],
            self.triangle_shape[keep_t],
            self.triangle_facet[keep_t],
            self.sphere_centre[keep_s],
            self.sphere_radius[keep_s],
            self.sphere_rotation[keep_s],
            self.sphere_shape[keep_s],
        )

    def soup(self, sphere_segments: int = 0) -> tuple[F64, NDArray[np.int32]]:
        """Triangles ``(M, 3, 3)`` and their shape ids, spheres tessellated into
        ``sphere_segments`` × ``sphere_segments/2`` quads when it is positive (for Embree,
        which traces triangles only)."""
        tris, ids = [self.triangles], [self.triangle_shape]
        if sphere_segments > 0:
            spheres = (
                self.sphere_centre,
                self.sphere_radius,
                self.sphere_rotation,
                self.sphere_shape,
            )
            for c, r, rot, s in zip(*spheres, strict=True):
                local = _uv_sphere(sphere_segments)
                tris.append(local * r @ rot + c)  # rot is world → local; its transpose back
                ids.append(np.full(len(local), s, np.int32))
        return np.concatenate(tris), np.concatenate(ids)


def _uv_sphere(segments: int) -> F64:
    """A unit sphere as triangles, wound outward."""
    rings = max(2, segments // 2)
    phi = np.linspace(0, 2 * np.pi, segments + 1)
    theta = np.linspace(0, np.pi, rings + 1)
    p = np.stack(
        [
            np.sin(theta)[:, None] * np.sin(phi)[None, :],
            -np.cos(theta)[:, None] * np.ones_like(phi)[None, :],
            np.sin(theta)[:, None] * np.cos(phi)[None, :],
        ],
        axis=-1,
    )
    a, b = p[:-1, :-1], p[:-1, 1:]
    c, d = p[1:, :-1], p[1:, 1:]
    first = np.stack([a, b, d], axis=-2).reshape(-1, 3, 3)
    second = np.stack([a, d, c], axis=-2).reshape(-1, 3, 3)
    return np.concatenate([first, second])


def _rectangle(corner: F64, edge_u: F64, edge_v: F64) -> tuple[F64, F64]:
    """A parallelogram as two triangles with normal ``edge_u × edge_v`` and surface
    coordinates in metres along its edges."""
    p = [corner, corner + edge_u, corner + edge_u + edge_v, corner + edge_v]
    lu, lv = float(np.linalg.norm(edge_u)), float(np.linalg.norm(edge_v))
    uv = [np.array([0.0, 0.0]), np.array([lu, 0.0]), np.array([lu, lv]), np.array([0.0, lv])]
    tris = np.array([[p[0], p[1], p[2]], [p[0], p[2], p[3]]])
    uvs = np.array([[uv[0], uv[1], uv[2]], [uv[0], uv[2], uv[3]]])
    return tris, uvs


def _corners(low: F64, high: F64) -> F64:
    """The eight corners ``(8, 3)`` of the axis-aligned box ``[low, high]``."""
    return np.array(
        [[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])]
    )


def _on_corners(triangles: F64, corners: F64) -> F64:
    """``triangles`` with every vertex replaced by the nearest of ``corners`` (the room's
    or a box's, each computed once), so that faces meeting at an edge share its corners
    to the bit, as the tracer's watertight test needs (geometry/_watertight.py): a
    face's corner plus its edges rounds differently from face to face."""
    distance = np.linalg.norm(triangles[..., None, :] - corners, axis=-1)  # (M, 3, 8)
    return corners[np.argmin(distance, axis=-1)]


def _placed(triangles: F64, transform: Transform) -> F64:
    """A mesh's triangles in world space, each distinct vertex transformed once, so that
    the triangles sharing it share its world position to the bit."""
    flat = np.asarray(triangles, np.float64).reshape(-1, 3) + 0.0  # −0 as +0
    unique, inverse = np.unique(flat, axis=0, return_inverse=True)
    return transform.apply(unique)[inverse.reshape(-1)].reshape(np.shape(triangles))


def room_faces(low: F64, high: F64) -> list[tuple[str, F64, F64, F64]]:
    """The room's six rectangles ``(name, corner, edge_u, edge_v)``, facing inwards."""
    faces = []
    size = high - low
    for name, axis, side in ROOM_FACES:
        a, b = (axis + 1) % 3, (axis + 2) % 3
        corner = low.copy()
        corner[axis] = (low if side == 0 else high)[axis]
        eu, ev = np.zeros(3), np.zeros(3)
        eu[a], ev[b] = size[a], size[b]
        # e_a × e_b points along +axis: into the room for the face at min.
        faces.append((name, corner, eu, ev) if side == 0 else (name, corner + ev, eu, -ev))
    return faces


def box_faces(size: tuple[float, ...], transform: Transform) -> list[tuple[F64, F64, F64]]:
    """A box's six faces in world space ``(corner, edge_u, edge_v)``, facing out."""
    half = np.asarray(size, dtype=np.float64) / 2
    linear, shift = transform.linear(), np.asarray(transform.translate)
    faces = []
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        for side in (-1.0, 1.0):
            corner = -half.copy()
            corner[axis] = side * half[axis]
            eu, ev = np.zeros(3), np.zeros(3)
            eu[a], ev[b] = 2 * half[a], 2 * half[b]
            if side < 0:  # e_a × e_b is +axis: swap to face −axis
                eu, ev = ev, eu
            faces.append((linear @ corner + shift, linear @ eu, linear @ ev))
    return faces


@dataclass(frozen=True)
class SceneGeometry:
    """A room and what is in it (theses II–IV)."""

    room_min: tuple[float, float, float]
    room_max: tuple[float, float, float]
    room_surfaces: tuple[str, ...]  # one per ROOM_FACES entry
    surfaces: dict[str, Surface]
    shapes: tuple[Shape, ...] = ()
    lights: tuple[Light, ...] = ()
    camera: Camera | None = None
    points: tuple[ReferencePoint, ...] = field(default=())

    def point(self, name: str) -> ReferencePoint:
        for p in self.points:
            if p.name == name:
                return p
        known = ", ".join(p.name for p in self.points) or "none"
        raise KeyError(f"no reference point {name!r} (the scene has: {known})")

    def compile(self) -> CompiledScene:
        names: list[str] = []
        surfaces: list[Surface] = []
        tris: list[F64] = []
        uvs: list[F64] = []
        ids: list[NDArray[np.int32]] = []
        facets: list[NDArray[np.int32]] = []
        spheres: list[tuple[F64, float, F64, int]] = []

        def add(name: str, surface: str) -> int:
            names.append(name)
            surfaces.append(self.surfaces[surface])
            return len(names) - 1

        def add_triangles(index: int, t: F64, uv: F64, per_facet: int = 2) -> None:
            first = sum(len(x) for x in tris)
            tris.append(t)
            uvs.append(uv)
            ids.append(np.full(len(t), index, np.int32))
            facets.append((first + np.arange(len(t)) // per_facet * per_facet).astype(np.int32))

        low, high = np.asarray(self.room_min, float), np.asarray(self.room_max, float)
        faces = zip(room_faces(low, high), self.room_surfaces, strict=True)
        room_corners = _corners(low, high)
        for (face, corner, eu, ev), surface in faces:
            t, uv = _rectangle(corner, eu, ev)
            add_triangles(add(f"room.{face}", surface), _on_corners(t, room_corners), uv)
        for shape in self.shapes:
            index = add(shape.name, shape.surface)
            tf = shape.transform
            if shape.kind == "box":
                parts = [_rectangle(*face) for face in box_faces(shape.size, tf)]
                half = np.asarray(shape.size, np.float64) / 2
                add_triangles(
                    index,
                    _on_corners(
                        np.concatenate([p[0] for p in parts]), tf.apply(_corners(-half, half))
                    ),
                    np.concatenate([p[1] for p in parts]),
                )
            elif shape.kind == "quad":
                w, h = shape.size
                linear = tf.linear()
                corner = tf.apply(np.array([-w / 2, -h / 2, 0.0]))
                add_triangles(index, *_rectangle(corner, linear @ [w, 0, 0], linear @ [0, h, 0]))
            elif shape.kind == "mesh":
                assert shape.triangles is not None  # scales are positive: winding kept
                uv = shape.uvs if shape.uvs is not None else np.zeros((len(shape.triangles), 3, 2))
                add_triangles(index, _placed(shape.triangles, tf), uv, per_facet=1)
            elif shape.kind == "sphere":
                scale = shape.transform.scale[0]
                rot = tf.rotation().T
                spheres.append((np.asarray(tf.translate, float), shape.radius * scale, rot, index))
            else:
                raise ValueError(f"unknown shape kind {shape.kind!r}")
        return CompiledScene(
            shape_names=tuple(names),
            surfaces=tuple(surfaces),
            patterns=np.array([s.emission.parameters() for s in surfaces]),
            reflector=np.array([s.reflector for s in surfaces]),
            triangles=np.concatenate(tris),
            triangle_uvs=np.concatenate(uvs),
            triangle_shape=np.concatenate(ids),
            triangle_facet=np.concatenate(facets),
            sphere_centre=np.array([s[0] for s in spheres]).reshape(-1, 3),
            sphere_radius=np.array([s[1] for s in spheres], dtype=np.float64),
            sphere_rotation=np.array([s[2] for s in spheres]).reshape(-1, 3, 3),
            sphere_shape=np.array([s[3] for s in spheres], dtype=np.int32),
        )


def shape_bounds(shape: Shape) -> tuple[F64, F64]:
    """The world-space bounding box of a shape."""
    tf = shape.transform
    if shape.kind == "sphere":
        r = shape.radius * tf.scale[0]
        c = np.asarray(tf.translate, np.float64)
        return c - r, c + r
    if shape.kind == "box":
        half = np.asarray(shape.size, np.float64) / 2
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    elif shape.kind == "quad":
        w, h = shape.size
        corners = np.array([[x * w / 2, y * h / 2, 0.0] for x in (-1, 1) for y in (-1, 1)])
    else:
        assert shape.triangles is not None
        corners = shape.triangles.reshape(-1, 3)
    world = tf.apply(corners)
    return world.min(axis=0), world.max(axis=0)


def _watertight(triangles: F64) -> bool:
    """Every edge shared by exactly two triangles (by vertex position)."""
    _, index = np.unique(triangles.reshape(-1, 3), axis=0, return_inverse=True)
    corners = index.reshape(-1, 3)
    edges = np.sort(
        np.stack([corners, np.roll(corners, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1
    )
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def _crossings(point: F64, direction: F64, triangles: F64) -> int:
    """How many triangles the ray from ``point`` crosses (NumPy Möller–Trumbore)."""
    a = triangles[:, 0]
    e1, e2 = triangles[:, 1] - a, triangles[:, 2] - a
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-300
    inv = 1.0 / np.where(ok, det, 1.0)
    s = point - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ direction) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    return int(np.sum(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)))


def shape_contains(shape: Shape, point: F64) -> bool:
    """Whether ``point`` lies strictly inside a solid shape (a box, a sphere, or a
    closed mesh by the parity of a ray's crossings); rectangles and open meshes have
    no inside."""
    tf = shape.transform
    local = np.linalg.solve(tf.linear(), np.asarray(point, np.float64) - np.asarray(tf.translate))
    if shape.kind == "sphere":
        return bool(np.linalg.norm(local) < shape.radius)
    if shape.kind == "box":
        return bool(np.all(np.abs(local) < np.asarray(shape.size) / 2))
    if shape.kind == "mesh" and shape.triangles is not None and _watertight(shape.triangles):
        direction = np.array([0.5773502691896258, 0.5773502691896258, 0.5773502691896258])
        direction = direction + np.array([1e-3, 2e-3, -3e-3])  # off every axis and diagonal
        return _crossings(local, direction, shape.triangles) % 2 == 1
    return False
