"""The one place that creates an OpenGL context: headless moderngl on EGL.

On machines without a GPU this is Mesa's llvmpipe; where a GPU and its EGL driver exist,
the GPU. A surfaceless EGL context has no default framebuffer, and without one nothing
is drawn, not even transform feedback (``GL_INVALID_FRAMEBUFFER_OPERATION`` and all-zero
results): the context therefore always keeps a 1×1 float framebuffer bound between
passes (its *anchor*), and every pass checks the GL error flag afterwards.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

from ._errors import GLUnavailableError
from ._source import compile_error

__all__ = ["DEBIAN_GL_PACKAGES", "GLContext", "GLInfo", "gl_context", "release_gl_context"]

#: What provides headless GL on Debian: the EGL loader, Mesa's EGL and its drivers.
DEBIAN_GL_PACKAGES = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri")
#: The oldest GL that runs every emitted target (GLSL 3.30, ES 3.00, 4.50).
REQUIRED_GL = 450
_SOFTWARE = ("llvmpipe", "softpipe", "swrast", "lavapipe")


@dataclass(frozen=True)
class GLInfo:
    """What the context runs on (``GL_RENDERER`` and friends)."""

    renderer: str
    vendor: str
    version: str
    version_code: int

    @property
    def software(self) -> bool:
        """True on a CPU rasteriser such as llvmpipe."""
        return any(name in self.renderer.lower() for name in _SOFTWARE)

    def describe(self) -> str:
        kind = "software" if self.software else "GPU"
        return f"{self.renderer} ({self.vendor}, OpenGL {self.version}, {kind})"


class GLContext:
    """A moderngl context with its anchor framebuffer and an error check."""

    def __init__(self, ctx: Any) -> None:
        self.ctx = ctx
        info = ctx.info
        self.info = GLInfo(
            renderer=str(info.get("GL_RENDERER", "?")),
            vendor=str(info.get("GL_VENDOR", "?")),
            version=str(info.get("GL_VERSION", "?")),
            version_code=int(ctx.version_code),
        )
        #: Compiled programs of this context (glrun's passes reuse them), freed with it.
        self.programs: dict[tuple[str, str | None, tuple[str, ...]], Any] = {}
        self.anchor = ctx.simple_framebuffer((1, 1), components=4, dtype="f4")
        self.anchor.use()
        self.check("creating the context")

    def program(
        self, name: str, vertex: str, fragment: str | None = None, varyings: tuple[str, ...] = ()
    ) -> Any:
        """The program of these sources, compiled on first use and kept with the context;
        a driver's refusal is a :class:`ShaderCompileError` naming ``name``."""
        key = (vertex, fragment, varyings)
        if key not in self.programs:
            try:
                self.programs[key] = self.ctx.program(
                    vertex_shader=vertex, fragment_shader=fragment, varyings=list(varyings)
                )
            except Exception as error:  # moderngl.Error carries the compiler log
                shown = fragment if fragment is not None else vertex
                raise compile_error(name, self.info.renderer, error, shown) from None
        return self.programs[key]

    def check(self, where: str) -> None:
        """Raise if the GL error flag is set (and clear it)."""
        error = self.ctx.error
        if error != "GL_NO_ERROR":
            raise RuntimeError(f"OpenGL error {error} after {where} on {self.info.renderer}")

    def reset(self) -> None:
        """Bind the anchor framebuffer again (after a pass that bound its own)."""
        self.anchor.use()

    def release(self) -> None:
        """Free the cached programs, the anchor and the GL context itself."""
        for program in self.programs.values():
            program.release()
        self.programs.clear()
        self.anchor.release()
        self.ctx.release()


_lock = threading.Lock()
_context: GLContext | None = None


def gl_context() -> GLContext:
    """The process's headless context, created on first use.

    Raises :class:`GLUnavailableError`, naming what is missing and the Debian packages
    that provide it, when moderngl, EGL or a driver is absent.
    """
    global _context
    with _lock:
        if _context is not None:
            return _context
        hint = (
            "headless OpenGL needs moderngl, EGL and a Mesa driver (Debian: apt-get install "
            + " ".join(DEBIAN_GL_PACKAGES)
            + "; llvmpipe needs no GPU)"
        )
        try:
            import moderngl

            create: Any = moderngl.create_context  # typed for the window backends only
        except ImportError as error:
            raise GLUnavailableError(f"moderngl is not installed ({error}); {hint}") from None
        try:
            ctx = create(standalone=True, backend="egl", require=REQUIRED_GL)
        except Exception as error:  # moderngl and glcontext raise plain Exceptions
            raise GLUnavailableError(
                f"no EGL OpenGL {REQUIRED_GL // 100}.{REQUIRED_GL % 100 // 10} "
                f"context: {error}; {hint}"
            ) from None
        _context = GLContext(ctx)
        return _context


def release_gl_context() -> None:
    """Release the process's context and everything cached on it (the next
    :func:`gl_context` creates a fresh one)."""
    global _context
    with _lock:
        if _context is not None:
            _context.release()
            _context = None
