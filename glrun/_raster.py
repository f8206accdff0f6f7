"""Rasterising a scene into float32 G-buffers (DESIGN.md "Architecture", 1): several
targets at once, one of them integer, for a camera or for the six faces of a cube map.

What is drawn comes from the caller as plain arrays (glrun knows no physics): a triangle
soup with per-vertex surface coordinates, a face normal and a shape id per triangle;
exact spheres, drawn as ray-cast impostors (a bounding cube whose fragments intersect
the sphere and write their own depth, so a sphere is round to float32, not a polygon);
a float texture of per-shape parameters (``sf_surfaces``, four RGBA texels per shape);
and the GLSL of ``vec3 sf_surface_radiance(int shape, vec3 p, vec2 uv)`` that reads it.

Every pixel samples at its centre (no multisampling), so pixel ``(i, j)`` is the ray
from the eye through that centre: the caller's reference tracer shoots the same rays.
Nothing is culled (cube-map faces mirror the image, and the room is seen from inside).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._context import GLContext, gl_context
from ._memo import on_device

__all__ = ["GBuffer", "RasterScene", "RasterView", "render_gbuffers"]

F32 = NDArray[np.float32]
#: The largest image side (llvmpipe and every GL 4.5 driver support 16384).
MAX_SIDE = 16384
#: Bounding cubes of sphere impostors are this much larger than the sphere, so no edge
#: fragment of the sphere is lost to the rasteriser's coverage rule.
_IMPOSTOR_MARGIN = 1.02

_HEADER = "#version 330 core\n"

_TRIANGLE_VERTEX = """
uniform mat4 sf_view_projection;
in vec3 in_position;
in vec2 in_uv;
in vec3 in_normal;
in int in_shape;
out vec3 v_position;
out vec2 v_uv;
flat out vec3 v_normal;
flat out int v_shape;
void main() {
    v_position = in_position;
    v_uv = in_uv;
    v_normal = in_normal;
    v_shape = in_shape;
    gl_Position = sf_view_projection * vec4(in_position, 1.0);
}
"""

_OUTPUTS = """
uniform vec3 sf_eye;
layout(location = 0) out vec4 out_radiance;  // rgb, distance from the eye
layout(location = 1) out vec4 out_position;  // xyz, u
layout(location = 2) out vec4 out_normal;    // xyz, v
layout(location = 3) out int out_shape;      // shape id + 1; 0 where nothing was drawn

