"""Gate budget files (``data/budgets.toml`` is the project's own): parsed and checked,
every problem named by file, field and what was expected."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fresnel import DataError, load_metal
from fresnel._errors import UnknownNameError, unknown_name
from fresnel._model_table import MODELS

from ._toml_files import read_toml_file

__all__ = ["DEFAULT_BUDGETS", "Budget", "GateSpec", "load_budgets"]

DEFAULT_BUDGETS = "budgets.toml"
_GLSL = ("330", "300es", "450")
_METHODS = ("lsq", "boundary", "minimax")
_WEIGHTINGS = ("cos", "angle", "hemisphere")
_FIELDS = ("max_abs", "delta_e")


@dataclass(frozen=True)
class Budget:
    max_abs: float
    delta_e: float


@dataclass(frozen=True)
class GateSpec:
    """What a gate runs and the budgets it holds them to."""

    source: str
    metals: tuple[str, ...]
    models: tuple[str, ...]
    glsl: str
    method: str
    weighting: str
    budgets: dict[tuple[str, str], Budget]  # (metal spec, model) → budget


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise DataError(f"{where}: expected a table, got {type(value).__name__}")
    return value


def _unknown_keys(table: dict[str, Any], allowed: tuple[str, ...], where: str) -> None:
    extra = sorted(set(table) - set(allowed))
    if extra:
        raise DataError(
            f"{where}: unknown field(s) {', '.join(extra)} (allowed: {', '.join(allowed)})"
        )


def _budget(value: Any, where: str) -> Budget:
    table = _table(value, where)
    _unknown_keys(table, _FIELDS, where)
    numbers = {}
    for field in _FIELDS:
        if field not in table:
            raise DataError(f"{where}: missing `{field}`")
        number = table[field]
        if isinstance(number, bool) or not isinstance(number, int | float) or not number > 0:
            raise DataError(f"{where}.{field}: expected a positive number, got {number!r}")
        numbers[field] = float(number)
    return Budget(**numbers)


def _choice(
    table: dict[str, Any], field: str, valid: tuple[str, ...], default: str, where: str
) -> str:
    value = table.get(field, default)
    if value not in valid:
        raise DataError(f"{where}.{field}: expected one of {', '.join(valid)}, got {value!r}")
    return str(value)


def load_budgets(path: str | Path | None = None) -> GateSpec:
    """Read a budget file (default: the shipped ``data/budgets.toml``)."""
    where, _, raw = read_toml_file(path, DEFAULT_BUDGETS)
    _unknown_keys(raw, ("gate", "defaults", "metals"), where)
    gate = _table(raw.get("gate", {}), f"{where}: [gate]")
    _unknown_keys(gate, ("metals", "models", "glsl", "method", "weighting"), f"{where}: [gate]")
    metals = gate.get("metals")
    if not isinstance(metals, list) or not metals or not all(isinstance(m, str) for m in metals):
        raise DataError(f"{where}: gate.metals: expected a non-empty list of metal names")
    models = gate.get("models", list(MODELS))
    if not isinstance(models, list) or not models or not all(isinstance(m, str) for m in models):
        raise DataError(f"{where}: gate.models: expected a non-empty list of model names")
    for model in models:
        if model not in MODELS:
            raise DataError(f"{where}: gate.models: {unknown_name('model', model, MODELS)}")
    for spec in metals:
        try:
            load_metal(spec)
        except UnknownNameError as error:
            raise DataError(f"{where}: gate.metals: {error}") from None
    if len(set(metals)) != len(metals) or len(set(models)) != len(models):
        raise DataError(f"{where}: gate.metals and gate.models must not repeat a name")
    glsl = _choice(gate, "glsl", _GLSL, "330", f"{where}: gate")
    method = _choice(gate, "method", _METHODS, "lsq", f"{where}: gate")
    weighting = _choice(gate, "weighting", _WEIGHTINGS, "cos", f"{where}: gate")
    defaults_table = _table(raw.get("defaults", {}), f"{where}: [defaults]")
    defaults = {}
    for model, value in defaults_table.items():
        if model not in MODELS:
            raise DataError(f"{where}: defaults.{model}: {unknown_name('model', model, MODELS)}")
        defaults[model] = _budget(value, f"{where}: defaults.{model}")
    overrides = _table(raw.get("metals", {}), f"{where}: [metals]")
    budgets: dict[tuple[str, str], Budget] = {}
    for spec, table in overrides.items():
        if spec not in metals:
            raise DataError(f"{where}: metals.{spec}: not one of gate.metals ({', '.join(metals)})")
        for model, value in _table(table, f"{where}: metals.{spec}").items():
            if model not in MODELS:
                raise DataError(
                    f"{where}: metals.{spec}.{model}: {unknown_name('model', model, MODELS)}"
                )
            budgets[(spec, model)] = _budget(value, f"{where}: metals.{spec}.{model}")
    for spec in metals:
        for model in models:
            if (spec, model) in budgets:
                continue
            if model not in defaults:
                raise DataError(
                    f"{where}: no budget for {spec} and {model}: add defaults.{model} "
                    f"or metals.{spec}.{model}"
                )
            budgets[(spec, model)] = defaults[model]
    return GateSpec(
        source=where,
        metals=tuple(metals),
        models=tuple(models),
        glsl=glsl,
        method=method,
        weighting=weighting,
        budgets=budgets,
    )
