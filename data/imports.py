"""Which of shadefit's modules a module can run, read from the sources (nothing is
imported but the packages' ``__init__``): the static import closure that
:mod:`.memo` hashes as the code of an entry (issue 27: "the code that computes it"), so
that an edit recomputes only what can read the edited module.

The rules, over every ``import`` statement of a file (those inside functions too):

- ``from .x import y`` / ``from shadefit.pkg.x import y``: the module ``x``;
- ``from shadefit.pkg import name``: the module that provides ``name`` in a lazy
  package (:mod:`shadefit._lazy`: its ``TYPE_CHECKING`` block), the submodule ``name``
  where there is one, else the package's ``__init__`` (where ``name`` is defined);
- a package imported as a whole (``from shadefit import geometry``): the modules of the
  names read from it (``geometry.trace``), resolved as above, or every module of the
  package where the name is used otherwise (passed on, ``getattr``);
- ``from shadefit import __version__`` is the version, which every key holds anyway.

An import of a shadefit module that does not exist raises :class:`ImportError`: a rule
that cannot resolve an edge must not drop it. Modules outside shadefit are not followed
(their versions are in the keys: :data:`.memo.DEPENDENCIES`).
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import threading
from pathlib import Path

__all__ = ["ROOT", "module_closure", "module_file", "package_modules"]

#: The distribution's top package.
ROOT = "shadefit"
#: Held while a module's source is parsed: CPython 3.11's ``ast.parse`` is not safe in two
#: threads at once (its recursion counters are shared; seen as "SystemError: AST
#: constructor recursion depth mismatch" when the memo's keys were computed from a
#: target check's worker thread and the main thread together).
_PARSE_LOCK = threading.Lock()


@functools.cache
def _package_folder(package: str) -> Path | None:
    """The folder of the top-level subpackage ``shadefit.<name>`` (or of ``shadefit``),
    found through the import system (editable installs map each to its own folder)."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


@functools.cache
def module_file(module: str) -> Path | None:
    """The source file of shadefit module ``module`` (a package's ``__init__.py``), or
    None where there is no such Python module."""
    parts = module.split(".")
    if parts[0] != ROOT:
        return None
    top = ".".join(parts[:2])
    folder = _package_folder(top) if len(parts) > 1 else _package_folder(ROOT)
    if folder is None:
        if len(parts) == 2:  # shadefit.x: a module of the top package
            root = _package_folder(ROOT)
            file = root / f"{parts[1]}.py" if root else None
            return file if file is not None and file.is_file() else None
        return None
    base = folder.joinpath(*parts[2:])
    for file in (base / "__init__.py", base.with_suffix(".py")):
        if file.is_file():
            return file
    return None


def _is_package(module: str) -> bool:
    path = module_file(module)
    return path is not None and path.name == "__init__.py"


@functools.cache
def package_modules(package: str) -> frozenset[str]:
    """Every Python module of ``package`` (recursively), its ``__init__`` included."""
    path = module_file(package)
    if path is None or path.name != "__init__.py":
        raise ImportError(f"no shadefit package {package!r}")
    found = set()
    for file in path.parent.rglob("*.py"):
        if "__pycache__" in file.parts:
            continue
        parts = file.relative_to(path.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found.add(".".join((package, *parts)))
    return frozenset(found)


def _parse(path: Path) -> ast.Module:
    """``path``'s syntax tree, parsed under :data:`_PARSE_LOCK`."""
    source = path.read_text(encoding="utf-8")
    with _PARSE_LOCK:
        return ast.parse(source, str(path))


@functools.cache
def _exports(package: str) -> dict[str, str]:
    """A lazy package's ``name → providing module`` (empty for any other package)."""
    path = module_file(package)
    assert path is not None
    found: dict[str, str] = {}
    for node in _parse(path).body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for statement in node.body:
                if isinstance(statement, ast.ImportFrom) and statement.level == 1:
                    for alias in statement.names:
                        found[alias.asname or alias.name] = f"{package}.{statement.module}"
    return found


def _member(package: str, name: str, where: str) -> str:
    """The module that ``from package import name`` runs."""
    submodule = f"{package}.{name}"
    if module_file(submodule) is not None:
        return submodule
    provider = _exports(package).get(name)
    if provider is not None:
        if module_file(provider) is None:
            raise ImportError(f"{where}: {package}.{name} comes from {provider}, not found")
        return provider
    return package


def _absolute(module: str, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    path = module_file(module)
    base = module if path is not None and path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for _ in range(node.level - 1):
        base = base.rsplit(".", 1)[0]
    return f"{base}.{node.module}" if node.module else base


def _ours(name: str) -> bool:
    return name == ROOT or name.startswith(ROOT + ".")


@functools.cache
def _direct(module: str) -> frozenset[str]:
    """The shadefit modules ``module``'s own imports run (the rules above)."""
    path = module_file(module)
    if path is None:
        raise ImportError(f"no shadefit module {module!r}")
    imports: list[ast.Import | ast.ImportFrom] = []
    names: list[ast.Name] = []
    attributes: list[ast.Attribute] = []
    for node in ast.walk(_parse(path)):
        if isinstance(node, ast.Import | ast.ImportFrom):
            imports.append(node)
        elif isinstance(node, ast.Name):
            names.append(node)
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            attributes.append(node)
    found: set[str] = set()
    packages: dict[str, str] = {}  # a local name bound to a whole package → the package
    for node in imports:
        if isinstance(node, ast.ImportFrom):
            target = _absolute(module, node)
            if not _ours(target):
                continue
            if module_file(target) is None:
                raise ImportError(f"{path}: imports {target}, which is not a shadefit module")
            for alias in node.names:
                if target == ROOT and alias.name.startswith("__"):
                    continue  # the version: in every key
                if not _is_package(target):
                    found.add(target)
                    continue
                member = _member(target, alias.name, str(path))
                if member != target and _is_package(member):
                    packages[alias.asname or alias.name] = member
                else:
                    found.add(member)
        else:
            for alias in node.names:
                if not _ours(alias.name):
                    continue
                if module_file(alias.name) is None:
                    raise ImportError(f"{path}: imports {alias.name}, not a shadefit module")
                if alias.asname and _is_package(alias.name):
                    packages[alias.asname] = alias.name
                else:  # `import shadefit.x.y` binds `shadefit`: conservatively, all of x.y
                    whole = _is_package(alias.name)
                    found |= package_modules(alias.name) if whole else {alias.name}
    if packages:
        read: set[int] = set()
        for node in attributes:
            base = node.value
            assert isinstance(base, ast.Name)
            if base.id in packages:
                read.add(id(base))
                member = _member(packages[base.id], node.attr, str(path))
                found |= package_modules(member) if _is_package(member) else {member}
        for name in names:
            if name.id in packages and id(name) not in read:
                found |= package_modules(packages[name.id])  # used otherwise: all of it
    found.discard(module)
    return frozenset(found)


@functools.cache
def module_closure(module: str) -> frozenset[str]:
    """``module`` and every shadefit module it runs through its imports (module
    docstring), transitively."""
    seen = {module}
    todo = [module]
    while todo:
        for found in _direct(todo.pop()):
            if found not in seen:
                seen.add(found)
                todo.append(found)
    return frozenset(seen)
