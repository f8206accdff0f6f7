"""Full-screen passes into float textures, for the image-based components (cube-map
faces, G-buffers): one fragment shader, a float32 RGBA target, float32 back."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from ._context import gl_context
from ._source import compile_error, es_header, split_version

__all__ = ["render_fullscreen"]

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
    name: str = "pass",
) -> NDArray[np.float32]:
    """Render ``fragment`` (GLSL with ``in vec2 uv;`` and one ``vec4`` output) over a
    ``size = (width, height)`` float32 RGBA target; returns ``(height, width, 4)``, row 0
    at the bottom (GL's convention). ``textures`` are 2-D float arrays ``(h, w, c)``
    bound as ``sampler2D`` uniforms of those names (nearest filtering)."""
    width, height = size
    if width < 1 or height < 1:
        raise ValueError(f"`size` must be positive; got {size}")
    context = gl_context()
    ctx = context.ctx
    version, body = split_version(fragment)
    head = "\n".join(es_header(version))
    vertex = head + "\n" + _VERTEX
    fragment_source = head + "\n" + body
    try:
        program = ctx.program(vertex_shader=vertex, fragment_shader=fragment_source)
    except Exception as error:  # moderngl.Error carries the compiler log
        raise compile_error(name, context.info.renderer, error, fragment_source) from None
    resources: list[object] = [program]
    try:
        for key, value in (uniforms or {}).items():
            program[key].value = value
        for unit, (key, array) in enumerate((textures or {}).items()):
            data = np.ascontiguousarray(array, dtype=np.float32)
            if data.ndim == 2:
                data = data[..., None]
            texture = ctx.texture(
                (data.shape[1], data.shape[0]), data.shape[2], data.tobytes(), dtype="f4"
            )
            texture.filter = (ctx.NEAREST, ctx.NEAREST)
            texture.use(unit)
            program[key].value = unit
            resources.append(texture)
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
            resource.release()  # type: ignore[attr-defined]
