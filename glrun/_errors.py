"""Errors of the GL layer; each says what is missing and how to get it."""

from __future__ import annotations

__all__ = ["GLUnavailableError", "ShaderCompileError", "ToolMissingError"]


class GLUnavailableError(RuntimeError):
    """No OpenGL context could be created (names what is missing and its packages)."""


class ToolMissingError(RuntimeError):
    """A command-line tool of the GLSL tool chain is not installed."""


class ShaderCompileError(ValueError):
    """GLSL that does not compile or link: the compiler's log and the numbered source."""

    def __init__(self, message: str, log: str, source: str) -> None:
        super().__init__(message)
        self.log = log
        self.source = source
