"""Full-screen passes into float textures, for the image-based components (cube-map
faces, G-buffers): one fragment shader, a float32 RGBA target, float32 back."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._context import gl_context
from ._memo import code_text, on_device
from ._source import es_header, split_version

__all__ = ["TEXTURE_CUBE_MAP_SEAMLESS", "cube_texture", "render_fullscreen"]

#: GL_TEXTURE_CUBE_MAP_SEAMLESS (not among moderngl's flags; enabled directly).
TEXTURE_CUBE_MAP_SEAMLESS = 0x884F


def cube_texture(ctx: Any, faces: NDArray[np.float32]) -> Any:
    """A float ``texture_cube`` from six faces ``(6, n, n, c)``: each face written in
    turn (moderngl cannot attach a cube face to a framebuffer, so faces are rendered
    into 2-D textures and written here)."""
    data = np.ascontiguousarray(faces, dtype=np.float32)
    if data.ndim == 3:
        data = data[..., None]
    if data.shape[0] != 6 or data.shape[1] != data.shape[2]:
        raise ValueError(f"a cube map is (6, n, n, c); got {data.shape}")
    size, components = data.shape[1], data.shape[3]
    cube = ctx.texture_cube((size, size), components, dtype="f4")
    for face in range(6):
        cube.write(face, data[face].tobytes())
    return cube


#: One triangle covering the viewport; ``uv`` runs over [0, 1]² at the pixel centres'
#: interpolation points.
_VERTEX = """
out vec2 uv;
void main() {
    vec2 corner = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1));
    uv = corner * 0.5;
    gl_Position = vec4(corner - 1.0, 0.0, 1.0);
}
"""


def render_fullscreen(
    fragment: str,
    size: tuple[int, int],
    uniforms: Mapping[str, float | tuple[float, ...]] | None = None,
    textures: Mapping[str, NDArray[np.float32]] | None = None,
    *,
    cubes: Mapping[str, NDArray[np.float32]] | None = None,
    storage: Mapping[int, NDArray[np.float32]] | None = None,
    linear: bool = False,
    name: str = "pass",
) -> NDArray[np.float32]:
    """Render ``fragment`` (GLSL with ``in vec2 uv;`` and one ``vec4`` output) over a
    ``size = (width, height)`` float32 RGBA target; returns ``(height, width, 4)``, row 0
    at the bottom (GL's convention).

    ``textures`` are 2-D float arrays ``(h, w, c)`` bound as ``sampler2D`` uniforms of
    those names; ``cubes`` are cube maps ``(6, n, n, c)`` (faces +X, −X, +Y, −Y, +Z, −Z,
    texel row 0 at t = 0) bound as ``samplerCube``, with seamless filtering across faces
    on; both filter nearest, or bilinearly when ``linear``. ``storage`` are float32
    arrays bound as shader storage buffers at those bindings (GLSL 4.30 and later:
    ``layout(std430, binding = N) buffer ...``), for inputs of thousands of elements.
    Textures the shader does not read (the compiler removed them) are bound to nothing."""
    width, height = size
    if width < 1 or height < 1:
        raise ValueError(f"`size` must be positive; got {size}")
    as_float32 = {k: np.asarray(v, np.float32) for k, v in (textures or {}).items()}
    cubes32 = {k: np.asarray(v, np.float32) for k, v in (cubes or {}).items()}
    storage32 = {k: np.asarray(v, np.float32) for k, v in (storage or {}).items()}
    return on_device(
        "render_fullscreen",
        (code_text(fragment), size, dict(uniforms or {}), as_float32, cubes32, storage32, linear),
        lambda: _render_fullscreen(
            fragment, size, uniforms, as_float32, cubes32, storage32, linear, name
        ),
    )


def _render_fullscreen(
    fragment: str,
    size: tuple[int, int],
    uniforms: Mapping[str, float | tuple[float, ...]] | None,
    textures: Mapping[str, NDArray[np.float32]],
    cubes: Mapping[str, NDArray[np.float32]],
    storage: Mapping[int, NDArray[np.float32]],
    linear: bool,
    name: str,
) -> NDArray[np.float32]:
    width, height = size
    context = gl_context()
    ctx = context.ctx
    version, body = split_version(fragment)
    head = "\n".join(es_header(version))
    vertex = head + "\n" + _VERTEX
    fragment_source = head + "\n" + body
    program = context.program(name, vertex, fragment_source)
    resources: list[Any] = []
    try:
        for key, value in (uniforms or {}).items():
            program[key].value = value
        mode = (ctx.LINEAR, ctx.LINEAR) if linear else (ctx.NEAREST, ctx.NEAREST)
        unit = 0
        for key, array in (textures or {}).items():
            data = np.ascontiguousarray(array, dtype=np.float32)
            if data.ndim == 2:
                data = data[..., None]
            texture = ctx.texture(
                (data.shape[1], data.shape[0]), data.shape[2], data.tobytes(), dtype="f4"
            )
            texture.filter = mode
            texture.use(unit)
            if key in program:  # an input the shader does not read is optimised out
                program[key].value = unit
            resources.append(texture)
            unit += 1
        if cubes:
            ctx.enable_direct(TEXTURE_CUBE_MAP_SEAMLESS)
        for key, faces in (cubes or {}).items():
            cube = cube_texture(ctx, faces)
            cube.filter = mode
            cube.use(unit)
            if key in program:
                program[key].value = unit
            resources.append(cube)
            unit += 1
        for binding, array in (storage or {}).items():
            buffer = ctx.buffer(np.ascontiguousarray(array, dtype=np.float32).tobytes())
            buffer.bind_to_storage_buffer(binding)
            resources.append(buffer)
        target = ctx.texture((width, height), 4, dtype="f4")
        framebuffer = ctx.framebuffer(color_attachments=[target])
        vao = ctx.vertex_array(program, [])
        resources += [target, framebuffer, vao]
        framebuffer.use()
        ctx.viewport = (0, 0, width, height)
        framebuffer.clear(0.0, 0.0, 0.0, 0.0)
        vao.render(mode=ctx.TRIANGLES, vertices=3)
        context.check(f"rendering {name}")
        image = np.frombuffer(framebuffer.read(components=4, dtype="f4"), dtype=np.float32)
        return image.reshape(height, width, 4).copy()
    finally:
        context.reset()
        for resource in reversed(resources):
            resource.release()
