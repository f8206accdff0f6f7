"""What the GL device and the shader tool chains compute, kept by
:mod:`shadefit.data.memo`: a program run on the same device and driver (``GL_RENDERER``,
``GL_VERSION``) over the same inputs gives the same float32 outputs, and a compiler of the
same build gives the same binary. Keys hold the shader source without its comment lines
(the provenance header names the command, which the GPU never reads), the inputs, the
device and the tools (path, size and modification time). ``SHADEFIT_CACHE=off`` or
``shadefit run --no-cache`` runs every pass again.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from shadefit.data.memo import memoised

from ._context import gl_context

__all__ = ["code_text", "on_device", "with_tools", "with_tools_key"]

T = TypeVar("T")


def code_text(source: str) -> str:
    """``source`` without its comment-only lines (``//`` first): what a compiler reads."""
    return "\n".join(line for line in source.splitlines() if not line.lstrip().startswith("//"))


def on_device(kind: str, inputs: Any, compute: Callable[[], T]) -> T:
    """``compute()`` (a GL pass), or its earlier outputs on this device for ``inputs``."""
    return memoised(f"glrun.{kind}", (gl_context().info, inputs), compute, code=("glrun",))


def with_tools_key(tools: Sequence[str]) -> tuple[tuple[str, int, int], ...]:
    """What identifies a build of each tool: its path, size and modification time."""
    stamps = []
    for tool in tools:
        stat = os.stat(tool)
        stamps.append((tool, stat.st_size, stat.st_mtime_ns))
    return tuple(stamps)


def with_tools(kind: str, tools: Sequence[str], inputs: Any, compute: Callable[[], T]) -> T:
    """``compute()`` (a tool chain's run), or its earlier result with the same tools."""
    key = (with_tools_key(tools), inputs)
    return memoised(f"glrun.{kind}", key, compute, code=("glrun",))
