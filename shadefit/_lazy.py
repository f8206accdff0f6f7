"""Lazy package namespaces (PEP 562): a subpackage's ``__init__`` lists its public names
once, as the imports of an ``if TYPE_CHECKING:`` block (which type checkers read), and
:func:`attach` makes each of them load its module on first use. ``import shadefit.fresnel``
is then free, so that a scene or gate file is validated, and ``shadefit --help`` answers,
before JAX, colour-science, moderngl or matplotlib are imported (issue 27)."""

from __future__ import annotations

import ast
import importlib
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["attach"]


def _exports(path: Path) -> dict[str, tuple[str, str]]:
    """``name → (relative module, attribute)`` of the ``TYPE_CHECKING`` block of ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found: dict[str, tuple[str, str]] = {}
    for node in tree.body:
        if not (isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING"):
            continue
        for statement in node.body:
            if not (isinstance(statement, ast.ImportFrom) and statement.level == 1):
                raise SyntaxError(f"{path}: the TYPE_CHECKING block holds `from .x import y` only")
            for alias in statement.names:
                found[alias.asname or alias.name] = ("." + (statement.module or ""), alias.name)
    if not found:
        raise SyntaxError(f"{path}: no TYPE_CHECKING block of imports to attach")
    return found


def attach(
    package: str, init_file: str
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` of the package ``package`` whose
    ``__init__`` is ``init_file``."""
    exports = _exports(Path(init_file))

    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attribute = exports[name]
        value = getattr(importlib.import_module(module, package), attribute)
        setattr(sys.modules[package], name, value)  # the next access is a plain lookup
        return value

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *exports})

    return __getattr__, __dir__, sorted(exports)
