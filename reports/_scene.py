"""Scene files (DESIGN.md "Scenes and budgets"; schema: docs/scenes.md): what a scene
needs, validated so that every problem names the file, the line and the field."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fresnel import COLOUR_SPACES, ColourSettings, DataError, load_metal
from fresnel._errors import UnknownNameError, close_matches
from fresnel._model_table import MODELS

from ._toml_files import read_toml_file

__all__ = ["DEFAULT_SCENE", "EFFECTS", "Material", "Scene", "load_scene"]

DEFAULT_SCENE = "scene.toml"
#: Effects a scene may list, and whether shadefit models them yet.
EFFECTS = {"fresnel": True, "reflect": False, "clustering": False, "vpl": False}
_NAME = re.compile(r"^[a-z0-9][a-z0-9_-]*$")
_MATERIAL = re.compile(r"^[a-z][a-z0-9_]*$")
_TOP = ("name", "glsl", "effects", "colour", "fresnel", "materials")


@dataclass(frozen=True)
class Material:
    name: str
    metal: str  # "Au" or "Au@Johnson"
    max_abs: float
    delta_e: float


@dataclass(frozen=True)
class Scene:
    source: str
    name: str
    glsl: str
    effects: tuple[str, ...]
    settings: ColourSettings
    method: str
    weighting: str
    models: tuple[str, ...]
    materials: tuple[Material, ...]


def _lines(text: str) -> dict[str, int]:
    """Line of each dotted key: table headers, ``key =`` lines and inline-table fields."""
    where: dict[str, int] = {}
    table = ""
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        header = re.match(r"^\[\s*([^\]]+?)\s*\]$", line)
        if header:
            table = ".".join(part.strip().strip('"') for part in header.group(1).split("."))
            where.setdefault(table, number)
            continue
        key = re.match(r'^("?[\w-]+"?)\s*=', line)
        if key:
            path = ".".join(filter(None, [table, key.group(1).strip('"')]))
            where.setdefault(path, number)
            for inner in re.findall(r"([\w-]+)\s*=", line[key.end() :]):
                where.setdefault(f"{path}.{inner}", number)
    return where


class _Checker:
    def __init__(self, source: str, text: str) -> None:
        self.source = source
        self.lines = _lines(text)

    def error(self, field: str, message: str) -> DataError:
        parts = field.split(".")
        line = next(
            (
                self.lines[".".join(parts[:n])]
                for n in range(len(parts), 0, -1)
                if ".".join(parts[:n]) in self.lines
            ),
            None,
        )
        at = f", line {line}" if line else ""
        return DataError(f"{self.source}{at}: `{field}`: {message}")

    def table(self, value: Any, field: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.error(field, f"expected a table, got {type(value).__name__}")
        return value

    def keys(self, table: dict[str, Any], allowed: tuple[str, ...], field: str) -> None:
        for key in table:
            if key not in allowed:
                hint = close_matches(key, allowed)
                raise self.error(
                    f"{field}.{key}" if field else key,
                    "unknown key"
                    + (f"; did you mean {hint[0]!r}?" if hint else "")
                    + f" (allowed: {', '.join(allowed)})",
                )

    def text(
        self,
        table: dict[str, Any],
        key: str,
        field: str,
        default: str,
        valid: tuple[str, ...] | None = None,
    ) -> str:
        value = table.get(key, default)
        path = f"{field}.{key}" if field else key
        if not isinstance(value, str):
            raise self.error(path, f"expected text, got {type(value).__name__} {value!r}")
        if valid is not None and value not in valid:
            raise self.error(path, f"expected one of {', '.join(valid)}, got {value!r}")
        return value

    def budget(self, value: Any, field: str) -> tuple[float, float]:
        table = self.table(value, field)
        self.keys(table, ("max_abs", "delta_e"), field)
        numbers = []
        for key in ("max_abs", "delta_e"):
            if key not in table:
                raise self.error(field, f"missing `{key}`")
            number = table[key]
            if isinstance(number, bool) or not isinstance(number, int | float) or not number > 0:
                raise self.error(f"{field}.{key}", f"expected a positive number, got {number!r}")
            numbers.append(float(number))
        return numbers[0], numbers[1]


def load_scene(path: str | Path | None = None) -> Scene:
    """Read and validate a scene (default: the shipped ``data/scene.toml``)."""
    source, text, raw = read_toml_file(path, DEFAULT_SCENE)
    check = _Checker(source, text)
    check.keys(raw, _TOP, "")
    name = check.text(raw, "name", "", Path(source).stem)
    if not _NAME.match(name):
        raise check.error("name", f"expected [a-z0-9_-] (a folder name), got {name!r}")
    glsl = check.text(raw, "glsl", "", "330", ("330", "300es", "450"))
    effects = raw.get("effects", ["fresnel"])
    if not isinstance(effects, list) or not effects or not all(isinstance(e, str) for e in effects):
        raise check.error("effects", "expected a non-empty list of effect names")
    for effect in effects:
        if effect not in EFFECTS:
            raise check.error("effects", f"unknown effect {effect!r} (known: {', '.join(EFFECTS)})")
        if not EFFECTS[effect]:
            raise check.error("effects", f"effect {effect!r} is not modelled by shadefit yet")
    colour = check.table(raw.get("colour", {}), "colour")
    check.keys(colour, ("space", "illuminant", "observer"), "colour")
    settings = ColourSettings(
        space=check.text(colour, "space", "colour", "srgb", tuple(COLOUR_SPACES)),
        illuminant=check.text(colour, "illuminant", "colour", "D65"),
        observer=check.text(colour, "observer", "colour", "cie1931-2", ("cie1931-2", "cie1964-10")),
    )
    fresnel = check.table(raw.get("fresnel", {}), "fresnel")
    check.keys(fresnel, ("method", "weighting", "models", "budget"), "fresnel")
    method = check.text(fresnel, "method", "fresnel", "lsq", ("lsq", "boundary", "minimax"))
    weighting = check.text(fresnel, "weighting", "fresnel", "cos", ("cos", "angle", "hemisphere"))
    models = fresnel.get("models", list(MODELS))
    if not isinstance(models, list) or not models:
        raise check.error("fresnel.models", "expected a non-empty list of model names")
    for model in models:
        if model not in MODELS:
            hint = close_matches(str(model), MODELS)
            raise check.error(
                "fresnel.models",
                f"unknown model {model!r}"
                + (f"; did you mean {hint[0]!r}?" if hint else "")
                + f" (valid: {', '.join(MODELS)})",
            )
    default = check.budget(fresnel["budget"], "fresnel.budget") if "budget" in fresnel else None
    materials_table = check.table(raw.get("materials"), "materials") if "materials" in raw else {}
    if not materials_table:
        raise check.error("materials", "a scene needs at least one material")
    materials = []
    used: dict[str, str] = {}  # metal@dataset → the material that uses it
    for key, value in materials_table.items():
        field = f"materials.{key}"
        if not _MATERIAL.match(key):
            raise check.error(field, "material names must match [a-z][a-z0-9_]*")
        table = check.table(value, field)
        check.keys(table, ("metal", "dataset", "budget"), field)
        if "metal" not in table:
            raise check.error(field, "missing `metal` (a registry key such as 'Au')")
        metal = check.text(table, "metal", field, "")
        dataset = check.text(table, "dataset", field, "")
        spec = f"{metal}@{dataset}" if dataset else metal
        try:
            label = load_metal(spec).label
        except UnknownNameError as error:
            raise check.error(f"{field}.{'dataset' if dataset else 'metal'}", str(error)) from None
        if label in used:
            raise check.error(
                f"{field}.{'dataset' if dataset else 'metal'}",
                f"{label} is already material {used[label]!r}: the shader has one function "
                "per metal and dataset, so give one material the budget both need",
            )
        used[label] = key
        if "budget" in table:
            max_abs, delta_e = check.budget(table["budget"], f"{field}.budget")
        elif default is not None:
            max_abs, delta_e = default
        else:
            raise check.error(field, "no budget: give `budget` here or `fresnel.budget`")
        materials.append(Material(key, spec, max_abs, delta_e))
    return Scene(
        source=source,
        name=name,
        glsl=glsl,
        effects=tuple(effects),
        settings=settings,
        method=method,
        weighting=weighting,
        models=tuple(models),
        materials=tuple(materials),
    )
