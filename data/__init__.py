"""Data shipped with shadefit: the metal registry, scenes and budgets.

Found through :mod:`importlib.resources`, never through the current directory.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any

__all__ = ["read_text", "read_toml"]


def read_text(name: str) -> str:
    """Text of the shipped data file ``name`` (e.g. ``"metals.toml"``)."""
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")


def read_toml(name: str) -> dict[str, Any]:
    """Parsed TOML of the shipped data file ``name``."""
    return tomllib.loads(read_text(name))
