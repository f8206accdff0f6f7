"""Reading the TOML files users hand shadefit (scenes, budgets), or the shipped ones."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import data
from fresnel import DataError

__all__ = ["read_toml_file"]


def read_toml_file(path: str | Path | None, shipped: str) -> tuple[str, str, dict[str, Any]]:
    """``(where, text, table)`` of ``path``, or of ``data/<shipped>`` when ``path`` is
    None; a missing file, bad encoding or bad TOML raises :class:`DataError` naming it."""
    if path is None:
        where, text = f"data/{shipped}", data.read_text(shipped)
    else:
        where = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise DataError(f"{where}: no such file") from None
        except UnicodeDecodeError as error:
            raise DataError(f"{where}: not UTF-8 text ({error.reason})") from None
    try:
        return where, text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DataError(f"{where}: not valid TOML: {error}") from None
