"""Showing GLSL source next to a compiler log."""

from __future__ import annotations

import re

__all__ = ["error_lines", "numbered"]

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
