"""GLSL function libraries: one function per ``.glsl`` file, with ``// requires: a, b``
lines naming the functions it calls. The one resolver of those lines: a physics package
keeps its files beside its Python, and asks here for the functions it emits."""

from __future__ import annotations

from collections.abc import Sequence
from importlib.resources.abc import Traversable

__all__ = [
    "LANGUAGE_FILES",
    "MARKER",
    "REQUIRES",
    "glsl_library",
    "merge_libraries",
    "shader_library",
]

#: Each shading language's folder beside a package's Python, and its file suffix.
LANGUAGE_FILES = {
    "glsl": ("glsl", ".glsl"),
    "hlsl": ("hlsl", ".hlsl"),
    "msl": ("msl", ".metal"),
    "wgsl": ("wgsl", ".wgsl"),
}

#: The line that names a function's dependencies.
REQUIRES = "// requires:"
#: Without guards (WGSL), the line that opens each library function, so that the
#: libraries of several effects' parts merge without a function defined twice.
MARKER = "// shadefit library:"


def _read(folder: Traversable, function: str, suffix: str) -> str:
    language = "GLSL" if suffix == ".glsl" else suffix.lstrip(".").upper()
    if not function.replace("_", "").isalnum() or not function.islower():
        raise ValueError(f"not a {language} function name of {folder}: {function!r}")
    path = folder.joinpath(f"{function}{suffix}")
    if not path.is_file():
        raise ValueError(f"{folder}: no {language} function {function!r} ({function}{suffix})")
    return path.read_text(encoding="utf-8")


def glsl_library(
    functions: Sequence[str], folder: Traversable, suffix: str = ".glsl", guards: bool = True
) -> str:
    """The GLSL of ``functions`` (files ``folder/<name>.glsl``) and everything they
    require, each once, dependencies first, without the ``// requires:`` lines. Each is
    guarded (``#ifndef SF_SCHLICK`` … ``#endif``), so several generated files that share
    library functions can be included in one shader. The same resolver reads the other
    languages' twins (``suffix`` ``.hlsl``, ``.metal``, ``.wgsl``; WGSL has no
    preprocessor: ``guards=False``, and each function opens with a :data:`MARKER` line
    instead, by which :func:`merge_libraries` keeps one of each)."""
    ordered: list[str] = []
    texts: dict[str, str] = {}

    def visit(name: str, stack: tuple[str, ...]) -> None:
        if name in ordered:
            return
        if name in stack:
            raise ValueError(f"{folder}: cyclic requirement {' -> '.join((*stack, name))}")
        text = _read(folder, name, suffix)
        for line in text.splitlines():
            if line.startswith(REQUIRES):
                for dependency in line[len(REQUIRES) :].split(","):
                    visit(dependency.strip(), (*stack, name))
        texts[name] = "\n".join(line for line in text.splitlines() if not line.startswith(REQUIRES))
        ordered.append(name)

    for function in functions:
        visit(function, ())
    return (
        "\n\n".join(
            _guarded(name, texts[name].strip("\n"))
            if guards
            else f"{MARKER} {name}\n" + texts[name].strip("\n")
            for name in ordered
        )
        + "\n"
    )


def merge_libraries(libraries: Sequence[str]) -> list[str]:
    """``libraries`` (each unguarded, as :func:`glsl_library` writes WGSL's) with every
    function after its first appearance left out: WGSL has no preprocessor, so two
    effects' parts that share a function must not both define it. Guarded libraries
    pass unchanged."""
    seen: set[str] = set()
    out = []
    for library in libraries:
        if MARKER not in library:
            out.append(library)
            continue
        kept = []
        for block in library.split(MARKER)[1:]:
            name = block.split("\n", 1)[0].strip()
            if name not in seen:
                seen.add(name)
                kept.append(MARKER + block.rstrip("\n"))
        out.append("\n\n".join(kept) + "\n")
    return out


def _guarded(name: str, text: str) -> str:
    guard = name.upper()
    return f"#ifndef {guard}\n#define {guard}\n{text}\n#endif"


def shader_library(functions: Sequence[str], package: Traversable, language: str) -> str:
    """:func:`glsl_library` of ``package``'s folder for ``language`` (``glsl/``,
    ``hlsl/``, ``msl/``, ``wgsl/``); WGSL unguarded, as it has no preprocessor."""
    if language not in LANGUAGE_FILES:
        raise ValueError(f"language is one of {', '.join(LANGUAGE_FILES)}; got {language!r}")
    folder, suffix = LANGUAGE_FILES[language]
    return glsl_library(functions, package.joinpath(folder), suffix, guards=language != "wgsl")