void sf_write(int shape, vec3 p, vec3 n, vec2 uv) {
    out_radiance = vec4(sf_surface_radiance(shape, p, uv), length(p - sf_eye));
    out_position = vec4(p, uv.x);
    out_normal = vec4(n, uv.y);
    out_shape = shape + 1;
}
"""

_TRIANGLE_FRAGMENT = """
in vec3 v_position;
in vec2 v_uv;
flat in vec3 v_normal;
flat in int v_shape;
void main() {
    sf_write(v_shape, v_position, v_normal, v_uv);
}
"""

_SPHERE_VERTEX = """
uniform mat4 sf_view_projection;
in vec3 in_corner;
in vec4 in_sphere;       // centre, radius
in vec3 in_rot0;         // rows of the world-to-local rotation
in vec3 in_rot1;
in vec3 in_rot2;
in int in_shape;
out vec3 v_world;
flat out vec4 v_sphere;
flat out mat3 v_rotation;
flat out int v_shape;
void main() {
    v_world = in_sphere.xyz + in_sphere.w * MARGIN * in_corner;
    v_sphere = in_sphere;
    v_rotation = transpose(mat3(in_rot0, in_rot1, in_rot2));
    v_shape = in_shape;
    gl_Position = sf_view_projection * vec4(v_world, 1.0);
}
"""

_SPHERE_FRAGMENT = """
uniform mat4 sf_view_projection;
in vec3 v_world;
flat in vec4 v_sphere;
flat in mat3 v_rotation;
flat in int v_shape;
void main() {
    // The eye ray through this fragment against the exact sphere (Haines et al. 2019).
    vec3 d = normalize(v_world - sf_eye);
    vec3 f = sf_eye - v_sphere.xyz;
    float r = v_sphere.w;
    float b = -dot(f, d);
    vec3 closest = f + b * d;
    float disc = r * r - dot(closest, closest);
    if (disc < 0.0) discard;
    float q = b + (b >= 0.0 ? sqrt(disc) : -sqrt(disc));
    float other = q != 0.0 ? (dot(f, f) - r * r) / q : 0.0;
    float t0 = min(q, other);
    float t1 = max(q, other);
    float t = t0 > 0.0 ? t0 : t1;
    if (t <= 0.0) discard;
    vec3 p = sf_eye + t * d;
    vec3 n = (p - v_sphere.xyz) / r;
    vec3 local = v_rotation * n;
    float longitude = mod(atan(local.x, local.z), 6.283185307179586);
    float latitude = acos(clamp(-local.y, -1.0, 1.0));
    vec4 clip = sf_view_projection * vec4(p, 1.0);
    gl_FragDepth = clamp(0.5 * clip.z / clip.w + 0.5, 0.0, 1.0);
    sf_write(v_shape, p, n, vec2(longitude, latitude) * r);
}
"""


@dataclass(frozen=True)
class RasterScene:
    """What to draw: triangles ``(M, 3, 3)`` with surface coordinates ``(M, 3, 2)``,
    face normals ``(M, 3)`` and shape ids ``(M,)``; spheres (centre ``(K, 3)``, radius
    ``(K,)``, world-to-local rotation ``(K, 3, 3)``, shape id ``(K,)``); the per-shape
    table ``(S, 4, 4)``; and the GLSL defining ``sf_surface_radiance`` over
    ``uniform sampler2D sf_surfaces``."""

    triangles: NDArray[Any]
    triangle_uvs: NDArray[Any]
    triangle_normals: NDArray[Any]
    triangle_shape: NDArray[Any]
    sphere_centre: NDArray[Any]
    sphere_radius: NDArray[Any]
    sphere_rotation: NDArray[Any]
    sphere_shape: NDArray[Any]
    table: NDArray[Any]
    shading: str


@dataclass(frozen=True)
class RasterView:
    """A view: its view-projection matrix (4×4, column vectors), eye and size."""

    matrix: NDArray[Any]
    eye: NDArray[Any]
    size: tuple[int, int]


@dataclass(frozen=True)
class GBuffer:
    """One view's targets, row 0 at the bottom; ``shape`` is −1 where nothing was drawn
    (and the other targets zero)."""

    radiance: F32  # (h, w, 3)
    distance: F32  # (h, w)
    position: F32  # (h, w, 3)
    normal: F32  # (h, w, 3)
    uv: F32  # (h, w, 2)
    shape: NDArray[np.int32]  # (h, w)


def _unit_cube() -> F32:
    corners = np.array(
        [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float32
    )
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return np.array(
        [corners[i] for a, b, c, d in faces for i in (a, b, c, a, c, d)], dtype=np.float32
    )


def render_gbuffers(
    scene: RasterScene, views: Sequence[RasterView], *, name: str = "scene"
) -> list[GBuffer]:
    """Rasterise ``scene`` once per view into RGBA32F radiance+distance, position+u and
    normal+v targets, an R32I shape target and a 24-bit depth buffer."""
    for view in views:
        width, height = view.size
        if not (1 <= width <= MAX_SIDE and 1 <= height <= MAX_SIDE):
            raise ValueError(f"view size {view.size}: each side in [1, {MAX_SIDE}]")
    return on_device(
        "render_gbuffers", (scene, tuple(views)), lambda: _render_gbuffers(scene, views, name)
    )


def _render_gbuffers(scene: RasterScene, views: Sequence[RasterView], name: str) -> list[GBuffer]:
    context = gl_context()
    ctx = context.ctx
    shading = scene.shading
    tri_program = context.program(
        f"{name} triangles",
        _HEADER + _TRIANGLE_VERTEX,
        _HEADER + shading + _OUTPUTS + _TRIANGLE_FRAGMENT,
    )
    sphere_program = context.program(
        f"{name} spheres",
        _HEADER + f"#define MARGIN {_IMPOSTOR_MARGIN}\n" + _SPHERE_VERTEX,
        _HEADER + shading + _OUTPUTS + _SPHERE_FRAGMENT,
    )
    resources: list[Any] = []
    try:
        table = np.ascontiguousarray(scene.table, dtype=np.float32).reshape(-1, 4, 4)
        surfaces = ctx.texture((4, len(table)), 4, table.tobytes(), dtype="f4")
        surfaces.filter = (ctx.NEAREST, ctx.NEAREST)
        resources.append(surfaces)
        vaos = []
        count = len(scene.triangles)
        if count:
            vertices = np.zeros(
                count * 3,
                dtype=[("p", "f4", 3), ("uv", "f4", 2), ("n", "f4", 3), ("s", "i4")],
            )
            vertices["p"] = np.asarray(scene.triangles, np.float32).reshape(-1, 3)
            vertices["uv"] = np.asarray(scene.triangle_uvs, np.float32).reshape(-1, 2)
            vertices["n"] = np.repeat(np.asarray(scene.triangle_normals, np.float32), 3, axis=0)
            vertices["s"] = np.repeat(np.asarray(scene.triangle_shape, np.int32), 3)
            buffer = ctx.buffer(vertices.tobytes())
            resources.append(buffer)
            vao = ctx.vertex_array(
                tri_program,
                [(buffer, "3f 2f 3f 1i", "in_position", "in_uv", "in_normal", "in_shape")],
            )
            resources.append(vao)
            vaos.append((tri_program, vao, count * 3, 1))
        spheres = len(scene.sphere_radius)
        if spheres:
            instances = np.zeros(
                spheres,
                dtype=[
                    ("c", "f4", 4),
                    ("r0", "f4", 3),
                    ("r1", "f4", 3),
                    ("r2", "f4", 3),
                    ("s", "i4"),
                ],
            )
            instances["c"][:, :3] = scene.sphere_centre
            instances["c"][:, 3] = scene.sphere_radius
            rotation = np.asarray(scene.sphere_rotation, np.float32)
            instances["r0"], instances["r1"], instances["r2"] = (
                rotation[:, 0],
                rotation[:, 1],
                rotation[:, 2],
            )
            instances["s"] = scene.sphere_shape
            cube = ctx.buffer(_unit_cube().tobytes())
            per_sphere = ctx.buffer(instances.tobytes())
            resources += [cube, per_sphere]
            vao = ctx.vertex_array(
                sphere_program,
                [
                    (cube, "3f", "in_corner"),
                    (
                        per_sphere,
                        "4f 3f 3f 3f 1i/i",
                        "in_sphere",
                        "in_rot0",
                        "in_rot1",
                        "in_rot2",
                        "in_shape",
                    ),
                ],
            )
            resources.append(vao)
            vaos.append((sphere_program, vao, 36, spheres))
        return [_render_view(context, view, surfaces, vaos) for view in views]
    finally:
        context.reset()
        for resource in reversed(resources):
            resource.release()


def _render_view(context: GLContext, view: RasterView, surfaces: Any, vaos: list[Any]) -> GBuffer:
    ctx = context.ctx
    width, height = view.size
    zeros = bytes(width * height * 16)
    targets = [ctx.texture((width, height), 4, zeros, dtype="f4") for _ in range(3)]
    targets.append(ctx.texture((width, height), 1, bytes(width * height * 4), dtype="i4"))
    depth = ctx.depth_texture((width, height))
    framebuffer = ctx.framebuffer(color_attachments=targets, depth_attachment=depth)
    try:
        framebuffer.use()
        ctx.viewport = (0, 0, width, height)
        # Only the depth is cleared: the targets start as zero (a float clear of an
        # integer target is undefined in GL).
        framebuffer.color_mask = ((False,) * 4,) * len(targets)
        framebuffer.clear(depth=1.0)
        framebuffer.color_mask = ((True,) * 4,) * len(targets)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        matrix = np.asarray(view.matrix, np.float64).T.astype(np.float32)  # column-major
        surfaces.use(0)
        for program, vao, vertices, instances in vaos:
            program["sf_view_projection"].write(matrix.tobytes())
            program["sf_eye"].value = tuple(float(x) for x in view.eye)
            if "sf_surfaces" in program:
                program["sf_surfaces"].value = 0
            vao.render(mode=ctx.TRIANGLES, vertices=vertices, instances=instances)
        context.check("rasterising the scene")
        planes = [
            np.frombuffer(framebuffer.read(components=4, attachment=i, dtype="f4"), np.float32)
            .reshape(height, width, 4)
            .copy()
            for i in range(3)
        ]
        shape = np.frombuffer(framebuffer.read(components=1, attachment=3, dtype="i4"), np.int32)
        shape = shape.reshape(height, width) - 1
        return GBuffer(
            radiance=planes[0][..., :3],
            distance=planes[0][..., 3],
            position=planes[1][..., :3],
            normal=planes[2][..., :3],
            uv=np.stack([planes[1][..., 3], planes[2][..., 3]], axis=-1),
            shape=shape.astype(np.int32),
        )
    finally:
        ctx.disable(ctx.DEPTH_TEST)
        context.reset()
        framebuffer.release()
        depth.release()
        for target in targets:
            target.release()
