"""Showing GLSL source next to a compiler log."""

from __future__ import annotations

import re

from ._errors import ShaderCompileError

__all__ = ["compile_error", "error_lines", "es_header", "numbered", "split_version"]

#: The ``#version`` line of a library that has none.
DEFAULT_VERSION = "#version 330 core"
#: What OpenGL ES shaders need after the version line: no default float precision in the
#: fragment stage, and highp everywhere so that ES runs the float32 the checks assume.
ES_PRECISION = ("precision highp float;", "precision highp int;")

#: Line references in glslang's and Mesa's logs: ``ERROR: 0:12:`` and ``0:12(7):``.
_LINE = re.compile(r"(?:ERROR|WARNING)?:?\s*\d+:(\d+)[:(]")
#: Lines of source shown around each line a log names.
CONTEXT_LINES = 2


def error_lines(log: str) -> list[int]:
    """The source line numbers a compiler log refers to, in order, each once."""
    seen: list[int] = []
    for match in _LINE.finditer(log):
        line = int(match.group(1))
        if line not in seen:
            seen.append(line)
    return seen


def numbered(source: str, lines: list[int] | None = None) -> str:
    """``source`` with line numbers (1-based, as compilers count); only the ``lines``
    named and their neighbours when given, ``>`` marking the named ones."""
    rows = source.splitlines()
    width = len(str(len(rows)))
    wanted = set(range(1, len(rows) + 1))
    if lines:
        wanted = {
            n for line in lines for n in range(line - CONTEXT_LINES, line + CONTEXT_LINES + 1)
        }
    out = []
    for number, text in enumerate(rows, start=1):
        if number in wanted:
            mark = ">" if lines and number in lines else " "
            out.append(f"{mark}{number:>{width}} | {text}")
    return "\n".join(out)


def split_version(library: str) -> tuple[str, str]:
    """``(#version line, rest)`` of ``library``; the default version when it has none."""
    lines = library.splitlines()
    for index, line in enumerate(lines):
        stripped = line.strip()
        if not stripped or stripped.startswith("//"):
            continue
        if stripped.startswith("#version"):
            return stripped, "\n".join(lines[:index] + lines[index + 1 :])
        break
    return DEFAULT_VERSION, library


def es_header(version: str) -> list[str]:
    """The version line and, for OpenGL ES, the precision statements after it."""
    return [version, *(ES_PRECISION if version.endswith(" es") else ())]


def compile_error(name: str, renderer: str, error: Exception, source: str) -> ShaderCompileError:
    """The error for ``source`` that the driver ``renderer`` refused (moderngl's message
    carries the compiler log): the log and the numbered lines it names."""
    log = str(error)
    return ShaderCompileError(
        f"{name}: GLSL does not compile or link on {renderer}:\n{log}\n\n"
        f"{numbered(source, error_lines(log))}",
        log,
        source,
    )
