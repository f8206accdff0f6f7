"""The metal registry (``data/metals.toml``): a default dataset and citation per metal.

A metal is named by its registry key (``"Au"``), optionally with a dataset of the same
metal from refractiveindex.info's main shelf (``"Au@Johnson"``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from shadefit import data

from ._database import database_datasets
from ._errors import DataError, UnknownNameError, unknown_name
from ._optical_constants import OpticalConstants
from ._user_files import load_optical_constants

#: Suffixes that make a material spec a user's file rather than a registry name.
FILE_SUFFIXES = (".yml", ".yaml", ".csv")
#: ``Metal.dataset`` of a user's file.
USER_FILE = "file"

__all__ = [
    "Metal",
    "RegistryEntry",
    "load_material",
    "load_metal",
    "metal_datasets",
    "metal_label",
    "registry",
]

REGISTRY_FILE = "metals.toml"
_KEY = re.compile(r"^[A-Z][a-z]?$")
_REQUIRED = ("name", "dataset", "citation", "doi")


@dataclass(frozen=True)
class RegistryEntry:
    """One metal of the registry."""

    key: str
    name: str
    dataset: str
    citation: str
    doi: str


@dataclass(frozen=True, eq=False)
class Metal:
    """A metal with the dataset in use: ``key@dataset``, its constants and citation.

    Thesis I's fits read only the constants, so a glass is fitted as one too
    (:func:`~fresnel.glass_material`: ``dielectric`` set, ``k`` zero, the reflectance of
    light arriving from air).
    """

    key: str
    dataset: str
    constants: OpticalConstants
    is_default: bool
    dielectric: bool = False

    @property
    def label(self) -> str:
        return f"{self.key}@{self.dataset}"


@cache
def registry() -> dict[str, RegistryEntry]:
    """The registry, validated: key → entry, in file order."""
    where = f"data/{REGISTRY_FILE}"
    raw = data.read_toml(REGISTRY_FILE)
    entries: dict[str, RegistryEntry] = {}
    for key, table in raw.items():
        if not _KEY.match(key):
            raise DataError(f"{where}: key {key!r} must be an element symbol such as 'Au'")
        if not isinstance(table, dict):
            raise DataError(f"{where}: [{key}] must be a table")
        for field in _REQUIRED:
            if not isinstance(table.get(field), str) or not table[field]:
                raise DataError(f"{where}: [{key}] needs a non-empty text field `{field}`")
        unknown = set(table) - set(_REQUIRED)
        if unknown:
            raise DataError(f"{where}: [{key}] has unknown field(s) {', '.join(sorted(unknown))}")
        entries[key] = RegistryEntry(
            key, table["name"], table["dataset"], table["citation"], table["doi"]
        )
    return entries


def _entry(key: str) -> RegistryEntry:
    entries = registry()
    if key in entries:
        return entries[key]
    folded = {k.lower(): k for k in entries}
    if key.lower() in folded:
        return entries[folded[key.lower()]]
    by_name = {e.name: k for k, e in entries.items()}
    if key.lower() in by_name:
        return entries[by_name[key.lower()]]
    raise unknown_name("metal", key, entries)


def metal_datasets(key: str) -> dict[str, OpticalConstants]:
    """Every dataset of the registered metal ``key``, by dataset name."""
    entry = _entry(key)
    return database_datasets(tuple(registry()), entry.key)


def load_metal(spec: str) -> Metal:
    """The metal ``"Au"`` (registry default dataset) or ``"Au@Johnson"`` (a chosen one).

    Raises :class:`~fresnel.UnknownNameError` for an unknown metal or dataset, with the
    close matches.
    """
    key, at, dataset = spec.partition("@")
    entry = _entry(key.strip())
    datasets = metal_datasets(entry.key)
    if at and not dataset.strip():
        raise UnknownNameError(
            f"{spec!r}: no dataset after '@'; give one (e.g. {entry.key}@{entry.dataset}, "
            f"the default) or the key alone"
        )
    chosen = dataset.strip() or entry.dataset
    if chosen not in datasets:
        folded = {d.lower(): d for d in datasets}
        if chosen.lower() not in folded:
            raise unknown_name(f"dataset of {entry.key}", chosen, datasets)
        chosen = folded[chosen.lower()]
    constants = datasets[chosen]
    if chosen == entry.dataset:
        constants = OpticalConstants(
            constants.name,
            constants.n,
            constants.k,
            entry.citation + f", doi:{entry.doi}",
            constants.source,
            constants.comments,
        )
    return Metal(entry.key, chosen, constants, chosen == entry.dataset)


def metal_label(spec: str) -> tuple[str, str, bool]:
    """``(key, dataset, is_default)`` of ``"Au"`` or ``"Au@Johnson"``, checked as
    :func:`load_metal` checks it, without loading the constants: a registry key alone is
    answered from the registry (no database is read), so a scene is validated before any
    heavy work; a named dataset is looked up in the database."""
    key, at, _ = spec.partition("@")
    entry = _entry(key.strip())
    if not at:
        return entry.key, entry.dataset, True
    metal = load_metal(spec)
    return metal.key, metal.dataset, metal.is_default


def load_material(spec: str) -> Metal:
    """A registry metal (:func:`load_metal`) or a user's refractiveindex.info YAML or CSV
    file (``dataset == "file"``, key = the file name without its suffix)."""
    if spec.lower().endswith(FILE_SUFFIXES):
        constants = load_optical_constants(spec)
        stem = Path(spec).name.rsplit(".", 1)[0]
        return Metal(stem, USER_FILE, constants, False)
    return load_metal(spec)
